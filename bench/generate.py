"""Time the assembly generator and print what it made.

    python bench/generate.py                      # --family all --count 100, then a 300-part scale assembly
    python bench/generate.py --count 20 --workers 1 --compare 20

Prints per-family part and relation statistics, the wall time of the corpus (self-check
included) and of one 300-part ``scale`` assembly, and with ``--compare N`` the precision
and recall of ``glare.relations.extract_relations`` on the STEP files of the first N
assemblies against their true relations. Writes the numbers as JSON (``--json``) with
the command, git commit and CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from _provenance import git_commit as _commit


def _compare(out: Path, rows: list[dict], count: int) -> dict:
    from glare.io import load_assembly, read_relations
    from glare.relations import compare, extract_relations

    totals = defaultdict(lambda: {"tp": 0, "predicted": 0, "truth": 0})
    extras, misses = [], []
    start = time.perf_counter()
    for row in rows[:count]:
        folder = out / row["name"]
        truth = read_relations(folder / "relations.json")
        predicted = extract_relations(load_assembly(folder / f"{row['name']}.step"), threaded=truth.threaded)
        scores = compare(predicted, truth)
        for kind in ("congruent", "concentric", "screwed", "all"):
            for key in ("tp", "predicted", "truth"):
                totals[kind][key] += scores[kind][key]
        extras += [(row["name"], r.type.value, r.parts, round(r.clearance, 3)) for r in scores["extra"]]
        misses += [(row["name"], r.type.value, r.parts) for r in scores["missed"]]
    result = {kind: {"precision": t["tp"] / t["predicted"] if t["predicted"] else 1.0,
                     "recall": t["tp"] / t["truth"] if t["truth"] else 1.0, **t} for kind, t in totals.items()}
    result["assemblies"] = min(count, len(rows))
    result["seconds"] = time.perf_counter() - start
    result["extra"] = extras[:50]
    result["missed"] = misses[:50]
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--family", default="all")
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None, help="corpus folder (default: a temporary one)")
    parser.add_argument("--scale-parts", type=int, default=300, help="size of the single scale assembly (0: skip)")
    parser.add_argument("--compare", type=int, default=0, help="compare extraction on the first N assemblies")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)

    from glare.generate import generate_assembly, generate_corpus
    from glare.generate.writer import write_generated

    tmp = None
    out = args.out
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="glare-gen-")
        out = Path(tmp.name)
    start = time.perf_counter()
    rows = [item.row for item in generate_corpus(out, args.family, args.count, args.seed, workers=args.workers)]
    corpus_s = time.perf_counter() - start
    parts = np.array([r["parts"] for r in rows])
    print(f"corpus: {len(rows)} assemblies ({args.family}, seed {args.seed}, {args.workers} workers) "
          f"in {corpus_s:.1f} s = {corpus_s / len(rows):.2f} s each; parts min/median/max "
          f"{parts.min()}/{int(np.median(parts))}/{parts.max()}, total {parts.sum()}")
    print(f"{'family':12} {'n':>3} {'parts':>9} {'congruent':>9} {'concentric':>10} {'screwed':>7} {'interlocked':>11}")
    families = {}
    for family in sorted({r["family"] for r in rows}):
        items = [r for r in rows if r["family"] == family]
        p = [r["parts"] for r in items]
        stats = {"assemblies": len(items), "parts_min": min(p), "parts_max": max(p),
                 **{k: sum(r[k] for r in items) for k in ("congruent", "concentric", "screwed")},
                 "interlocked": sum(r["translational"] == "false" for r in items)}
        families[family] = stats
        print(f"{family:12} {stats['assemblies']:3d} {stats['parts_min']:4d}-{stats['parts_max']:<4d} {stats['congruent']:9d} "
              f"{stats['concentric']:10d} {stats['screwed']:7d} {stats['interlocked']:11d}")
    totals = {k: sum(f[k] for f in families.values()) for k in ("congruent", "concentric", "screwed")}
    print(f"relations: {totals}")
    result = {"command": " ".join([sys.executable, *sys.argv]), "commit": _commit(), "cpu": platform.processor() or
              platform.machine(), "cpus": os.cpu_count(), "corpus_s": corpus_s, "count": len(rows),
              "parts": {"min": int(parts.min()), "median": float(np.median(parts)), "max": int(parts.max()),
                        "total": int(parts.sum())}, "families": families, "relations": totals}
    if args.scale_parts:
        start = time.perf_counter()
        gen = generate_assembly("scale", args.seed, parts_min=args.scale_parts, parts_max=args.scale_parts)
        made_s = time.perf_counter() - start
        with tempfile.TemporaryDirectory(prefix="glare-scale-") as scale_dir:
            write_generated(gen, scale_dir)
        scale_s = time.perf_counter() - start
        print(f"scale: {len(gen.parts)} parts, {sum(gen.relations.counts().values())} relations "
              f"{gen.relations.counts()}: generated and checked in {made_s:.1f} s, written in {scale_s - made_s:.1f} s")
        result["scale"] = {"parts": len(gen.parts), "relations": gen.relations.counts(), "generate_check_s": made_s,
                           "total_s": scale_s}
    if args.compare:
        cmp = _compare(out, rows, args.compare)
        print(f"extraction vs truth on {cmp['assemblies']} assemblies ({cmp['seconds']:.1f} s):")
        for kind in ("congruent", "concentric", "screwed", "all"):
            c = cmp[kind]
            print(f"  {kind:10} precision {c['precision']:.4f} recall {c['recall']:.4f} "
                  f"(tp {c['tp']}, predicted {c['predicted']}, truth {c['truth']})")
        for item in cmp["extra"][:10]:
            print("  extra ", *item)
        for item in cmp["missed"][:10]:
            print("  missed", *item)
        result["extraction"] = cmp
    if args.json:
        args.json.write_text(json.dumps(result, indent=1, default=str) + "\n")
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
