"""``glare plan`` and ``glare validate`` map to the library and report by exit code."""

import json

from glare import examples
from glare.cli import main


def test_plan_then_validate_and_a_tampered_plan_fails(tmp_path, capsys):
    step = examples.path("peg_in_hole")
    relations = step.with_name("peg_in_hole.relations.json")
    out = tmp_path / "peg.plan.json"
    assert main(["plan", str(step), "--relations", str(relations), "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["format"] == "glare.plan/2" and data["success"] and data["steps"][0]["part"] == "peg"
    assert main(["validate", str(step), str(out)]) == 0
    data["steps"][0]["direction"] = [0.0, 0.0, -1.0]  # push the peg into the block
    out.write_text(json.dumps(data))
    assert main(["validate", str(step), str(out)]) == 1
    assert "collision" in capsys.readouterr().out


def test_interlocked_plan_exits_3_and_names_the_blockers(tmp_path, capsys):
    step = examples.path("interlocked")
    relations = step.with_name("interlocked.relations.json")
    assert main(["plan", str(step), "--relations", str(relations), "-o", str(tmp_path / "p.json")]) == 3
    printed = capsys.readouterr().out
    assert "link_a" in printed and "link_b" in printed and "not removed" in printed
