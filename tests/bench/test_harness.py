import json
import shutil
from pathlib import Path

import pytest
import trimesh

from glare.errors import InputError
from glare.bench import BenchOptions, discover, read_results, run

# The pens of FreeCAD-APLAN, shared with tests/report.
DATA = Path(__file__).parent.parent / "report" / "data"
FAKES = str(Path(__file__).parent / "fakes.py")

# hang_* sleeps 120 s in the fake planner; the harness must stop it at the timeout.
OPTIONS = BenchOptions(timeout_s=3, memory_mb=2048, relations="none", planner=f"{FAKES}:plan",
                       validator=f"{FAKES}:validate", pictures=False, blocking=False)


def _stack(folder, n=3):
    folder.mkdir(parents=True)
    for i in range(n):
        box = trimesh.creation.box((1, 1, 1))
        box.apply_translation((0, 0, i))
        box.export(folder / f"p{i}.obj")


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    root = tmp_path_factory.mktemp("corpus")
    for name, n in [("stack_a", 3), ("stack_b", 4), ("crash_c", 2), ("hang_d", 2), ("boom_e", 2), ("hog_f", 2)]:
        _stack(root / name, n)
    (root / "corrupt.step").write_text("ISO-10303-21;\nthis is not STEP\n")
    return root


@pytest.fixture(scope="module")
def first_run(corpus, tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    seen = []
    records = run(corpus, out, workers=2, options=OPTIONS, progress=lambda *call: seen.append(call))
    return out, records, seen


def test_failures_are_recorded_and_the_rest_finish(first_run):
    out, records, seen = first_run
    by = {r["name"]: r for r in records}
    assert set(by) == {"stack_a", "stack_b", "crash_c", "hang_d", "boom_e", "hog_f", "corrupt"}
    assert by["stack_a"]["status"] == by["stack_b"]["status"] == "ok"
    assert by["stack_b"]["success"] and by["stack_b"]["parts"] == by["stack_b"]["removed"] == 4
    assert by["crash_c"]["status"] == "crashed" and "SIGSEGV" in by["crash_c"]["reason"]
    assert by["hang_d"]["status"] == "timeout" and "3 s" in by["hang_d"]["reason"]
    assert by["hang_d"]["wall_s"] < 60
    assert by["boom_e"]["status"] == "error" and "planner bug" in by["boom_e"]["reason"]
    assert by["corrupt"]["status"] == "error" and "CorruptCadError" in by["corrupt"]["reason"]
    assert by["hog_f"]["status"] == "memory" and "2048 MB" in by["hog_f"]["reason"]
    assert seen[0] == (0, 7, "") and [done for done, _, _ in seen] == list(range(8))
    assert {label.split(":")[0] for _, _, label in seen[1:]} == set(by)
    assert f"hang_d: timeout ({by['hang_d']['wall_s']:.1f} s)" in [label for _, _, label in seen]
    assert (out / by["stack_a"]["plan_file"]).is_file()
    for r in records:
        assert {"wall_s", "stages", "peak_mem_mb", "cost", "relations"} <= set(r)


def test_resume_skips_finished_and_reruns_missing(first_run, corpus):
    out, records, _ = first_run
    seen = []
    again = run(corpus, out, workers=2, options=OPTIONS, progress=lambda *call: seen.append(call))
    assert seen == [(0, 0, "")] and len(again) == 7
    lines = (out / "results.jsonl").read_text().splitlines()
    kept = [line for line in lines if json.loads(line)["name"] != "stack_b"]
    # A line cut short by a killed run is ignored, and that assembly runs again.
    (out / "results.jsonl").write_text("\n".join(kept) + '\n{"name": "stack_b", "sta\n')
    seen.clear()
    after = run(corpus, out, workers=1, options=OPTIONS, on_record=seen.append)
    assert [r["name"] for r in seen] == ["stack_b"]
    assert sorted(r["name"] for r in after) == sorted(r["name"] for r in records)


def test_ray_gives_the_same_results(corpus, tmp_path, first_run):
    ray = pytest.importorskip("ray", reason="Ray is the optional [cluster] extra")
    names = ("stack_a", "stack_b", "boom_e")
    cases = [c for c in discover(corpus) if c.name in names]
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = run(corpus, tmp_path / "ray", workers=2, options=OPTIONS, ray="local", cases=cases)
    finally:
        ray.shutdown()
    local = {r["name"]: r for r in first_run[1]}
    keys = ("status", "success", "valid", "parts", "removed", "reason", "cost")
    assert {r["name"]: [r[k] for k in keys] for r in remote} == {name: [local[name][k] for k in keys] for name in names}
    plans = [json.loads((folder / "plans" / "stack_b.plan.json").read_text()) for folder in (tmp_path / "ray", first_run[0])]
    for plan in plans:
        plan.pop("timings")
    assert plans[0] == plans[1]


def test_discover_layouts(tmp_path):
    pen = DATA / "freecad-aplan" / "001_bourjault_pen_simple"
    shutil.copytree(pen, tmp_path / "aplan" / "001_pen")
    shutil.copy(tmp_path / "aplan" / "001_pen" / "meshes" / "cap_001.obj", tmp_path / "aplan" / "001_pen" / "x.txt")
    (tmp_path / "aplan" / "001_pen" / "asm.stp").write_text("ISO-10303-21;")
    _stack(tmp_path / "asap" / "beam")
    (tmp_path / "asap" / "beam" / "config.json").write_text("{}")
    _stack(tmp_path / "loose")
    cases = {c.name: c for c in discover(tmp_path)}
    # The STEP and its meshes/ are one assembly; its ground truth is attached.
    assert set(cases) == {"aplan/001_pen", "asap/beam", "loose"}
    assert cases["aplan/001_pen"].kind == "step" and cases["aplan/001_pen"].blocking.endswith("ground_truth")
    assert cases["asap/beam"].kind == "asap" and cases["loose"].kind == "meshes"
    assert [c.name for c in discover(tmp_path / "aplan" / "001_pen" / "meshes")] == ["001_pen"]


def test_bad_options():
    with pytest.raises(InputError, match="timeout"):
        BenchOptions(timeout_s=0)
    with pytest.raises(InputError, match="relations"):
        BenchOptions(relations="guess")


def test_read_results_of_a_missing_folder(tmp_path):
    assert read_results(tmp_path / "nothing") == []
