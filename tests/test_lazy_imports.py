"""`import glare`, the CLI's start and mesh input leave the heavy libraries unloaded (issue 16).

Each check runs in a fresh interpreter: this test process has long imported everything.
"""

import json
import subprocess
import sys

import trimesh

HEAVY = ("OCP", "trimesh", "torch", "coal", "matplotlib")


def _loaded_after(code: str, modules=HEAVY) -> list[str]:
    """The modules of `modules` that `code` leaves in sys.modules of a new interpreter."""
    probe = f"import json, sys\n{code}\nprint(json.dumps([m for m in {tuple(modules)!r} if m in sys.modules]))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_import_glare_and_its_cli_is_light():
    assert _loaded_after("import glare\nimport glare.cli") == []


def test_building_every_subcommand_parser_is_light():
    # What `glare --help` does before it prints.
    assert _loaded_after("from glare.cli import build_parser\nbuild_parser().format_help()") == []


def test_public_names_resolve_on_first_use():
    assert _loaded_after("import glare\nassert callable(glare.run) and callable(glare.optimize)") == []


def _mesh_folder(folder):
    folder.mkdir()
    for i in range(2):
        box = trimesh.creation.box((1, 1, 1))
        box.apply_translation((0, 0, 1.0 * i))
        box.export(folder / f"p{i}.obj")
    return folder


def test_mesh_input_never_imports_opencascade(tmp_path):
    folder = _mesh_folder(tmp_path / "stack")
    # Loading a folder and a single file, and the whole pipeline on the folder.
    code = (f"from glare import load_assembly, run\nload_assembly({str(folder)!r})\n"
            f"load_assembly({str(folder / 'p0.obj')!r})\nassert run({str(folder)!r}).success")
    assert "OCP" not in _loaded_after(code)


def test_built_in_examples_need_no_build123d():
    # build123d is the dev extra: the examples are prebuilt under glare/examples/data.
    code = ("from glare import RunOptions, examples, run\nfor name in examples.names():\n    examples.load(name)\n"
            "    examples.truth(name)\nassert run('example:stack', RunOptions(optimize=True)).success")
    assert _loaded_after(code, ["build123d"]) == []


def test_reading_meshes_loads_no_collision_kernel(tmp_path):
    # `glare info` on meshes measures rest overlaps (glare.geometry.overlap); the package
    # around it must not drag in coal, which only the sweeps need.
    folder = _mesh_folder(tmp_path / "stack")
    code = f"from glare.cli import main\ntry:\n    main(['info', {str(folder)!r}])\nexcept SystemExit:\n    pass"
    assert _loaded_after(code, ["OCP", "coal", "torch"]) == []


#: What a stage needs that planning a mesh folder never runs: STEP reading (OCP), learned
#: relations (torch), the optimiser's integer program (highspy), physics (mujoco), the arm
#: (pinocchio), distributed benchmarks (ray).
NOT_FOR_MESH_PLANS = ("OCP", "torch", "highspy", "mujoco", "pinocchio", "ray")


def test_planning_and_validating_a_mesh_folder_from_the_cli_never_imports_opencascade(tmp_path):
    folder = _mesh_folder(tmp_path / "stack")
    plan = tmp_path / "plan.json"
    code = (f"from glare.cli import main\nassert main(['plan', {str(folder)!r}, '-o', {str(plan)!r}]) == 0\n"
            f"assert main(['validate', {str(folder)!r}, {str(plan)!r}]) == 0")
    assert _loaded_after(code, NOT_FOR_MESH_PLANS) == []
    assert json.loads(plan.read_text())["success"]


def test_help_and_a_bad_argument_load_no_console_library():
    # rich costs a tenth of a second; `glare --help` (under 0.3 s) prints with argparse alone.
    code = ("from glare.cli import main\nfor argv in (['--help'], ['plan', '--help'], ['no-such-command']):\n"
            "    try:\n        main(argv)\n    except SystemExit:\n        pass")
    assert _loaded_after(code, ["rich", "numpy"]) == []
