"""Sequence optimisation benchmark, like the paper's table 3 (optimisation columns).

For each plan: the nearest-neighbour cost (the paper's baseline), the optimised cost
(``method="auto"``: exact when proven within budget, else the heuristic), the improvement
``t_imp = 1 - t_opt / t_NN``, the runtime ratio ``t_opt / t_NN`` and both runtimes, and,
where the optimum is known, how far the heuristic alone is from it.

Plans: the built-in examples planned with their true relations (needs ``glare.planning``),
optional assemblies from ``--shared DIR`` (planned with extracted relations), and random
precedence instances (:func:`glare.optimization.instances.random_plan`) of 10, 20, 50 and 200
steps at three precedence densities, with explicit seeds.

    .venv/bin/python bench/optimize.py [--seeds 3] [--sizes 10 20 50 200] [--json out.json]
    .venv/bin/python bench/optimize.py --shared ../shared/data/freecad-aplan --results   # bench/results/optimize.*
    .venv/bin/python bench/optimize.py --quick --results                               # smoke run

``--quick``: sizes 10 and 20, one seed, no ``--shared``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from glare.optimization import build_instance, order_cost, solve, with_clearance
from glare.optimization.instances import random_plan
from _provenance import markdown_table, provenance, shared_note, write_results

DENSITIES = (0.0, 0.05, 0.2)


def _timed(instance, method: str):
    """(solution, CPU seconds): CPU time, because the 2-core machine is shared and wall time
    swings with the other jobs' load; the JSON keeps the wall times too."""
    t0 = time.process_time()
    solution = solve(instance, method)
    return solution, time.process_time() - t0


def _row(name: str, plan, assembly=None) -> dict:
    if assembly is not None:
        plan = with_clearance(plan, assembly)
    instance = build_instance(plan, assembly)
    (nn, cpu_nn), (best, cpu_opt), (heuristic, cpu_h) = (_timed(instance, m) for m in ("nn", "auto", "heuristic"))
    cost_nn, cost_opt, cost_h = (sum(order_cost(instance, s.order)) for s in (nn, best, heuristic))
    return {
        "plan": name, "steps": instance.n, "precedences": int(instance.before.sum()),
        "rule": instance.precedence, "cost_nn_s": cost_nn, "cost_opt_s": cost_opt, "method": best.method,
        "optimal": best.optimal, "t_imp": 1.0 - cost_opt / cost_nn if cost_nn else 0.0,
        "time_nn_s": cpu_nn, "time_opt_s": cpu_opt, "wall_nn_s": nn.solve_s, "wall_opt_s": best.solve_s,
        "runtime_ratio": cpu_opt / cpu_nn if cpu_nn else float("nan"),
        "cost_heuristic_s": cost_h, "time_heuristic_s": cpu_h,
        "heuristic_gap": cost_h / cost_opt - 1.0 if best.optimal else None,
        "lower_bound_s": best.lower_bound_s,
    }


def _example_rows(console: Console) -> list[dict]:
    from glare import examples, plan

    rows = []
    for name in examples.names():
        assembly = examples.load(name)
        planned = plan(assembly, examples.truth(name))
        if len(planned.steps) >= 2:
            rows.append({"group": "examples", **_row(name, planned, assembly)})
    return rows


def _shared_rows(folder: Path, console: Console) -> list[dict]:
    from glare.errors import GlareError
    from glare.io import load_assembly
    from glare import extract_relations, plan

    rows = []
    for child in sorted(p for p in folder.iterdir() if p.is_dir()):
        cad = sorted([*child.glob("*.stp"), *child.glob("*.step")])
        path = cad[0] if cad else child  # a STEP file, else a mesh folder
        try:
            assembly = load_assembly(path)
            planned = plan(assembly, extract_relations(assembly))
        except GlareError as exc:
            console.print(f"[yellow]{path.name}: {exc}[/]")
            continue
        if len(planned.steps) >= 2:
            rows.append({"group": "real", **_row(child.name, planned, assembly)})
    return rows


def _random_rows(sizes, seeds) -> list[dict]:
    rows = []
    for n in sizes:
        for density in DENSITIES:
            for seed in range(seeds):
                rows.append({"group": f"random, {n} steps", **_row(f"rand{n}-p{density:g}-s{seed}",
                             random_plan(n, seed=seed, edge_probability=density))})
    return rows


