import json

import pytest

from glare.bench.statistics import bucket_of, bucket_table, compare_runs, relation_table, stage_table, write_report


def _record(name, parts, status="ok", plan_s=1.0, wall_s=2.0, **extra):
    stages = {} if plan_s is None else {"plan_s": plan_s, "raycast_s": 0.1, "directions_s": 0.2,
                                        "collision_s": plan_s / 2, "symbolic_s": 0.0}
    return {"name": name, "parts": parts, "status": status, "success": status == "ok", "wall_s": wall_s,
            "stages": stages, "relations": 2 * (parts or 0), "mate_connections": parts,
            "per_part_s": plan_s / parts if parts and plan_s else None, **extra}


# 3 in <=5 (one timeout), 2 in (5,10], 1 in (20,30], 1 that never loaded.
RECORDS = [
    _record("a", 3, plan_s=1.0), _record("b", 5, plan_s=3.0), _record("c", 4, status="timeout", plan_s=None),
    _record("d", 6, plan_s=10.0), _record("e", 10, status="failed", plan_s=20.0),
    _record("f", 25, plan_s=7.0), _record("g", None, status="error", plan_s=None),
]


def test_bucket_edges():
    assert [bucket_of(n) for n in (1, 5, 6, 10, 11, 20, 21, 30, 31)] == [
        "≤5", "≤5", "(5,10]", "(5,10]", "(10,20]", "(10,20]", "(20,30]", "(20,30]", ">30"]


def test_bucket_table_on_hand_made_results():
    rows = {r["bucket"]: r for r in bucket_table(RECORDS)}
    assert list(rows) == ["≤5", "(5,10]", "(20,30]", "all"]
    small = rows["≤5"]
    assert (small["n"], small["success"], small["timeouts"]) == (3, 2, 1)
    assert small["success_rate"] == pytest.approx(2 / 3)
    # The timeout does not count as a time: median of 1.0 and 3.0.
    assert small["median_plan_s"] == pytest.approx(2.0)
    mid = rows["(5,10]"]
    # A finished but invalid plan counts in the time, not in the successes.
    assert (mid["success"], mid["median_plan_s"]) == (1, pytest.approx(15.0))
    everything = rows["all"]
    assert (everything["n"], everything["success"], everything["errors"], everything["timeouts"]) == (7, 4, 1, 1)
    assert everything["median_plan_s"] == pytest.approx(7.0)


def test_stage_table_marks_the_longest_stage():
    rows = {r["name"]: r for r in stage_table(RECORDS)}
    assert rows["d"]["longest"] == "collision_s" and rows["a"]["longest"] == "collision_s"
    assert rows["c"]["longest"] is None


def test_relation_table_sums_over_assemblies():
    records = [_record("x", 3, relation_scores={"congruent": {"tp": 3, "predicted": 4, "truth": 3}}),
               _record("y", 3, relation_scores={"congruent": {"tp": 1, "predicted": 1, "truth": 3}})]
    (row,) = relation_table(records)
    assert (row["precision"], row["recall"]) == (pytest.approx(0.8), pytest.approx(4 / 6))


def test_compare_runs(tmp_path):
    slower = [dict(r, stages=dict(r["stages"], plan_s=2 * r["stages"]["plan_s"])) if r["stages"] else r
              for r in RECORDS[:-1]]
    result = compare_runs(RECORDS, slower)
    ratios = {r["name"]: r["ratio"] for r in result["assemblies"]}
    assert ratios["a"] == pytest.approx(2.0) and ratios["c"] is None
    assert result["geomean_ratio"] == pytest.approx(2.0) and result["only_a"] == ["g"]


def test_write_report(tmp_path):
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in RECORDS))
    md, page = write_report(tmp_path)
    text = md.read_text()
    assert "| ≤5 | 3 | 2 | 66.7 % | 2.00 |" in text and "**" in text
    html = page.read_text()
    assert html.count("data:image/png;base64,") == 2 and "(5,10]" in html
    assert (tmp_path / "relations_histogram.png").stat().st_size > 1000
