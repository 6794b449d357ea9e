"""Gravity-stable assembly orders (issue 17): how many plans stand up in every state?

    python bench/stability.py --results            # gravity family (20) and all families (20), seed 7
    python bench/stability.py --results --quick    # 4 of each
    python bench/stability.py --picture docs/held_step.png   # the README's picture (example:shaft_bearings)

Each generated assembly is planned with its true relations and group moves
(``glare.run(..., RunOptions(groups=True, modules=True, up=(0, 0, 1)))``, which orders the result for stability) and
its assembly order judged three ways by the rule of :mod:`glare.planning.stability`:

- the planner's own order, reversed (what every earlier version produced);
- the stable order (``Result.stabilized``, or the planner's order when it already was);
- that order optimised for robot time (``glare.optimize``, which keeps what holds a part
  before it), checked again.

A plan counts as stable when no state needs a hand to hold a part. For the gravity family
the truth's ``stable_before`` pairs (support before what rests on it) are checked against
the final order too. Only the gravity family keeps +z up; the other families are rotated at
random, so their "up" is arbitrary: that row measures how often the rule finds holds at all.
"""

from __future__ import annotations

import argparse
import csv
import json
import time

from _provenance import corpus, corpus_description, markdown_table, write_results


def _judge(folder, name) -> dict:
    import glare
    from glare.io import load_assembly, read_relations

    assembly = load_assembly(folder / name / "meshes")
    relations = read_relations(folder / name / "relations.json", assembly)
    truth = json.loads((folder / name / "truth.json").read_text())
    up = tuple(truth.get("up", (0.0, 0.0, 1.0)))
    t0 = time.perf_counter()
    options = glare.RunOptions(groups=True, modules=True, up=up, optimize=True, validate=True)
    result = glare.run(assembly, options, relations=relations)
    seconds = time.perf_counter() - t0
    stable = result.stabilized or result.plan
    final = result.final
    order = final.assembly_order
    pairs = [(a, b) for a, b in truth.get("stable_before", []) if a in order and b in order]
    return {
        "assembly": name, "family": truth["family"], "parts": len(assembly), "complete": result.plan.success,
        "valid": bool(result.valid),
        "planner_stable": not result.plan.holds, "stable_stable": not stable.holds, "final_stable": not final.holds,
        "planner_hold_parts": len({p for s in result.plan.steps for p in s.hold}),
        "final_hold_parts": len({p for s in final.steps for p in s.hold}),
        "truth_pairs": len(pairs), "truth_pairs_kept": sum(order.index(a) < order.index(b) for a, b in pairs),
        "stability_s": result.timings.get("stability_s", 0.0), "run_s": seconds,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", action="store_true", help="write bench/results/stability.json and .md")
    parser.add_argument("--quick", action="store_true", help="4 assemblies per corpus (smoke run)")
    parser.add_argument("--picture", help="write the first held step of example:shaft_bearings here (PNG), and stop")
    args = parser.parse_args()

    if args.picture:
        from PIL import Image

        import glare
        from glare.report.pictures import render_hold

        result = glare.run("example:shaft_bearings", glare.RunOptions(optimize=True, validate=False))
        final = result.final
        step = next(s for s in reversed(final.steps) if s.hold)
        Image.fromarray(render_hold(result.assembly, final, step, width=640, height=420)).save(args.picture)
        print(f"wrote {args.picture}: {final.assembly_name}, hold {', '.join(step.hold)}")
        return

    count = 4 if args.quick else 20
    folders = [corpus("gravity", count, 7), corpus("all", count, 7)]
    rows = []
    for folder in folders:
        with (folder / "index.csv").open(newline="") as f:
            names = [row["name"] for row in csv.DictReader(f)]
        for name in names:
            row = {"corpus": folder.name.split("-")[0], **_judge(folder, name)}
            rows.append(row)
            print(f"{name}: {row['parts']} parts; planner order {'stable' if row['planner_stable'] else 'needs holds'}"
                  f", final {'stable' if row['final_stable'] else 'needs holds'}, valid {row['valid']}", flush=True)

    def share(subset, key):
        k = sum(r[key] for r in subset)
        return f"{k}/{len(subset)} ({100.0 * k / max(len(subset), 1):.1f} %)"

    body = []
    for label, subset in (("--family gravity (modules and gravity traps, +z up)",
                           [r for r in rows if r["corpus"] == "gravity"]),
                          ("--family all (random orientation but for gravity's)", [r for r in rows if r["corpus"] == "all"])):
        if not subset:
            continue
        kept = sum(r["truth_pairs_kept"] for r in subset)
        total = sum(r["truth_pairs"] for r in subset)
        body.append([label, len(subset), share(subset, "planner_stable"), share(subset, "stable_stable"),
                     share(subset, "final_stable"), share(subset, "valid"),
                     f"{kept}/{total}" if total else "-",
                     f"{sorted(r['stability_s'] for r in subset)[len(subset) // 2]:.2f}"])
    table = markdown_table(["corpus", "plans", "no hold: planner's order", "no hold: stable order",
                            "no hold: optimised", "complete and valid", "truth support pairs kept",
                            "median stability s"], body)
    if args.results:
        write_results("stability", {"rows": rows}, {"main": table}, title="Gravity-stable assembly orders",
                      data="; ".join(corpus_description(f) for f in folders) + f" ({count} each), true relations, "
                           "group moves on", quick=args.quick,
                      notes=["no hold: no state of the assembly order needs a hand to hold a part "
                             "(glare.planning.stability). The planner's order is the reversed disassembly as planned; "
                             "the stable order is glare.run's Result.stabilized; optimised is glare.optimize on it, "
                             "checked again.",
                             "truth support pairs kept: the gravity family's stable_before pairs placed in that order "
                             "in the final plan."])
    else:
        print(table)


if __name__ == "__main__":
    main()
