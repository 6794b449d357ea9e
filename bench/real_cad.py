"""Real CAD, one row per assembly: loaded or not, warnings, relations, plan, validator, time, why.

    python bench/real_cad.py --results              # every assembly under ../shared/data
    python bench/real_cad.py --results --quick      # the two pens (smoke run)
    python bench/real_cad.py DATA_DIR --timeout 300

Runs :func:`glare.bench.run` on the folder, as ``glare bench DATA_DIR`` does:
each assembly in a fresh child process with a timeout and a memory limit; load,
relations extracted geometrically, plan, optimise, the independent validator
(``glare.validate``), and, where FreeCAD-APLAN publishes ground truth (the pens), the
directional blocking graphs scored against it. A file that does not load, a crash or a
timeout is a row with its reason, not a stopped run. The data (``../shared/data``) is not
part of the repository: on a clone without it the script writes a table that says so.
Planning is seeded (``--seed``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from _provenance import SHARED, markdown_table, shared_note, write_results

QUICK = ("freecad-aplan/001_bourjault_pen_simple", "freecad-aplan/002_bourjault_pen_complex")


def _row(r: dict) -> list:
    loaded = r.get("parts") is not None
    counts = r.get("relation_counts") or {}
    planned = None if r.get("valid") is None else r.get("removed") == r.get("parts")
    verdict = {True: "valid", False: "rejected", None: "-"}[r.get("valid")]
    blocking = r.get("blocking_scores") or {}
    links = blocking.get("all") or {}
    block = (f"{links.get('tp', '?')}/{links.get('truth', '?')} true links, {links.get('predicted', '?')} ours"
             if links else "-")
    reason = "" if r.get("success") else (r.get("reason") or r.get("status") or "")
    return [r["name"], "yes" if loaded else f"no ({r.get('status')})", r.get("parts") if loaded else "-",
            r.get("warnings", "-") if loaded else "-",
            *(counts.get(t, "-") for t in ("congruent", "concentric", "screwed")),
            "-" if planned is None else ("all removed" if planned else f"{r['parts'] - r['removed']} stuck"),
            verdict, f"{r['wall_s']:.1f}", block, reason[:200]]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("data", nargs="?", type=Path, default=SHARED,
                        help="folder of assemblies (default ../shared/data)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per assembly (default 600)")
    parser.add_argument("--memory", type=int, default=6144, help="MB per assembly (default 6144)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="the two pens only (smoke run)")
    parser.add_argument("--results", action="store_true", help="write bench/results/real_cad.json and .md")
    args = parser.parse_args(argv)

    from glare.bench import BenchOptions, discover, run

    note = shared_note(args.data)
    records, cases = [], []
    if note is None:
        cases = discover(args.data)
        if args.quick:
            cases = [c for c in cases if c.name in QUICK]
        options = BenchOptions(timeout_s=args.timeout, memory_mb=args.memory, relations="extract", pictures=False,
                               seed=args.seed, validator="glare:validate")

        def show(item):
            print(f"  {item['name']:44s} {item['status']:8s} {item['wall_s']:6.1f} s "
                  f"{(item.get('reason') or '')[:90]}", flush=True)

        with tempfile.TemporaryDirectory(prefix="glare-real-cad-") as tmp:
            records = sorted(run(args.data, tmp, workers=args.workers, options=options, resume=False,
                                 on_record=show, cases=cases), key=lambda r: r["name"])
    else:
        print(note)
    header = ["assembly", "loaded", "parts", "warnings", "congruent", "concentric", "screwed", "plan", "validator",
              "time s", "blocking graph vs FreeCAD-APLAN", "why it failed"]
    body = [_row(r) for r in records] or [["skipped: " + note, *[""] * (len(header) - 1)]]
    table = markdown_table(header, body)
    print(table)
    if args.results:
        slim = [{k: v for k, v in r.items() if k not in ("plan_json", "thumbnail_png")} for r in records]
        where = "../shared/data" if args.data == SHARED else str(args.data)
        data = (f"every assembly under {where} ({len(records)}: " + ", ".join(r["name"] for r in records) + ")"
                if not args.quick else f"the two FreeCAD-APLAN pens under {where}") if note is None else where
        write_results("real_cad", {"records": slim}, {"main": table}, title="Real CAD assemblies",
                      data=data + f"; glare bench, relations extracted geometrically, planner seed {args.seed}, "
                                  f"timeout {args.timeout:.0f} s, memory {args.memory} MB per assembly",
                      quick=args.quick, notes=[n for n in [note] if n] + [
                          "warnings: the reader's and the planner's (exporter quirks, unit notes, deep overlaps at "
                          "rest). plan: the planner's claim; validator: glare.validate's verdict on that plan "
                          "(success needs both). time: load to validation in the child process. Blocking graph: "
                          "POS_X/Y/Z links matched / true links, and how many links we found."])
    return 0


if __name__ == "__main__":
    sys.exit(main())
