"""``glare bench`` on a generated corpus: success and median runtime by part count (paper table 4).

    python bench/bench_corpus.py --results                  # glare generate --family all --count 60 --seed 0
    python bench/bench_corpus.py --results --quick          # --count 4 --parts-max 12 (smoke run)
    python bench/bench_corpus.py --count 100 --workers 2 --out results/

The corpus is made by a fixed seed inside this script (``--count``, ``--seed``; cached
under ``bench/.corpus/``), so anyone gets the same assemblies. Every assembly runs through
:func:`glare.bench.run` as ``glare bench CORPUS --workers N`` does: a fresh child
process with a timeout and a memory limit, load, relations (extracted geometrically,
``--relations``), plan, optimise, and the independent validator (``glare.validate``).
Success = every part removed and the validator accepts the plan. Medians are over the
assemblies that returned a plan. The paper's medians (ASAP's test set, other hardware) and
ASAP's, as the paper reports them, stand beside ours for comparison, not as a like-for-like
race. Planning is seeded (``--seed`` is also the planner's seed).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

from _provenance import FULL_CORPUS, QUICK_CORPUS, corpus, corpus_description, markdown_table, write_results

#: The paper's table 4 (ASAP test set, Ryzen 7 5700X): median planning s, ours and ASAP's, by bucket.
PAPER = {"≤5": (1.32, 43), "(5,10]": (8.04, 97), "(10,20]": (15.69, 431), "(20,30]": (25.35, 1705),
         ">30": (80.9, 4190)}


def _fmt(value, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _tables(records: list[dict]) -> dict[str, str]:
    from glare.bench.statistics import bucket_table

    body = []
    for b in bucket_table(records):
        paper, asap = PAPER.get(b["bucket"], ("", ""))
        share = f"{b['success']} ({100 * b['success_rate']:.1f} %)" if b["n"] else "0"
        body.append([b["bucket"], b["n"], share, _fmt(b["median_plan_s"]), _fmt(b["median_wall_s"]),
                     b["timeouts"], b["errors"], paper, asap])
    main = markdown_table(["parts", "n", "success", "median plan s", "median end-to-end s", "timeouts", "errors",
                           "paper median plan s", "ASAP median s"], body)
    bad = [[r["name"], r.get("parts") if r.get("parts") is not None else "-", r.get("status"),
            (r.get("reason") or "-")[:160]] for r in sorted(records, key=lambda r: r["name"]) if not r.get("success")]
    failures = markdown_table(["assembly", "parts", "status", "reason"], bad or [["none", "", "", ""]])
    return {"main": main, "failures": failures}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=FULL_CORPUS["count"], help="assemblies to generate (default 60)")
    parser.add_argument("--seed", type=int, default=FULL_CORPUS["seed"], help="corpus seed (default 0)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--relations", default="extract", choices=("extract", "truth", "learned", "none"))
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per assembly")
    parser.add_argument("--out", type=Path, default=None, help="keep glare bench's folder here (default: temporary)")
    parser.add_argument("--quick", action="store_true", help="4 assemblies of at most 12 parts (smoke run)")
    parser.add_argument("--results", action="store_true", help="write bench/results/bench_corpus.json and .md")
    args = parser.parse_args(argv)
    from glare.bench import BenchOptions, run

    folder = corpus(**QUICK_CORPUS) if args.quick else corpus("all", args.count, args.seed)
    options = BenchOptions(timeout_s=args.timeout, relations=args.relations, pictures=False, seed=args.seed,
                           validator="glare:validate")

    def show(item):
        print(f"  {item['name']:24s} {item.get('parts') or '-':>4} parts  {item['status']:8s} "
              f"{item['wall_s']:6.1f} s  {(item.get('reason') or '')[:80]}", flush=True)

    with tempfile.TemporaryDirectory(prefix="glare-bench-corpus-") as tmp:
        out = args.out or Path(tmp)
        records = run(folder, out, workers=args.workers, options=options, resume=False, on_record=show)
    tables = _tables(records)
    print(tables["main"])
    print(tables["failures"])
    if args.results:
        slim = [{k: v for k, v in r.items() if k not in ("plan_json", "thumbnail_png")} for r in records]
        parts = sorted(r["parts"] for r in records if r.get("parts") is not None)
        write_results("bench_corpus", {"options": dataclasses.asdict(options),
                                       "records": slim}, tables,
                      title="Benchmark by part count on a generated corpus", quick=args.quick,
                      data=f"{corpus_description(folder)}: {len(records)} assemblies of "
                           f"{parts[0] if parts else '?'}-{parts[-1] if parts else '?'} parts "
                           f"({sum(parts)} in all); glare bench --workers {args.workers} --relations "
                           f"{args.relations}, no pictures; planner seed {args.seed}",
                      notes=["success: every part removed and glare.validate accepts the plan. Medians over the "
                             "assemblies that returned a plan; plan s = glare.plan only (the paper's t_AG), "
                             "end-to-end = load, relations, plan, optimise, validate in the child process. The "
                             "paper's columns: its table 4, on ASAP's test set (240 assemblies) on a Ryzen 7 "
                             "5700X; other data, other hardware. Interlocked assemblies cannot come apart by "
                             "translations; they fail on purpose."])
    return 0


if __name__ == "__main__":
    sys.exit(main())
