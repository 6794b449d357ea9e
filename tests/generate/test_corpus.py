"""Corpus generation: determinism, index, variants, CLI, bad input."""

import csv
import json

import numpy as np
import pytest

from glare.cli import main
from glare.errors import InputError
from glare.generate import generate_assembly, generate_corpus, part_range, schedule
from glare.generate.variants import pair_variants, variant_assembly, write_variants
from glare.tolerances import tolerance


def _corpus(path, seed):
    return [item.row for item in generate_corpus(path, "all", 3, seed, parts_max=10)]


def test_same_seed_same_corpus(tmp_path):
    rows_a = _corpus(tmp_path / "a", 4)
    rows_b = _corpus(tmp_path / "b", 4)
    assert rows_a == rows_b
    assert (tmp_path / "a" / "index.csv").read_text() == (tmp_path / "b" / "index.csv").read_text()
    for row in rows_a:
        for name in ("relations.json", "truth.json"):
            assert (tmp_path / "a" / row["name"] / name).read_text() == (tmp_path / "b" / row["name"] / name).read_text()
    assert _corpus(tmp_path / "c", 5) != rows_a


def test_index_lists_every_assembly(tmp_path):
    rows = _corpus(tmp_path, 4)
    with open(tmp_path / "index.csv", newline="") as handle:
        index = list(csv.DictReader(handle))
    assert [r["name"] for r in index] == [r["name"] for r in rows]
    assert set(index[0]) == {"name", "family", "parts", "congruent", "concentric", "screwed", "translational", "seed"}
    for r in index:
        assert 2 <= int(r["parts"]) <= 10
        assert (tmp_path / r["name"] / f"{r['name']}.step").is_file()
        truth = json.loads((tmp_path / r["name"] / "truth.json").read_text())
        assert truth["format"] == "glare.truth/1" and len(truth["parts"]) == int(r["parts"])


def test_index_seed_reproduces_the_assembly(tmp_path):
    row = _corpus(tmp_path, 4)[1]
    again = generate_assembly(row["family"], row["seed"], parts_max=10, all_default=True)
    assert len(again.parts) == row["parts"]
    assert again.relations.counts() == {k: row[k] for k in ("congruent", "concentric", "screwed")}


def test_generation_is_deterministic_by_seed():
    a = generate_assembly("flange", 3, parts_max=14)
    b = generate_assembly("flange", 3, parts_max=14)
    assert a.names == b.names
    assert all(np.array_equal(a.meshes[n][0], b.meshes[n][0]) for n in a.names)
    assert np.array_equal(a.rotation, b.rotation)


def test_schedule_mixes_families_within_the_range():
    families = schedule("all", 30)
    assert len(set(families)) == 10  # every family meets 2-60 parts
    assert families.count("interlocked") < families.count("bolted")
    assert set(schedule("all", 20, parts_max=9)) == {"bolted", "pegboard", "box", "puzzle", "interlocked", "gravity"}


@pytest.mark.parametrize("family, lo, hi, match", [
    ("gears", None, None, "unknown family"),
    ("scale", 2, 40, "Widen"),
    ("bolted", 9, 3, "above"),
])
def test_bad_requests_are_input_errors(family, lo, hi, match):
    with pytest.raises(InputError, match=match):
        part_range(family, lo, hi)


def test_sixteen_variants_per_pair_along_the_relation(samples, tmp_path):
    gen = samples["bolted"]
    records = pair_variants(gen)
    pairs = {frozenset(r.parts) for r in gen.relations}
    assert len(records) == len(pairs)
    record = records[0]
    assert len(record["variants"]) == 16
    assert {v["class"] for v in record["variants"]} == {"f", "m", "c", "v"}
    for v in record["variants"]:
        offset = np.array(v["offset"])
        diagonal = np.linalg.norm(np.ptp(gen.meshes[v["part"]][0], axis=0))
        assert np.linalg.norm(offset) == pytest.approx(tolerance(diagonal, v["class"]))
        assert abs(offset @ np.array(record["direction"])) == pytest.approx(np.linalg.norm(offset))
    assert write_variants(gen, tmp_path) == 16 * len(records)
    pair_dir = sorted((tmp_path / gen.name).iterdir())[0]
    moved = next(v for v in record["variants"] if v["name"].startswith("v_") and v["sign"] < 0)
    variant = variant_assembly(pair_dir, moved["name"])
    shift = variant.part(moved["part"]).vertices.mean(axis=0) - gen.meshes[moved["part"]][0].mean(axis=0)
    assert np.allclose(shift, moved["offset"], atol=1e-5)
    with pytest.raises(InputError, match="no variant"):
        variant_assembly(pair_dir, "x_nothing")


def test_cli_generates_with_progress(tmp_path, capsys):
    out = tmp_path / "corpus"
    assert main(["generate", "--family", "puzzle", "--count", "2", "--seed", "1", "-o", str(out),
                 "--parts-max", "4", "--tolerance-variants"]) == 0
    text = capsys.readouterr().out
    assert "2 assemblies" in text and "puzzle" in text
    assert len((out / "index.csv").read_text().splitlines()) == 3
    assert any((out / "variants").iterdir())


def test_cli_reports_bad_range_without_traceback(tmp_path, capsys):
    assert main(["generate", "--family", "scale", "--parts-max", "10", "-o", str(tmp_path)]) == 2
    assert "widen" in capsys.readouterr().err.lower()
