import json

from glare.cli import main

from .test_statistics import RECORDS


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
