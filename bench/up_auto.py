"""``--up auto`` against ``+z`` up: steps needing a hand, parts removed, the axis chosen.

    python bench/up_auto.py --results           # every STEP/mesh assembly under ../shared/data, gravity family (20)
    python bench/up_auto.py --results --quick   # the two pens and 4 of the gravity family (smoke run)

Each assembly runs :func:`glare.run` twice, with ``up=(0, 0, 1)`` (the default) and with
``up="auto"`` (:mod:`glare.planning.orientation`): relations extracted geometrically for the
shared assemblies, the truth's for the generated gravity family (+z up by construction);
group moves on, as ``glare plan`` does. ``auto`` counts as worse where it removes fewer parts
or leaves more steps needing a hand. Seeded; no optimiser, no validator.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

from _provenance import SHARED, corpus, corpus_description, markdown_table, shared_note, write_results

QUICK = ("freecad-aplan/001_bourjault_pen_simple", "freecad-aplan/002_bourjault_pen_complex")


def _shared() -> list[tuple[str, Path]]:
    out = []
    for folder in sorted(p for p in SHARED.glob("*/*") if p.is_dir()):
        step = sorted([*folder.glob("*.step"), *folder.glob("*.stp")])
        if step:
            out.append((str(folder.relative_to(SHARED)), step[0]))
        elif (folder / "config.json").is_file() or list(folder.glob("*.obj")):
            out.append((str(folder.relative_to(SHARED)), folder))
    return out


def _compare(name: str, assembly, relations, seed: int) -> dict:
    import glare

    row = {"assembly": name, "parts": len(assembly)}
    for label, up in (("z", (0.0, 0.0, 1.0)), ("auto", "auto")):
        t0 = time.perf_counter()
        options = glare.RunOptions(groups=True, up=up, seed=seed, validate=False)
        result = glare.run(assembly, options, relations=relations)
        final = result.final
        row[f"{label}_removed"] = sum(len(s.parts) for s in final.steps)
        row[f"{label}_holds"] = len(final.holds)
        row[f"{label}_s"] = round(time.perf_counter() - t0, 2)
        if result.up_choice is not None:
            row["chosen"] = result.up_choice.chosen.label
            row["reason"] = result.up_choice.reason
    row["worse"] = row["auto_removed"] < row["z_removed"] or row["auto_holds"] > row["z_holds"]
    row["better"] = not row["worse"] and (row["auto_removed"] > row["z_removed"] or row["auto_holds"] < row["z_holds"])
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", action="store_true", help="write bench/results/up_auto.json and .md")
    parser.add_argument("--quick", action="store_true", help="the two pens and 4 gravity assemblies")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    from glare.io import load_assembly, read_relations

    rows = []
    note = shared_note()
    shared = [] if note else [(n, p) for n, p in _shared() if not args.quick or n in QUICK]
    for name, path in shared:
        row = {"corpus": "shared", **_compare(name, load_assembly(path), "extract", args.seed)}
        rows.append(row)
        print(row, flush=True)
    count = 4 if args.quick else 20
    gravity = corpus("gravity", count, 7)
    with (gravity / "index.csv").open(newline="") as f:
        names = [r["name"] for r in csv.DictReader(f)]
    for name in names:
        assembly = load_assembly(gravity / name / "meshes")
        relations = read_relations(gravity / name / "relations.json", assembly)
        truth = json.loads((gravity / name / "truth.json").read_text())
        assert tuple(truth.get("up", (0, 0, 1))) == (0, 0, 1)
        row = {"corpus": "gravity", **_compare(name, assembly, relations, args.seed)}
        rows.append(row)
        print(row, flush=True)

    body = [[r["corpus"], r["assembly"], r["parts"], f"{r['z_removed']} / {r['z_holds']}",
             f"{r['auto_removed']} / {r['auto_holds']}", r.get("chosen", "-"),
             "worse" if r["worse"] else "better" if r["better"] else "same", f"{r['z_s']:.1f} / {r['auto_s']:.1f}"]
            for r in rows]
    table = markdown_table(["corpus", "assembly", "parts", "+z: removed / held steps", "auto: removed / held steps",
                            "auto chose", "auto vs +z", "run s (+z / auto)"], body)
    summary = markdown_table(["corpus", "assemblies", "auto better", "auto same", "auto worse"], [
        [c, len(sub), sum(r["better"] for r in sub), sum(not r["better"] and not r["worse"] for r in sub),
         sum(r["worse"] for r in sub)]
        for c in ("shared", "gravity") if (sub := [r for r in rows if r["corpus"] == c])])
    if args.results:
        write_results("up_auto", {"rows": rows}, {"main": summary, "rows": table}, title="--up auto against +z",
                      data=f"../shared/data ({len(shared)} assemblies, relations extracted); "
                           f"{corpus_description(gravity)} (true relations); group moves on, seed {args.seed}",
                      quick=args.quick, notes=[n for n in (note,) if n] + [
                          "held steps: steps of the final assembly order that need a hand to hold a part "
                          "(glare.planning.stability); auto is worse where it removes fewer parts or holds more."])
    print(summary)
    print(table)


if __name__ == "__main__":
    main()
