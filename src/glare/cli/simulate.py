"""``glare simulate``: replay a robot program (glare.task/1) in MuJoCo, headless, and judge it."""

from __future__ import annotations

from pathlib import Path

from . import command, console

__all__: list[str] = []


@command
def _add_simulate(sub) -> None:
    p = sub.add_parser(
        "simulate", help="replay a glare.task/1 robot program in MuJoCo and check it",
        description="Replay TASK on ASSEMBLY in MuJoCo, headless: the arm follows the joint trajectories and a part "
                    "is welded to the hand while the gripper is closed; at a refixture step the parts in place are turned "
                    "by the task's motion. Exits 0 only when every step is reachable, "
                    "no arm link, hand or carried part goes into a part in place deeper than the allowance (MuJoCo's "
                    "contacts, measured exactly on the meshes), and every part ends where the task puts it; else 1. "
                    "Needs the extras [sim] and [robot].",
    )
    p.add_argument("assembly", type=Path, help="STEP file, folder of per-part meshes or example:NAME the task is for")
    p.add_argument("task", type=Path, help="glare.task/1 file (glare plan --cell CELL.toml --task TASK.json)")
    p.add_argument("--allowance", type=float, default=None,
                   help="deepest touch allowed, assembly units (default 0.5 mm)")
    p.add_argument("--gif", type=Path, default=None, metavar="PATH",
                   help="write a movie of the run here (default: TASK with .gif for .json)")
    p.add_argument("--no-gif", action="store_true", help="write no movie")
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args) -> int:
    from ..errors import InputError
    from ..io.loader import load_assembly
    from ..io.task_json import read_task
    from ..verify.physics import replay

    if args.allowance is not None and not args.allowance >= 0:
        raise InputError(f"--allowance must be >= 0, got {args.allowance}")
    assembly = load_assembly(args.assembly)
    task = read_task(args.task)
    report = replay(assembly, task, allowance=args.allowance, keep_frames=0 if args.no_gif else 48)
    for line in report.summary_lines(assembly.units):
        console.print(line, highlight=False, markup=False)
    if not args.no_gif:
        from ..report.replay import write_replay_gif

        gif = args.gif or args.task.with_suffix(".gif")
        write_replay_gif(assembly, report, gif)
        console.print(f"wrote {gif}", highlight=False)
    verdict = "[green]ok[/]" if report.ok else "[red]failed[/]"
    console.print(f"{verdict}: {task.arm} {task.order.value} of {assembly.name}, {report.duration_s:.1f} s replayed "
                  f"at {report.checked} moments; {len(report.touches)} touch(es), {len(report.misplaced)} part(s) "
                  f"misplaced", highlight=False)
    return 0 if report.ok else 1
