"""``glare plan`` and ``glare validate``.

``glare plan`` is one :func:`glare.pipeline.run`: load, relations, plan, and with
``--optimize`` and ``--report`` the optimiser and the pictures; this module only maps the
options and prints the result.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from . import command, console, err_console

if TYPE_CHECKING:
    from rich.table import Table

    from ..model.plan import Plan

__all__ = ["steps_table", "step_blocks", "print_steps", "held_label", "stability_line", "unremoved_table",
           "unremoved_blocks", "print_warnings", "plan_summary", "task_lines"]


def _primitives(step) -> str:
    from ..model.plan import PrimitiveType

    out = []
    for p in step.primitives:
        if p.type is PrimitiveType.TWIST:
            out.append(f"twist {p.turns:.1f}x{p.pitch:g}")
        elif p.type in (PrimitiveType.PULL, PrimitiveType.MOVE):
            out.append(f"{p.type.value} {p.distance:.4g}")
        else:
            out.append(p.type.value)
    return ", ".join(out)


def steps_table(plan: Plan) -> Table:
    """One row per removal: level, part, sdof, direction, distance, tool, primitives."""
    from rich.table import Table

    from ..model.plan import direction_label

    removed = sum(len(s.parts) for s in plan.steps)
    table = Table(title=f"{plan.assembly_name}: {removed} of {len(plan.parts)} parts removed "
                        f"({'success' if plan.success else 'incomplete'})", title_justify="left")
    columns = [("#", "right"), ("level", "right"), ("part", "left"), ("sdof", "left"), ("direction", "left"),
               ("distance", "right"), ("tool", "left"), ("primitives", "left")]
    if plan.up is not None:
        columns.append(("held by", "left"))
    for name, justify in columns:
        table.add_column(name, justify=justify, no_wrap=name in ("part", "direction"))
    for s in plan.steps:
        row = [str(s.index), str(s.level), _moving(s), s.sdof.value, direction_label(s.direction),
               f"{s.distance:.4g}", _tool(s, plan), _primitives(s)]
        if plan.up is not None:
            row.append(held_label(s))
        table.add_row(*row)
    t = plan.timings
    table.caption = (f"{plan.units}; time {t.total_s:.2f} s (relations {t.relations_s:.2f}, rays {t.raycast_s:.2f}, "
                     f"directions {t.directions_s:.2f}, collision {t.collision_s:.2f}, symbolic {t.symbolic_s:.2f})")
    return table


def _tool(step, plan: Plan) -> str:
    """The hand that holds the step, or why none can (grasps planned), else the planner's tool."""
    if plan.executable is None or step.grasp is not None:
        return step.tool if step.grasp is None else step.grasp.tool
    return "clamped" if step.part == plan.fixture else "[red]no grasp[/]"


def grasp_line(plan: Plan) -> str | None:
    """One line on the steps' grasps; None when grasps were not planned."""
    if plan.executable is None:
        return None
    tools: dict[str, int] = {}
    for s in plan.steps:
        if s.grasp is not None:
            tools[s.grasp.tool] = tools.get(s.grasp.tool, 0) + 1
    held = ", ".join(f"{name} {n}" for name, n in sorted(tools.items()))
    missing = [s for s in plan.steps if s.grasp is None and s.part != plan.fixture]
    line = f"grasps: {sum(tools.values())} of {len(plan.steps)} steps held ({held or 'none'})"
    if plan.fixture is not None and any(s.part == plan.fixture and s.grasp is None for s in plan.steps):
        line += f"; {plan.fixture} stays clamped"
    if not missing:
        return line + ("; executable" if plan.executable else "")
    why = "; ".join(f"{s.part}: {s.grasp_reason.removeprefix('no grasp: ')}" for s in missing[:3])
    more = f" and {len(missing) - 3} more (all in the plan file)" if len(missing) > 3 else ""
    return f"[yellow]{line}; not executable[/], no grasp for {why}{more}"


def _moving(step) -> str:
    return step.part if not step.is_group else " + ".join(step.parts) + " (one unit)"


