"""Group moves (issue 17): assemblies no translation of single parts takes apart, and modules.

    python bench/groups.py --results            # interlocked and gravity families, 20 each, seed 7
    python bench/groups.py --results --quick    # 4 assemblies each
    python bench/groups.py --quick --picture docs/group_move.png   # the README's picture

Interlocked assemblies are planned twice with their true relations: one part at a time (the
default) and with ``groups=True`` (parts that block each other leave as one unit). A plan
counts when every part is removed and the independent checker (``glare.verify.validate``)
accepts it; the groups that never come apart are counted from the plan's warnings.

Gravity assemblies (bearing cartridges bolted into frames, riveted brackets, chains, beams on
posts) run the whole pipeline (``glare.run``, up +z, optimised) with and without groups: how
many of the generator's true modules leave in one step, and the cell's robot time of the
final plan (``glare.optimization.sequence_cost``).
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
    module_rows, module_table, gravity_folder = _modules(args.quick)
    if args.results:
        write_results("groups", {"rows": rows, "modules": module_rows}, {"main": table, "modules": module_table},
                      title="Group moves on interlocked assemblies, module moves on gravity assemblies",
                      data=corpus_description(folder) + f" ({n} assemblies), true relations; "
                      + corpus_description(gravity_folder) + f" ({len(module_rows)} assemblies), true relations",
                      quick=args.quick,
                      notes=["valid: every part removed and glare.verify.validate accepts the plan. A group that "
                             "never comes apart is reported as 'inseparable by translation: ... leave as one unit'.",
                             "Modules: the generator's truth.json modules (a cartridge with its bearing and shaft); "
                             "moved = one step moves exactly its parts. Robot time: sequence_cost of glare.run's final "
                             "plan (stable order, optimised) on the shipped robot.toml, top-level steps: a module's "
                             "subplan runs off the line, at the put-down place."])
    else:
        print(table)
        print(module_table)


def _modules(quick: bool):
    """Rows and table of the gravity family planned with and without module moves."""
    import json

    import glare
    from glare.io import load_assembly, read_relations
    from glare.optimization import sequence_cost

    folder = corpus("gravity", 4 if quick else 20, 7)
    with (folder / "index.csv").open(newline="") as f:
        names = [row["name"] for row in csv.DictReader(f)]
    rows = []
    for name in names:
        assembly = load_assembly(folder / name / "meshes")
        relations = read_relations(folder / name / "relations.json", assembly)
        truth = [set(m) for m in json.loads((folder / name / "truth.json").read_text()).get("modules", [])]
        row = {"assembly": name, "parts": len(assembly), "modules": len(truth)}
        for mode, groups in (("single", False), ("groups", True)):
            t0 = time.perf_counter()
            options = glare.RunOptions(groups=groups, modules=groups, optimize=True)
            result = glare.run(assembly, options, relations=relations)
            row[f"{mode}_s"] = time.perf_counter() - t0
            final = result.final
            row[f"{mode}_valid"] = bool(final.success and result.validation is not None and result.validation.valid)
            row[f"{mode}_moved"] = sum(any(set(s.parts) == m for s in final.steps) for m in truth)
            row[f"{mode}_robot_s"] = sequence_cost(final, assembly=assembly).total_s
        rows.append(row)
        print(f"{name}: {row['parts']} parts, {row['modules']} modules, {row['groups_moved']} moved; robot "
              f"{row['single_robot_s']:.1f} -> {row['groups_robot_s']:.1f} s", flush=True)
    n = len(rows)
    # Robot time only where both plans take every part out: an incomplete plan costs less.
    both = [r for r in rows if r["single_valid"] and r["groups_valid"]]
    with_modules = [r for r in both if r["modules"]]
    total = sum(r["modules"] for r in rows)

    def robot(mode, subset):
        return f"{sum(r[f'{mode}_robot_s'] for r in subset):.1f}"

    table = markdown_table(
        ["planning (glare.run, optimised)", "complete and valid", "true modules moved in one step",
         f"robot s, the {len(with_modules)} with a module", f"robot s, all {len(both)} complete both ways",
         "median run s"],
        [[label, f"{sum(r[f'{mode}_valid'] for r in rows)}/{n}", f"{sum(r[f'{mode}_moved'] for r in rows)}/{total}",
          robot(mode, with_modules), robot(mode, both), f"{sorted(r[f'{mode}_s'] for r in rows)[n // 2]:.2f}"]
         for label, mode in (("one part at a time", "single"), ("with group and module moves (--groups)", "groups"))])
    return rows, table, folder


if __name__ == "__main__":
    main()
