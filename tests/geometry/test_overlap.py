"""Deep overlaps at rest: measured exactly, named up front, and a part can be left out."""

import json

import pytest
import trimesh

from glare.annotate.failure import failure_report
from glare.cli import main
from glare.geometry.overlap import DEEP_SHARE, deep_overlaps, rest_overlaps
from glare.io import read_plan
from glare.io.meshes import write_mesh_folder
from glare.model import Assembly, Part, RelationalModel
from glare.planning import plan


def _box(name, size, centre):
    mesh = trimesh.creation.box(size)
    mesh.apply_translation(centre)
    return Part(name, mesh.vertices, mesh.faces)


def _variants() -> Assembly:
    """A base, an arm on it, and a longer variant of the arm in the same place."""
    return Assembly("variants", (
        _box("base", (60, 60, 10), (0, 0, 5)),
        _box("arm_22", (22, 6, 6), (0, 0, 13)),
        _box("arm_32", (32, 6, 6), (5, 0, 13)),
        _box("screw", (2, 2, 12), (20, 20, 6)),  # sunk into the base by a tiny share of the base
    ))


def test_rest_overlaps_measures_the_common_volume():
    overlaps = {o.parts: o for o in rest_overlaps(_variants())}
    arms = overlaps[("arm_22", "arm_32")]
    assert arms.volume == pytest.approx(22 * 6 * 6, rel=1e-6)
    assert arms.share == pytest.approx(1.0)
    assert arms.smaller == "arm_22"
    screw = overlaps[("base", "screw")]
    assert screw.volume == pytest.approx(2 * 2 * 10, rel=1e-6)
    assert screw.smaller == "screw"
    assert ("arm_22", "base") not in overlaps  # touching is not overlapping


def test_deep_overlaps_keeps_only_pairs_above_the_share():
    deep = deep_overlaps(_variants())
    assert [o.parts for o in deep] == [("arm_22", "arm_32"), ("base", "screw")]
    assert all(o.share > DEEP_SHARE for o in deep)
    assert deep_overlaps(_variants(), share=0.9)[0].parts == ("arm_22", "arm_32")


def test_open_meshes_are_not_measured():
    base = _box("base", (60, 60, 10), (0, 0, 5))
    mesh = trimesh.creation.box((10, 10, 10))
    open_part = Part("open", mesh.vertices, mesh.faces[:-2])
    assert rest_overlaps(Assembly("open", (base, open_part))) == []


def test_plan_names_deep_overlaps_and_goes_on(tmp_path):
    result = plan(_variants(), RelationalModel())
    assert [o.parts for o in result.deep_overlaps] == [("arm_22", "arm_32"), ("base", "screw")]
    assert any("arm_22 and arm_32" in w and "--exclude" in w for w in result.warnings)
    assert len(result.steps) >= 2  # planning went on
    data = failure_report(result)
    assert data["deep_overlaps"][0]["parts"] == ["arm_22", "arm_32"]
    from glare.io import write_plan

    path = write_plan(result, tmp_path / "p.json")
    again = read_plan(path)
    assert [(o.parts, o.smaller) for o in again.deep_overlaps] == [(o.parts, o.smaller) for o in result.deep_overlaps]
    assert [o.share for o in again.deep_overlaps] == pytest.approx([o.share for o in result.deep_overlaps], rel=1e-5)
    assert again.warnings == result.warnings


def test_cli_info_and_plan_report_them_and_exclude_drops_a_part(tmp_path, capsys):
    folder = tmp_path / "variants"
    write_mesh_folder(_variants(), folder)
    assert main(["info", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "arm_22 and arm_32 overlap at rest" in out
    output = tmp_path / "plan.json"
    main(["plan", str(folder), "-o", str(output), "--exclude", "arm_32"])
    capsys.readouterr()  # the plan table, not checked here
    data = json.loads(output.read_text())
    assert "arm_32" not in data["assembly"]["parts"]
    assert [o["parts"] for o in data["deep_overlaps"]] == [["base", "screw"]]
    assert main(["plan", str(folder), "-o", str(output), "--exclude", "arm_99"]) == 2
    assert "no part 'arm_99'" in capsys.readouterr().err