def step_blocks(plan: Plan) -> list[str]:
    """One block of lines per step, for a console too narrow for :func:`steps_table`: every
    name and primitive in full, wrapped rather than cut."""
    from ..model.plan import direction_label

    removed = sum(len(s.parts) for s in plan.steps)
    out = [f"{plan.assembly_name}: {removed} of {len(plan.parts)} parts removed "
           f"({'success' if plan.success else 'incomplete'}); {plan.units}"]
    for s in plan.steps:
        out += ["", f"[bold]step {s.index}[/] (level {s.level}): {_moving(s)}",
                f"  direction   {direction_label(s.direction)}, {s.distance:.4g} {plan.units}",
                f"  primitives  {_primitives(s)}",
                f"  tool        {_tool(s, plan)} (sdof {s.sdof.value})"]
        if s.grasp is None and s.grasp_reason:
            out.append(f"  grasp       {s.grasp_reason}")
        if plan.up is not None:
            out.append(f"  held by     {held_label(s)}")
    return out


def unremoved_blocks(plan: Plan) -> list[str]:
    """One block per part left in place: its sdof, why, and every direction tried with its blockers."""
    out = ["parts not removed:"]
    for u in plan.unremoved:
        out += ["", f"[bold]{u.part}[/] (sdof {u.sdof.value}): {u.reason}"]
        out += [f"  {d} blocked by {', '.join(parts)}" for d, parts in u.blocked_by.items()]
    return out


def _fits(renderable) -> bool:
    """Whether `renderable` fits the console's width without cutting any cell."""
    from rich.measure import Measurement

    # Measured without the console's limit: a table always claims to fit, by cutting cells.
    real = console.rich
    return Measurement.get(real, real.options.update_width(1_000_000), renderable).maximum <= real.width


def print_steps(plan: Plan) -> None:
    """The steps and the parts left in place: tables where they fit the console, else blocks."""
    table = steps_table(plan)
    if _fits(table):
        console.print(table)
    else:
        # soft_wrap: a long name stays on its line (a terminal folds it; a file keeps it whole).
        for line in step_blocks(plan):
            console.print(line, highlight=False, soft_wrap=True)
    if plan.unremoved:
        table = unremoved_table(plan)
        if _fits(table):
            console.print(table)
        else:
            console.print()
            for line in unremoved_blocks(plan):
                console.print(line, highlight=False, soft_wrap=True)


def plan_summary(plan: Plan, output=None, choice=None) -> dict:
    """What ``glare plan --json`` prints: the plan in brief, for scripts.

    Per step its parts, direction, primitives, tool and (under gravity) what holds it; per
    part left in place its reason and blockers; the up axis (and, with ``--up auto``, why it
    was chosen), the warnings and where the full plan was written."""
    from ..io.plan_json import plan_to_dict

    full = plan_to_dict(plan)
    keep = ("index", "parts", "level", "sdof", "direction", "distance", "tool", "primitives", "support", "held_by",
            "hold", "grasp", "grasp_reason")
    return {
        "assembly": plan.assembly_name, "units": plan.units, "success": plan.success,
        "executable": plan.executable,
        "parts": len(plan.parts), "removed": sum(len(s.parts) for s in plan.steps),
        "steps": [{k: step[k] for k in keep if k in step} for step in full["steps"]],
        "unremoved": [{k: u[k] for k in ("part", "sdof", "reason", "blocked_by")} for u in full["unremoved"]],
        "stability": full.get("stability"),
        "up_choice": None if choice is None else choice.to_dict(),
        "warnings": full["warnings"],
        "plan_file": None if output is None else str(output),
    }


def held_label(step) -> str:
    """How a step's parts are held once placed in the assembly, and what a hand must hold."""
    by = ", ".join(step.held_by)
    how = {"fixture": "fixture", "unheld": "[red]nothing[/]", "fastened": f"fastened to {by}",
           "supported": f"on {by}", "captured": f"captured by {by}"}.get(step.support, step.support)
    return how + (f" [yellow](hold {', '.join(step.hold)})[/]" if step.hold else "")


def stability_line(plan: Plan) -> str | None:
    """One line on the assembly order under gravity; None when it was not checked."""
    if plan.up is None:
        return None
    up = ", ".join(f"{x:g}" for x in plan.up)
    held = sorted({p for s in plan.steps for p in s.hold})
    if not held:
        return f"assembly order: every state stable under gravity (up {up}, fixture {plan.fixture})"
    named = ", ".join(held[:8]) + (f" and {len(held) - 8} more (all in the plan file)" if len(held) > 8 else "")
    return (f"[yellow]assembly order: {len(plan.holds)} of {len(plan.steps)} steps need a hand to hold "
            f"{named}[/] (up {up}, fixture {plan.fixture}; nothing else holds them)")


