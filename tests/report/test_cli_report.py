import json

from glare.cli import main
from glare.io import write_plan
from glare.io.meshes import write_mesh_folder

from .helpers_report import DATA, lift_plan, make_row
from .test_statistics import RECORDS


def test_blocking_command(tmp_path, capsys):
    pen = DATA / "freecad-aplan" / "001_bourjault_pen_simple"
    assert main(["blocking", str(pen / "meshes"), "-o", str(tmp_path)]) == 0
    assert len(list(tmp_path.glob("GeomConstraints_*.json"))) == 6
    out = capsys.readouterr().out
    assert "precision 1.000, recall 1.000" in out and "tolerance-sensitive: POS_X button_001 -> body_001" in out


def test_report_command(tmp_path):
    row = make_row()
    write_mesh_folder(row, tmp_path / "row")
    plan = lift_plan(row, ["right", "middle", "left"])
    write_plan(plan, tmp_path / "plan.json")
    assert main(["report", str(tmp_path / "plan.json"), str(tmp_path / "row"), "-o", str(tmp_path / "rep"),
                 "--size", "160x120", "--no-gif"]) == 0
    assert (tmp_path / "rep" / "index.html").is_file() and (tmp_path / "rep" / "step_003.png").is_file()
    assert main(["report", str(tmp_path / "plan.json"), str(tmp_path / "row"), "-o", str(tmp_path / "r2"),
                 "--size", "big"]) == 2


def test_compare_command(tmp_path, capsys):
    for side, factor in (("a", 1.0), ("b", 3.0)):
        folder = tmp_path / side
        folder.mkdir()
        lines = [json.dumps(dict(r, stages={k: v * factor for k, v in r["stages"].items()})) for r in RECORDS]
        (folder / "results.jsonl").write_text("\n".join(lines) + "\n")
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "3.000" in out and "(5,10]" in out
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "missing")]) == 2
