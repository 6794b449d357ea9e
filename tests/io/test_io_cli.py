"""``glare info``, ``examples``, ``export`` and ``demo``."""

import pytest

from glare import examples
from glare.cli import main
from glare.io import load_assembly
from glare.io.relations_json import read_relations


@pytest.mark.parametrize("command", ["info", "examples", "export", "demo"])
def test_help(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--help"])
    assert exit_.value.code == 0
    assert "usage: glare " + command in capsys.readouterr().out


def test_info_table(capsys):
    assert main(["info", str(examples.path("bolted_plate"))]) == 0
    out = capsys.readouterr().out
    assert "6 parts" in out and "screw#4" in out and "10 plane 4 cyl" in out and "6/6" in out


def test_examples_list_and_export(tmp_path, capsys):
    assert main(["examples"]) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in examples.names())
    assert main(["examples", "stack", "-o", str(tmp_path), "-f", "glb"]) == 0
    assert load_assembly(tmp_path / "stack.glb").names == ["bottom", "middle", "top"]
    assert len(read_relations(tmp_path / "stack.relations.json")) == 2
    assert main(["examples", "beam", "-o", str(tmp_path)]) == 0
    assert load_assembly(tmp_path / "beam").names == examples.load("beam").names
    assert main(["examples", "beam", "-o", str(tmp_path), "-f", "step"]) == 0


def test_export_round_trips_names(tmp_path, capsys):
    out = tmp_path / "pen.glb"
    assert main(["export", str(examples.path("pen")), str(out)]) == 0
    assert sorted(load_assembly(out).names) == sorted(examples.load("pen").names)
    assert main(["export", str(examples.path("pen")), str(tmp_path / "pen.ply")]) == 2
    assert main(["export", str(examples.path("pen")), str(tmp_path / "pen_parts")]) == 0
    assert len(list((tmp_path / "pen_parts").glob("*.obj"))) == 6


def test_demo_runs_the_pipeline_on_the_example(tmp_path, capsys):
    from glare.io import read_plan, read_relations

    assert main(["demo", "stack", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "stack: 3 parts" in out and "valid" in out
    assembly = load_assembly(tmp_path / "stack.glb")
    assert len(assembly) == 3
    plan = read_plan(tmp_path / "stack.plan.json", assembly)
    assert plan.success and len(plan.steps) == 3
    assert len(read_relations(tmp_path / "stack.relations.json", assembly)) > 0
    assert (tmp_path / "report" / "index.html").stat().st_size > 1000