def unremoved_table(plan: Plan) -> Table:
    """One row per part left in place: its sdof, why, and what blocked each direction tried."""
    from rich.table import Table

    table = Table(title="parts not removed", title_justify="left")
    table.add_column("part", no_wrap=True)
    table.add_column("sdof")
    table.add_column("reason")
    table.add_column("blocked by (direction: parts)")
    for u in plan.unremoved:
        blocked = "; ".join(f"{d}: {', '.join(parts)}" for d, parts in list(u.blocked_by.items())[:6])
        more = f" (+{len(u.blocked_by) - 6} more)" if len(u.blocked_by) > 6 else ""
        table.add_row(u.part, u.sdof.value, u.reason, blocked + more)
    return table


def print_warnings(warnings, limit: int = 8) -> None:
    """The reader's and planner's warnings, the first `limit` of them, on stderr."""
    for line in list(warnings)[:limit]:
        err_console.print(f"[yellow]warning:[/] {line}", highlight=False)
    if len(warnings) > limit:
        err_console.print(f"[yellow]warning:[/] ... and {len(warnings) - limit} more (all in the plan file)",
                          highlight=False)


def _tolerances(cls: str | None):
    from ..tolerances import TOLERANCES

    return TOLERANCES if cls is None else TOLERANCES.with_class(cls)


def _up(text: str):
    """``--up``: ``X,Y,Z``, ``auto`` or ``none``."""
    import argparse

    import numpy as np

    if text.strip().lower() == "none":
        return None
    if text.strip().lower() == "auto":
        return "auto"
    try:
        up = np.array([float(x) for x in text.split(",")])
    except ValueError:
        up = np.zeros(0)
    if up.shape != (3,) or not np.isfinite(up).all() or np.linalg.norm(up) == 0:
        raise argparse.ArgumentTypeError(f"--up takes three numbers X,Y,Z (not all zero) or 'none', got {text!r}")
    return tuple(up / np.linalg.norm(up))


def _relations_arg(value: str):
    """A relations source word (extract, learned, hybrid, none) as it is, anything else a file."""
    from ..pipeline import RelationsSource

    return value if value in {s.value for s in RelationsSource} else Path(value)


@command
def _add_plan(sub) -> None:
    p = sub.add_parser(
        "plan", help="plan the disassembly of an assembly and write glare.plan/3 JSON",
        description="Load an assembly, take its relations from --relations or extract them geometrically, and plan "
                    "its disassembly by translations: relative spaces, visibility rays and collision-checked removal. "
                    "Plans a grasp for every step with the cell's hands (--robot), so a part waits until the hand "
                    "can hold it. Prints one row per step, or one block per step where the table does not fit the "
                    "console (--json: the summary as JSON); exits 3 when some part cannot be removed or some step "
                    "has no grasp (the plan is still written).",
    )
    p.add_argument("path", type=Path, help="STEP file, folder of per-part meshes, or example:NAME")
    p.add_argument("--relations", type=_relations_arg, metavar="FILE|SOURCE",
                   help="glare.relations/1 file, or a source: extract (default: geometric), learned, hybrid "
                        "(geometric plus learned relations on faces geometry cannot classify; needs the 'learn' "
                        "extra) or none")
    p.add_argument("-o", "--output", type=Path, help="plan file to write (default: <name>.plan.json here)")
    p.add_argument("--tolerance", choices=["f", "m", "c", "v"], help="ISO 2768 class for relation extraction (default m)")
    p.add_argument("--interference", type=float, default=0.0,
                   help="overlap depth (assembly units) the collision test ignores everywhere (default 0); pairs "
                        "that already overlap at rest are handled without it")
    p.add_argument("--seed", type=int, default=0, help="seed for every sample (default 0)")
    p.add_argument("--directions", type=int, default=200, help="sphere lattice size per relative space (default 200)")
    p.add_argument("--strict", action="store_true",
                   help="only the directions the relations allow (the paper's mode; no whole-sphere fallback)")
    grouping = p.add_mutually_exclusive_group()
    grouping.add_argument("--groups", dest="groups", action="store_const", const="modules", default="stuck",
                          help="also move each fastened module (screwed, press fits) in one piece where that saves "
                               "robot time; without it, groups move only where no single part can leave")
    grouping.add_argument("--no-groups", dest="groups", action="store_const", const="off",
                          help="one part per step only: where no single part can leave, the plan stops (by default, "
                               "parts that block each other or are fastened together then leave as one unit, a "
                               "plan step with several parts, and the warnings say which and why)")
    p.add_argument("--exclude", action="append", default=[], metavar="NAME",
                   help="leave part NAME out of the plan (a design variant, a broken part); repeatable")
    p.add_argument("--up", type=_up, default="auto", metavar="X,Y,Z|auto|none",
                   help="against gravity, world frame: lifting is preferred along it and the assembly order is made "
                        "stable under gravity. 'auto' (default) tries the six axis directions and the largest flat "
                        "base's normal and keeps the one needing a hand in the fewest steps, then with the largest "
                        "fixture base (+z unless another is better); 'none' for neither")
    p.add_argument("--no-grasps", action="store_true",
                   help="plan without grasps or the hand's clearance (the plan is never called executable)")
    p.add_argument("--fixture", metavar="NAME",
                   help="the part the cell clamps (default: the heaviest part the assembly may start with)")
    from .optimize import add_robot_arguments

    p.add_argument("--optimize", action="store_true",
                   help="reorder the steps for minimum robot time (see `glare optimize`)")
    add_robot_arguments(p)
    p.add_argument("--cell", type=Path, metavar="CELL.toml",
                   help="a cell file (a robot.toml with [arm], [putdown] and [fixture]; the shipped one documents "
                        "them): check that the arm reaches every step and time the final order's motions "
                        "(extra [robot]); it is also the robot file of --optimize")
    p.add_argument("--task", type=Path, metavar="TASK.json",
                   help="with --cell: write the robot program (glare.task/1: joint trajectories per step) here")
    p.add_argument("--disassembly", action="store_true",
                   help="with --task: the program takes the assembly apart (default: it builds it from the "
                        "put-down table)")
    p.add_argument("--report", type=Path, metavar="DIR",
                   help="also write pictures and index.html of the plan into DIR")
    _workers_argument(p)
    p.add_argument("--json", action="store_true",
                   help="print the plan's summary as JSON on stdout (steps, parts left, up axis, warnings) instead "
                        "of the table; the plan file is written as always")
    p.set_defaults(func=_cmd_plan)