def _table(rows: list[dict]) -> Table:
    table = Table(title="sequence optimisation: robot time in s, solver CPU time in ms")
    for name in ("plan", "n", "prec", "Cost_NN", "Cost_opt", "method", "t_imp %", "heur gap %",
                 "t_NN ms", "t_opt ms", "t_opt/t_NN"):
        table.add_column(name, justify="left" if name in ("plan", "method") else "right")
    for r in rows:
        gap = "-" if r["heuristic_gap"] is None else f"{100 * r['heuristic_gap']:.2f}"
        table.add_row(r["plan"], str(r["steps"]), str(r["precedences"]), f"{r['cost_nn_s']:.2f}",
                      f"{r['cost_opt_s']:.2f}", r["method"], f"{100 * r['t_imp']:.2f}", gap,
                      f"{1000 * r['time_nn_s']:.2f}", f"{1000 * r['time_opt_s']:.1f}", f"{r['runtime_ratio']:.0f}")
    return table


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 20, 50, 200])
    parser.add_argument("--seeds", type=int, default=3, help="random instances per size and density")
    parser.add_argument("--no-examples", action="store_true", help="skip the built-in example plans")
    parser.add_argument("--shared", type=Path, default=None,
                        help="also plan and optimise every assembly in this folder's subfolders (a STEP file "
                             "in each, else the subfolder as a mesh folder; extracted relations)")
    parser.add_argument("--json", type=Path, default=None, help="write the rows and machine info here")
    parser.add_argument("--quick", action="store_true", help="sizes 10 and 20, one seed, no --shared (smoke run)")
    parser.add_argument("--results", action="store_true", help="write bench/results/optimize.json and .md")
    args = parser.parse_args(argv)
    if args.quick:
        args.sizes, args.seeds, args.shared = [n for n in args.sizes if n <= 20] or [10], 1, None
    console = Console(width=200)
    rows = [] if args.no_examples else _example_rows(console)
    if args.shared is not None and args.shared.is_dir():
        rows += _shared_rows(args.shared, console)
    elif args.shared is not None:
        console.print(f"[yellow]{shared_note(args.shared)}[/]")
    t0 = time.perf_counter()
    rows += _random_rows(args.sizes, args.seeds)
    console.print(_table(rows))
    exact = [r for r in rows if r["optimal"]]
    gaps = [r["heuristic_gap"] for r in exact]
    for n in sorted({r["steps"] for r in rows}):
        sized = [r for r in rows if r["steps"] == n]
        proven = [r for r in sized if r["optimal"]]
        console.print(f"n={n}: {len(proven)}/{len(sized)} proven optimal; max t_opt {max(r['time_opt_s'] for r in sized):.3f} s "
                      f"CPU ({max(r['wall_opt_s'] for r in sized):.3f} s wall); max heuristic "
                      f"{max(r['time_heuristic_s'] for r in sized):.3f} s CPU")
    console.print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if gaps:
        console.print(f"heuristic vs proven optimum: max gap {100 * max(gaps):.3f} % over {len(gaps)} plans")
    if args.json:
        info = {**provenance(), "random_s": time.perf_counter() - t0, "rows": rows}
        args.json.write_text(json.dumps(info, indent=1) + "\n")
    if args.results:
        note = shared_note(args.shared) if args.shared is not None else None
        data = ("the built-in examples planned with their true relations" if not args.no_examples else "")
        if args.shared is not None and not note:
            data += f"; every assembly under {args.shared.name}/ planned with extracted relations"
        data += (f"; random precedence instances of {', '.join(map(str, args.sizes))} steps at precedence "
                 f"densities {', '.join(map(str, DENSITIES))}, seeds 0-{args.seeds - 1}")
        write_results("optimize", {"sizes": args.sizes, "seeds": args.seeds, "rows": rows},
                      {"main": _summary(rows)}, title="Sequence optimisation", data=data.lstrip("; "),
                      quick=args.quick, notes=[n for n in [note] if n] + [
                          "proven optimal: method auto returned a proof of optimality; solver CPU s: the most any "
                          "plan of the group took (method auto); heuristic gap: the heuristic alone against the "
                          "proven optimum, worst plan; t_imp = 1 - cost / cost of the nearest-neighbour order "
                          "(the paper's 0-12.5 %)."])
    return 0


def _summary(rows: list[dict]) -> str:
    groups = list(dict.fromkeys(r["group"] for r in rows))
    body = []
    for group in groups:
        sel = [r for r in rows if r["group"] == group]
        proven = [r for r in sel if r["optimal"]]
        gaps = [r["heuristic_gap"] for r in proven]
        imps = [100 * r["t_imp"] for r in sel]
        steps = sorted({r["steps"] for r in sel})
        body.append([group, len(sel), f"{steps[0]}-{steps[-1]}" if len(steps) > 1 else steps[0],
                     f"{len(proven)}/{len(sel)}", f"{max(r['time_opt_s'] for r in sel):.3f}",
                     f"{max(r['time_heuristic_s'] for r in sel):.3f}",
                     f"{100 * max(gaps):.3f} %" if gaps else "-", f"{min(imps):.1f}-{max(imps):.1f} %"])
    return markdown_table(["plans", "n", "steps", "proven optimal", "solver CPU s (max)", "heuristic CPU s (max)",
                           "heuristic gap (max)", "t_imp over NN"], body)


if __name__ == "__main__":
    sys.exit(main())
