from glare.cli import main
from glare.io import write_plan
from glare.io.meshes import write_mesh_folder

from .helpers_report import DATA, lift_plan, make_row


def test_blocking_command(tmp_path, capsys):
    pen = DATA / "freecad-aplan" / "001_bourjault_pen_simple"
    assert main(["blocking", str(pen / "meshes"), "-o", str(tmp_path)]) == 0
    assert len(list(tmp_path.glob("GeomConstraints_*.json"))) == 6
    out = capsys.readouterr().out
    # Since cbc7273 no verdict depends on the contact tolerance, so no link is listed as tolerance-sensitive.
    assert "precision 1.000, recall 1.000" in out and "tolerance-sensitive" not in out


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