def _cell_arguments(args):
    """(robot, layout) of ``--robot``/``--cell``; refuses options that need a cell without one."""
    from ..errors import InputError
    from ..optimization import load_robot

    if args.cell is None:
        if args.task is not None or args.disassembly:
            raise InputError("--task and --disassembly need --cell CELL.toml (the arm, put-down table and fixture)")
        return (None if args.robot is None else load_robot(args.robot)), None
    if args.robot is not None:
        raise InputError("--cell is also the robot file; give --cell or --robot, not both")
    if args.disassembly and args.task is None:
        raise InputError("--disassembly chooses the direction of the --task program; give --task TASK.json")
    from ..cell.layout import load_layout

    return load_robot(args.cell), load_layout(args.cell)


def task_lines(task) -> list[str]:
    """What a task says, a line each: the steps the arm cannot do and why, then the robot time."""
    lines = [f"step {s.index} ({s.part}) unreachable: {s.reason}" for s in task.unreachable]
    estimate = "" if task.table_estimate_s is None else f"; table estimate {task.table_estimate_s:.1f} s"
    lines += [f"step {s.index}: refixture, {s.reason} ({s.seconds:.0f} s)" for s in task.refixtures]
    reachable = sum(s.reachable for s in task.moves)
    turns = task.refixtures
    turned = f", {sum(s.seconds for s in turns):.1f} s of {len(turns)} refixture(s)" if turns else ""
    lines.append(f"{task.arm}, {task.order.value}: {reachable} of {len(task.moves)} steps reachable, "
                 f"{'executable' if task.executable else 'not executable'}; robot time "
                 f"{task.robot_time_s:.1f} s (trajectories, {task.tool_change_s:.1f} s of tool changes{turned})"
                 f"{estimate}")
    return lines


