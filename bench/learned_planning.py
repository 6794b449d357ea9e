"""Planning with learned relations only (paper table 2): success per tolerance class.

    python bench/learned_planning.py /work/data/gen100 --dataset pairs/ --split test \
        --classes none,m,v --json learned-planning.json

For every assembly of the dataset's split (or every assembly folder of the corpus when
``--dataset`` is left out): displace it for each tolerance class (``none`` is the CAD
as generated; for class f/m/c/v each part moves by that class's ISO 2768 bound for its
diagonal, along the direction of one of its true relations, with a random sign), extract
relations with the network only (no geometric extraction, no human), plan, optimise
nothing, and validate the plan. Success = the validator accepts the plan and every part
was removed. The relation accuracy against the (unmoved) truth is recorded too.
Explicit seeds; prints a table and writes JSON with the command, commit and CPU.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from _provenance import git_commit as _git_commit, cpu as _cpu


def displaced(assembly, truth, cls: str, rng: np.random.Generator):
    """The assembly with every part moved by its ISO 2768 class bound along one of its relations."""
    from glare.tolerances import tolerance

    if cls == "none":
        return assembly
    for part in assembly.parts:
        own = truth.of_part(part.name)
        if not own:
            continue
        relation = own[int(rng.integers(len(own)))]
        offset = rng.choice([-1.0, 1.0]) * tolerance(part.diagonal, cls) * relation.direction
        assembly = assembly.replace_part(part.translated(offset))
    return assembly


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("corpus", type=Path, help="corpus folder (assembly folders with relations.json)")
    parser.add_argument("--dataset", type=Path, help="dataset folder: use its split's assemblies")
    parser.add_argument("--split", default="test")
    parser.add_argument("--model", type=Path, default=None, help="checkpoint (default: the shipped model)")
    parser.add_argument("--classes", default="none,f,m,c,v")
    parser.add_argument("--max-parts", type=int, default=None, help="skip assemblies with more parts")
    parser.add_argument("--interference", type=float, default=0.0, help="passed to plan and validate")
    parser.add_argument("--relations", default="learned", choices=("learned", "truth"),
                        help="truth: plan with the true relations instead, the control for the same displacements")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)

    from glare.learning.data import corpus_folders, load_corpus_item
    from glare.learning.predict import DEFAULT_MODEL, extract_learned_relations
    from glare.learning.train import RelationSegmenter
    from glare.planning import plan, validate
    from glare.relations.metrics import compare
    from glare.tolerances import tolerance

    seg = RelationSegmenter.load(args.model or DEFAULT_MODEL, best=True) if args.relations == "learned" else None
    if args.dataset:
        info = json.loads((args.dataset / "dataset.json").read_text())
        names = info["splits"][args.split]["assemblies"]
    else:
        names = [f.name for f in corpus_folders(args.corpus)]
    classes = args.classes.split(",")
    rows = []
    for name in names:
        assembly, truth = load_corpus_item(args.corpus / name)
        if args.max_parts and len(assembly) > args.max_parts:
            continue
        truth_file = args.corpus / name / "truth.json"
        # Interlocked assemblies cannot come apart by translations; they count apart.
        feasible = json.loads(truth_file.read_text()).get("translational", True) if truth_file.is_file() else True
        for cls in classes:
            rng = np.random.default_rng([args.seed, len(rows)])
            moved = displaced(assembly, truth, cls, rng)
            t0 = time.perf_counter()
            learned = extract_learned_relations(moved, segmenter=seg) if args.relations == "learned" else truth
            t1 = time.perf_counter()
            try:
                result = plan(moved, learned, interference=args.interference, seed=args.seed)
                report = validate(moved, result, interference=args.interference)
                success, reason = bool(result.success and report.valid), "" if report.valid else "invalid plan"
                removed = len(result.steps)
            except Exception as exc:  # a planner crash is a failed case here, recorded with its reason
                success, reason, removed = False, f"{type(exc).__name__}: {exc}", 0
            t2 = time.perf_counter()
            # Parts moved by up to the class bound: the origin threshold grows by twice it.
            slack = 0.0 if cls == "none" else 2 * max(tolerance(p.diagonal, cls) for p in assembly.parts)
            scores = compare(learned, truth, max_distance=1.0 + slack)
            rows.append({"assembly": name, "class": cls, "parts": len(assembly), "feasible": feasible,
                         "success": success,
                         "removed": removed, "reason": reason, "relations": len(learned),
                         "recall": {k: scores[k]["recall"] for k in ("congruent", "concentric", "screwed", "all")},
                         "extract_s": t1 - t0, "plan_s": t2 - t1})
            print(f"{name:>20} {cls:>4} parts {len(assembly):>3} feasible {feasible!s:>5} success {success!s:>5} "
                  f"removed {removed:>3} "
                  f"relation recall {scores['all']['recall']:.2f} ({t1 - t0:.1f}+{t2 - t1:.1f} s) {reason}",
                  flush=True)
    print(f"translationally feasible assemblies only ({sum(r['feasible'] for r in rows)} of {len(rows)} runs)")
    print(f"{'class':>6} {'success':>8} {'failed':>7} {'rate':>6}")
    summary = {}
    for cls in ["all", *classes]:
        sel = [r for r in rows if (cls == "all" or r["class"] == cls) and r["feasible"]]
        ok = sum(r["success"] for r in sel)
        summary[cls] = {"success": ok, "failed": len(sel) - ok, "rate": ok / len(sel) if sel else float("nan")}
        print(f"{cls:>6} {ok:>8} {len(sel) - ok:>7} {summary[cls]['rate']:>6.1%}")
    if args.json:
        args.json.write_text(json.dumps({
            "command": " ".join([sys.executable, *sys.argv]), "commit": _git_commit(), "cpu": _cpu(),
            "summary": summary, "rows": rows,
        }, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
