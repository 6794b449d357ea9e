"""Paper table 2: strict planning per source of relations and ISO 2768 tolerance class.

    python bench/learned_planning.py --results            # glare generate --count 10 --seed 7 --tolerance-variants
    python bench/learned_planning.py --results --quick    # 3 assemblies of at most 12 parts, classes none, v
    python bench/learned_planning.py CORPUS --classes none,m --variants 2 --json out.json
    python bench/learned_planning.py --fallback ...       # the old, non-strict mode (whole-sphere fallback)

The corpus is generated inside the script from a seed the shipped model never saw (it was
trained on ``--seed 0`` corpora): ``glare generate --family all --count 10 --seed 7
--tolerance-variants``, cached under ``bench/.corpus/``. A CORPUS folder given instead must
hold ``variants/`` (``glare generate --tolerance-variants``) for the classes f/m/c/v.

Cases: every assembly as generated (class ``none``), and per class f, m, c, v
``--variants`` of the generator's tolerance variants (:mod:`glare.generate.variants`: one
part of a related pair moved by that class's ISO 2768 bound for its diagonal, plus or
minus along the pair's relation direction), drawn with ``default_rng([seed, assembly,
class])`` and applied to the whole assembly. Each case is planned with four sources of
relations:

* ``none``: an empty relational model (no part is held; every direction is a candidate);
* ``true``: the generator's ``relations.json`` (kept under the displacement, as the paper
  keeps its annotations);
* ``geometric``: :func:`glare.extract_relations` on the displaced assembly, nothing
  declared threaded;
* ``learned``: :func:`glare.learning.extract_learned_relations` with the shipped model
  (``--model`` for another checkpoint).

Planning is strict by default (``glare.plan(..., fallback=False)``, the paper's setting: the
relations alone decide where a part may go); ``--fallback`` retries stuck parts along the
whole sphere. Success = every part removed and the validator (``glare.validate``) accepts
the plan (a plan that leaves parts in place fails without being validated). A case is
*separable* when some plan of it succeeded (any source), or else a non-strict plan with the
true relations succeeds; shares are given over separable cases.
Explicit seeds; the cases run in ``--workers`` processes, one torch thread each.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from _provenance import corpus, corpus_description, markdown_table, write_results

CLASSES = ("none", "f", "m", "c", "v")
SOURCES = ("none", "true", "geometric", "learned")
#: Paper table 2 (learned relations, no annotation): (success, failed) per class.
PAPER = {"overall": (146, 58), "none": (10, 2), "f": (33, 15), "m": (34, 14), "c": (35, 13), "v": (34, 14)}
FULL = {"family": "all", "count": 10, "seed": 7, "variants": True}
QUICK = {"family": "all", "count": 3, "seed": 7, "parts_max": 12, "variants": True}


def cases(folder: Path, classes, per_class: int, seed: int) -> list[dict]:
    """One dict per (assembly, class, variant): name, translational, class, variant (None for none)."""
    with (folder / "index.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for i, row in enumerate(rows):
        name = row["name"]
        feasible = row.get("translational", "true") != "false"
        size = int(row.get("parts") or 0)
        for k, cls in enumerate(CLASSES):
            if cls not in classes:
                continue
            if cls == "none":
                out.append({"assembly": name, "translational": feasible, "class": cls, "variant": None, "size": size})
                continue
            pool = []
            for doc in sorted((folder / "variants" / name).glob("*/variants.json")):
                record = json.loads(doc.read_text())
                pool += [dict(v, pair=record["pair"]) for v in record["variants"] if v["class"] == cls]
            if not pool:
                raise SystemExit(f"{folder}/variants/{name} has no class-{cls} variants; "
                                 "generate the corpus with --tolerance-variants")
            rng = np.random.default_rng([seed, i, k])
            for j in rng.choice(len(pool), size=min(per_class, len(pool)), replace=False):
                out.append({"assembly": name, "translational": feasible, "class": cls, "variant": pool[int(j)],
                            "size": size})
    return out


_SEGMENTER = {}


def _init_worker() -> None:
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass


def _segmenter(model):
    if model not in _SEGMENTER:
        from glare.learning.predict import DEFAULT_MODEL
        from glare.learning.train import RelationSegmenter

        _SEGMENTER[model] = RelationSegmenter.load(model or DEFAULT_MODEL, best=True)
    return _SEGMENTER[model]


def _verdict(assembly, relations, *, fallback: bool, seed: int, interference: float) -> dict:
    from glare import RunOptions, run

    t0 = time.perf_counter()
    try:
        # A partial plan fails whatever the validator says: not validated, to save time.
        result = run(assembly, RunOptions(strict=not fallback, seed=seed, interference=interference,
                                          validate_partial=False), relations=relations)
    except Exception as exc:  # noqa: BLE001 - a planner crash is a failed case, recorded with its reason
        return {"success": False, "removed": 0, "valid": None, "reason": f"{type(exc).__name__}: {exc}",
                "plan_s": time.perf_counter() - t0}
    plan, times = result.plan, result.timings
    removed = sum(len(s.parts) for s in plan.steps)
    if not plan.success:
        stuck = plan.unremoved[0]
        return {"success": False, "removed": removed, "valid": None, "plan_s": times["plan_s"], "validate_s": 0.0,
                "reason": f"{len(plan.unremoved)} stuck, e.g. {stuck.part}: {stuck.reason}"[:240]}
    report = result.validation
    reason = "" if report.valid else "validator: " + "; ".join(str(f) for f in list(report.failures)[:1])
    return {"success": bool(report.valid), "removed": removed, "valid": bool(report.valid),
            "reason": reason[:240], "plan_s": times["plan_s"], "validate_s": times.get("validate_s", 0.0)}


def run_case(job: dict) -> dict:
    """Plan one case with every source; the record of :func:`main`'s rows."""
    from glare import extract_relations
    from glare.learning import extract_learned_relations
    from glare.learning.dataset import load_corpus_item
    from glare.model import RelationalModel
    from glare.relations import compare

    folder = Path(job["corpus"]) / job["assembly"]
    assembly, truth = load_corpus_item(folder)
    variant = job["variant"]
    if variant is not None:
        assembly = assembly.replace_part(assembly.part(variant["part"]).translated(variant["offset"]))
    slack = 0.0 if variant is None else float(variant["tolerance"])
    times, relations = {}, {"none": RelationalModel(), "true": truth}
    t0 = time.perf_counter()
    relations["geometric"] = extract_relations(assembly)
    times["geometric"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    relations["learned"] = extract_learned_relations(assembly, segmenter=_segmenter(job["model"]), seed=job["seed"])
    times["learned"] = time.perf_counter() - t0
    record = {k: job[k] for k in ("assembly", "translational", "class")}
    record.update(variant=None if variant is None else variant["name"], parts=len(assembly), runs={}, scores={})
    for source in SOURCES:
        run = _verdict(assembly, relations[source], fallback=job["fallback"], seed=job["seed"],
                       interference=job["interference"])
        run["relations"] = len(relations[source])
        run["extract_s"] = times.get(source, 0.0)
        record["runs"][source] = run
        if source in ("geometric", "learned"):
            scores = compare(relations[source], truth, max_distance=1.0 + slack)
            record["scores"][source] = {t: {k: scores[t][k] for k in ("tp", "predicted", "truth")}
                                        for t in ("congruent", "concentric", "screwed", "all")}
    separable = any(r["success"] for r in record["runs"].values())
    how = "a plan above"
    if not separable and not job["fallback"]:
        check = _verdict(assembly, truth, fallback=True, seed=job["seed"], interference=job["interference"])
        separable, how = check["success"], "non-strict plan with the true relations"
    record["separable"], record["separable_by"] = bool(separable), how if separable else None
    return record


def _cell(ok: int, n: int) -> str:
    return f"{ok}/{n} ({100 * ok / n:.1f} %)" if n else "-"


def _tables(rows: list[dict], classes, strict: bool) -> dict[str, str]:
    cols = ["overall", *classes]
    sel = {c: [r for r in rows if (c == "overall" or r["class"] == c) and r["separable"]] for c in cols}
    every = {c: [r for r in rows if c == "overall" or r["class"] == c] for c in cols}
    names = {"none": "none (geometry alone)", "true": "true (generator's relations.json)",
             "geometric": "geometric (glare.extract_relations)", "learned": "learned (shipped model)"}
    body = [["separable cases / all cases", *(f"{len(sel[c])}/{len(every[c])}" for c in cols)]]
    for source in SOURCES:
        body.append([names[source], *(_cell(sum(r["runs"][source]["success"] for r in sel[c]), len(sel[c]))
                                      for c in cols)])
    paper_cols = [PAPER.get(c if c != "none" else "none") for c in cols]
    body.append(["paper: learned, no annotation (all cases)",
                 *("-" if p is None else _cell(p[0], p[0] + p[1]) for p in paper_cols)])
    header = ["relations (" + ("strict" if strict else "with whole-sphere fallback") + ")",
              *("no tolerance" if c == "none" else c for c in cols)]
    main = markdown_table(header, body)
    score_rows = []
    for source in ("geometric", "learned"):
        cells = []
        for t in ("congruent", "concentric", "screwed", "all"):
            tp = sum(r["scores"][source][t]["tp"] for r in rows)
            pr = sum(r["scores"][source][t]["predicted"] for r in rows)
            tr = sum(r["scores"][source][t]["truth"] for r in rows)
            cells.append(f"{tp / pr if pr else 1:.3f} / {tp / tr if tr else 1:.3f}")
        score_rows.append([source, *cells])
    scores = markdown_table(["relations", "congruent P / R", "concentric P / R", "screwed P / R", "all P / R"],
                            score_rows)
    return {"main": main, "relations": scores}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("corpus", nargs="?", type=Path, help="corpus with variants/ (default: generated, seed 7)")
    parser.add_argument("--model", type=Path, default=None, help="checkpoint (default: the shipped model)")
    parser.add_argument("--classes", default=",".join(CLASSES), help="of none,f,m,c,v (default all)")
    parser.add_argument("--variants", type=int, default=1, help="tolerance variants per assembly and class (default 1)")
    parser.add_argument("--max-parts", type=int, default=None, help="skip assemblies with more parts")
    parser.add_argument("--fallback", action="store_true",
                        help="plan with the whole-sphere fallback (non-strict; the default is strict)")
    parser.add_argument("--interference", type=float, default=0.0, help="passed to plan")
    parser.add_argument("--seed", type=int, default=0, help="variant draws, point sampling, planning (default 0)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="3 small assemblies, classes none and v (smoke run)")
    parser.add_argument("--results", action="store_true", help="write bench/results/learned_planning.json and .md")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    if args.quick and args.classes == ",".join(CLASSES):
        args.classes = "none,v"
    classes = [c for c in CLASSES if c in args.classes.split(",")]
    folder = args.corpus or corpus(**(QUICK if args.quick else FULL))
    jobs = cases(folder, classes, args.variants, args.seed)
    if args.max_parts:
        with (folder / "index.csv").open(newline="") as f:
            small = {r["name"] for r in csv.DictReader(f) if int(r["parts"]) <= args.max_parts}
        jobs = [j for j in jobs if j["assembly"] in small]
    for job in jobs:
        job.update(corpus=str(folder), model=str(args.model) if args.model else None, seed=args.seed,
                   fallback=args.fallback, interference=args.interference)
    print(f"{len(jobs)} cases from {folder}, {'non-strict' if args.fallback else 'strict'} planning", flush=True)
    rows = []
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, args.workers), initializer=_init_worker) as pool:
        # Largest first, so the workers finish together; the rows keep the cases' order.
        futures = {i: pool.submit(run_case, jobs[i]) for i in sorted(range(len(jobs)), key=lambda i: -jobs[i]["size"])}
        for future in as_completed(futures.values()):
            row = future.result()
            runs = " ".join(f"{s}={'ok' if row['runs'][s]['success'] else 'no'}" for s in SOURCES)
            print(f"{row['assembly']:>16} {row['class']:>4} {row['variant'] or '':>24} parts {row['parts']:>3} "
                  f"separable {row['separable']!s:>5} {runs}", flush=True)
        rows = [futures[i].result() for i in range(len(jobs))]
    seconds = time.perf_counter() - start
    tables = _tables(rows, classes, strict=not args.fallback)
    print(tables["main"])
    print(tables["relations"])
    payload = {"classes": classes, "variants_per_class": args.variants, "strict": not args.fallback,
               "seconds": seconds, "rows": rows}
    if args.json:
        args.json.write_text(json.dumps(payload, indent=1) + "\n", encoding="utf-8")
    if args.results:
        described = corpus_description(folder) if (folder / "done.json").is_file() else str(folder)
        n_asm = len({r["assembly"] for r in rows})
        write_results("learned_planning", payload, tables, quick=args.quick,
                      title="Planning per source of relations and tolerance class (paper table 2)",
                      data=f"{described}: {n_asm} assemblies the shipped model never saw (it was trained on seed-0 "
                           f"corpora); per class {', '.join(c for c in classes if c != 'none')}: {args.variants} "
                           f"generator tolerance variant(s) per assembly; "
                           f"{'strict planning (fallback=False)' if not args.fallback else 'non-strict planning'}"
                           f"; seed {args.seed}; {seconds:.0f} s with {args.workers} workers",
                      notes=["success = every part removed and glare.validate accepts the plan; shares are over "
                             "separable cases: those some plan took apart, or else a non-strict plan with the true "
                             "relations. A tolerance variant moves one part of one related pair by the class's "
                             "ISO 2768 bound (glare.generate.variants). The paper's row is its table 2: learned "
                             "relations on its own test assemblies (204, real CAD pairs with added parts), over all "
                             "cases, not only separable ones. Relation P / R: against the true relations, over all "
                             "cases, origin threshold 1 mm plus the variant's displacement."])
    return 0


if __name__ == "__main__":
    sys.exit(main())