def _workers(text: str) -> int:
    from ..parallel import resolve_workers

    try:
        return resolve_workers(int(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None


def _workers_argument(p) -> None:
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="processes to use (default: GLARE_WORKERS, else every core from 30 parts on; 1 runs "
                        "serially); the result is the same for any number")


def _cmd_plan(args) -> int:
    from ..io.plan_json import write_plan
    from ..pipeline import RunOptions, run
    from .progress import progress_bar

    robot, layout = _cell_arguments(args)
    up = args.up
    if layout is not None and isinstance(up, str) and up == "auto":
        # The cell stands on the assembly frame's xy plane (table, fixture and arm base), so
        # gravity is its -z: another axis would order the parts for a cell that is not there.
        up = (0.0, 0.0, 1.0)
        err_console.print("--cell: up is the cell's +z (the table's normal), not --up auto", highlight=False,
                          markup=False)
    options = RunOptions(tolerances=_tolerances(args.tolerance), strict=args.strict, groups=args.groups != "off",
                         modules=args.groups == "modules", interference=args.interference, seed=args.seed,
                         up=up, fixture=args.fixture, n_directions=args.directions, optimize=args.optimize,
                         robot=robot, method=args.method, grasps=not args.no_grasps, cell=layout,
                         task_order="disassembly" if args.disassembly else "assembly", workers=args.workers,
                         validate=False)
    with progress_bar("plan") as progress:
        result = run(args.path, options, relations=args.relations or "extract", exclude=args.exclude,
                     report=args.report, progress=progress)
    plan = result.final
    output = args.output or Path(f"{result.assembly.name}.plan.json")
    write_plan(plan, output)
    if result.task is not None and args.task is not None:
        from ..io.task_json import write_task

        write_task(result.task, args.task)
    if args.json:
        import json

        print(json.dumps(plan_summary(plan, output, result.up_choice), indent=1))
        return 0 if plan.success and plan.executable is not False else 3
    if result.optimized is not None:
        from ..optimization import sequence_cost
        from .optimize import print_cost_change

        print_cost_change(sequence_cost(result.plan, None, result.assembly, robot=robot), result.optimized.cost)
    if result.report_index is not None:
        console.print(f"wrote {result.report_index}", highlight=False)
    print_warnings(plan.warnings)
    print_steps(plan)
    if plan.interfering:
        pairs = ", ".join(f"{a}/{b}" for a, b in plan.interfering[:8])
        more = f" and {len(plan.interfering) - 8} more" if len(plan.interfering) > 8 else ""
        console.print(f"[yellow]{len(plan.interfering)} pairs overlap at rest[/] (judged by new penetration only): "
                      f"{pairs}{more}", highlight=False)
    for line in (stability_line(plan), grasp_line(plan)):
        if line is not None:
            console.print(line, highlight=False)
    if result.up_choice is not None:
        console.print(f"--up auto chose {result.up_choice.reason}", highlight=False, markup=False)
    console.print(f"wrote {output}", highlight=False)
    if result.task is not None:
        for text in task_lines(result.task):
            console.print(text, highlight=False, markup=False)
        if args.task is not None:
            console.print(f"wrote {args.task}", highlight=False)
    return 0 if plan.success and plan.executable is not False else 3


@command
def _add_validate(sub) -> None:
    p = sub.add_parser(
        "validate", help="replay a plan with an independent collision check",
        description="Replay PLAN on ASSEMBLY with glare.verify, which shares no code with the planner: sweep each "
                    "part along its direction against the parts still in place and compare exact overlap volumes "
                    "(manifold3d booleans) with what the two share at rest. Prints the checks that ran, every pair "
                    "it could not judge (open meshes, deep overlaps) and every failing step with the parts it hits; "
                    "exits 1 when the plan is invalid.",
    )
    p.add_argument("assembly", type=Path, help="STEP file or folder of per-part meshes the plan was made for")
    p.add_argument("plan", type=Path, help="glare.plan file")
    p.add_argument("--interference", type=float, default=0.0,
                   help="extra overlap depth to allow, as given to glare plan (default 0)")
    p.add_argument("--strict", action="store_true", help="pairs the checker cannot judge make the plan invalid")
    p.add_argument("--rays", choices=["unjudged", "all", "none"], default="unjudged",
                   help="where the ray sweep runs: it judges pairs with an open mesh (default), can also "
                        "cross-check every judged pair, or run nowhere")
    _workers_argument(p)
    p.set_defaults(func=_cmd_validate)


def _cmd_validate(args) -> int:
    from ..errors import InputError
    from ..io.loader import load_assembly
    from ..io.plan_json import read_plan
    from ..verify import validate

    if args.interference < 0:
        raise InputError(f"--interference must be >= 0, got {args.interference}")
    assembly = load_assembly(args.assembly)
    plan = read_plan(args.plan, assembly)
    report = validate(assembly, plan, interference=args.interference, strict=args.strict, rays=args.rays,
                      workers=args.workers)
    for line in report.summary_lines():
        style = "red" if line.startswith("invalid") else "yellow" if line.startswith("unjudged") else None
        console.print(line, style=style, highlight=False, markup=False)
    unjudged = f", {len(report.unjudged)} pair(s) not judged" if report.unjudged else ""
    if report.valid:
        console.print(f"[green]valid[/]: {report.checked} steps swept without collision{unjudged}", highlight=False)
        return 0
    console.print(f"[red]{len(report.failures)} failure(s)[/] in {report.checked} steps{unjudged}", highlight=False)
    return 1
