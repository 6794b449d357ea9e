"""Group moves on assemblies no translation of single parts takes apart (issue 17).

    python bench/groups.py --results            # glare generate --family interlocked --count 20 --seed 7
    python bench/groups.py --results --quick    # 4 assemblies
    python bench/groups.py --quick --picture docs/group_move.png   # the README's picture

Each assembly is planned twice with its true relations: one part at a time (the default)
and with ``groups=True`` (parts that block each other leave as one unit). A plan counts
when every part is removed and the independent checker (``glare.verify.validate``)
accepts it; the groups that never come apart are counted from the plan's warnings.
"""

from __future__ import annotations

import argparse
import csv
import time

from _provenance import corpus, corpus_description, markdown_table, write_results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", action="store_true", help="write bench/results/groups.json and .md")
    parser.add_argument("--quick", action="store_true", help="4 assemblies (smoke run)")
    parser.add_argument("--picture", help="write the group step of the largest assembly here (PNG)")
    args = parser.parse_args()

    import glare
    from glare.io import load_assembly, read_relations
    from glare.verify import validate

    folder = corpus("interlocked", 4 if args.quick else 20, 7)
    with (folder / "index.csv").open(newline="") as f:
        names = [row["name"] for row in csv.DictReader(f)]
    rows = []
    biggest = None
    for name in names:
        assembly = load_assembly(folder / name / "meshes")
        relations = read_relations(folder / name / "relations.json", assembly)
        row = {"assembly": name, "parts": len(assembly)}
        for mode, groups in (("single", False), ("groups", True)):
            t0 = time.perf_counter()
            plan = glare.plan(assembly, relations, groups=groups)
            row[f"{mode}_s"] = time.perf_counter() - t0
            row[f"{mode}_complete"] = plan.success
            row[f"{mode}_valid"] = bool(plan.success and validate(assembly, plan).valid)
            row[f"{mode}_group_steps"] = sum(s.is_group for s in plan.steps)
            row[f"{mode}_inseparable"] = sum(w.startswith("inseparable by translation") for w in plan.warnings)
        if groups and plan.success and (biggest is None or len(assembly) > len(biggest[0])):
            biggest = assembly, plan
        rows.append(row)
        print(f"{name}: {row['parts']} parts; single parts {'valid' if row['single_valid'] else 'incomplete'}, "
              f"groups {'valid' if row['groups_valid'] else 'NOT valid'} ({row['groups_group_steps']} group steps)",
              flush=True)
    n = len(rows)

    def share(key):
        k = sum(r[key] for r in rows)
        return f"{k}/{n} ({100.0 * k / n:.1f} %)"

    table = markdown_table(
        ["planning", "complete plans", "complete and valid", "group steps", "groups that never come apart",
         "median plan s"],
        [[label, share(f"{mode}_complete"), share(f"{mode}_valid"), sum(r[f"{mode}_group_steps"] for r in rows),
          sum(r[f"{mode}_inseparable"] for r in rows),
          f"{sorted(r[f'{mode}_s'] for r in rows)[n // 2]:.2f}"]
         for label, mode in (("one part at a time (default)", "single"), ("with group moves (--groups)", "groups"))])
    if args.picture and biggest is not None:
        from PIL import Image

        from glare.report.pictures import render_step

        assembly, plan = biggest
        k = max(i for i, s in enumerate(plan.steps) if s.is_group)
        Image.fromarray(render_step(assembly, plan, k, width=640, height=420)).save(args.picture)
        print(f"wrote {args.picture}: {assembly.name}, step {k + 1}")
    if args.results:
        write_results("groups", {"rows": rows}, {"main": table}, title="Group moves on interlocked assemblies",
                      data=corpus_description(folder) + f" ({n} assemblies), true relations", quick=args.quick,
                      notes=["valid: every part removed and glare.verify.validate accepts the plan. A group that "
                             "never comes apart is reported as 'inseparable by translation: ... leave as one unit'."])
    else:
        print(table)


if __name__ == "__main__":
    main()
