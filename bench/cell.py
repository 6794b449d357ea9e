"""The robot cell (issue 22): does a Panda beside the assembly reach every step, how long do its
motions take, and does MuJoCo replay the program cleanly?

    python bench/cell.py --results            # built-in examples and the shared pens, pump and truck
    python bench/cell.py --results --quick    # the built-in examples only
    python bench/cell.py --results --only pen stack   # the assemblies whose name has one of these
    python bench/cell.py --picture docs/cell_replay.png   # the README's picture (example:stack)

Each assembly is planned by ``glare.run(..., RunOptions(cell=default_layout(), optimize=True, groups=True))``
(as ``glare plan --cell`` plans: group moves on) with the
shipped cell file (``glare/optimization/robot.toml``: a Panda 450 mm beside the bottom centre
of the assembly's bounds, facing its long side, the put-down table to its left; where that side leaves steps
undone, the side of the four from which the arm does most, ``choose_side``), which plans grasps, optimises the
order on the table model, checks every step's reach and builds the assembly task; then
``glare.verify.physics.replay`` replays the task in MuJoCo. Per assembly: steps reachable,
executable end to end, the trajectories' robot time against the optimiser's table estimate
for the same order, the fastest joint's share of its speed limit, the replay's verdict, and
the seconds each stage adds (reach: IK and link checks; transfers: OMPL; timing: TOPP-RA).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from _provenance import SHARED, markdown_table, shared_note, write_results

SHARED_CASES = {
    "pen (simple)": "freecad-aplan/001_bourjault_pen_simple/asm_bourjault_ballpoint.stp",
    "pen (complex)": "freecad-aplan/002_bourjault_pen_complex",
    "pump": "freecad-aplan/006_diaphragm_pump",
    "truck": "freecad-aplan/008_toy_truck",
}

# The pump's CAD models drives no standard tool fits: 16 hexagon sockets 6.600 mm across flats
# (a 1/4" key, 6.350 mm, turns 0.250 mm loose; ASME's largest 1/4" socket is 6.477 mm) and a
# hexagon 22.352 mm (0.880") across flats (between the 7/8" and 24 mm sockets). A user whose
# rack holds tools made to the CAD adds them to the cell file: this row measures the pump with a
# 6.5 mm key and a 22.4 mm socket added to the shipped cell, so the rest of the chain is measured
# too. The shipped cell's row above it stays the verdict.
CUSTOM_DRIVES = {"hexkey": (6.5,), "socket": (22.4,)}
CUSTOM_CASE = "pump (+6.5 mm key, 22.4 mm socket)"


def _step_file(path: Path) -> Path:
    if path.is_file():
        return path
    found = sorted(path.glob("*.stp")) + sorted(path.glob("*.step")) + sorted(path.glob("*.STEP"))
    return found[0] if found else path


def _max_speed_share(task) -> float:
    import numpy as np

    from glare.cell.arm import Arm
    from glare.cell.layout import ArmPlacement

    vmax = Arm(ArmPlacement(task.arm, (0.0, 0.0, 0.0))).max_velocity
    share = 0.0
    for step in task.steps:
        for g in step.segments:
            if len(g.t) > 1 and g.t[-1] > 0:
                speed = np.abs(np.diff(g.q, axis=0)) / np.maximum(np.diff(g.t), 1e-12)[:, None]
                share = max(share, float((speed / vmax).max()))
    return share


def _robot_with(extra_sizes: dict):
    """The shipped robot with `extra_sizes` (mm, by tool name) added to those tools' racks."""
    from dataclasses import replace

    from glare.optimization import default_robot

    robot = default_robot()
    hands = dict(robot.cell.hands)
    for name, sizes in extra_sizes.items():
        hands[name] = replace(hands[name], sizes=tuple(hands[name].sizes) + tuple(sizes))
    return replace(robot, cell=replace(robot.cell, hands=hands))


def _measure(name: str, source, robot=None) -> dict:
    import glare
    from glare.cell.layout import default_layout
    from glare.errors import GlareError
    from glare.verify.physics import replay

    row: dict = {"assembly": name}
    t0 = time.perf_counter()
    try:
        options = glare.RunOptions(cell=default_layout(), optimize=True, groups=True, validate=False, robot=robot)
        result = glare.run(source, options)
    except GlareError as exc:
        row.update(status="refused", reason=str(exc), run_s=time.perf_counter() - t0)
        return row
    task = result.task
    row.update(status="ok", parts=len(result.assembly), steps=len(task.moves),
               reachable=sum(s.reachable for s in task.moves), executable=bool(result.final.executable),
               refixtures=[s.reason for s in task.refixtures],
               unreachable=[f"{s.part}: {s.reason}" for s in task.unreachable],
               robot_time_s=task.robot_time_s, table_estimate_s=task.table_estimate_s,
               tool_change_s=task.tool_change_s, max_speed_share=_max_speed_share(task),
               run_s=time.perf_counter() - t0,
               **{k: result.timings.get(k, 0.0) for k in ("load_s", "relations_s", "plan_s", "stability_s",
                                                          "optimize_s", "task_s", "reach_s", "transfer_s",
                                                          "timing_s")})
    t0 = time.perf_counter()
    report = replay(result.assembly, task, keep_frames=0)
    row.update(simulate_s=time.perf_counter() - t0, replay_ok=report.ok, replay=report.summary_lines()[:6])
    return row


def _table(rows) -> str:
    header = ["assembly", "parts", "steps reachable", "executable", "robot time s (trajectories)",
              "table estimate s", "fastest joint / limit", "replay", "plan s", "reach s", "transfers s",
              "timing s", "replay s"]
    body = []
    for r in rows:
        if r["status"] != "ok":
            body.append([r["assembly"], "-", "-", "no", "-", "-", "-", "-", f"{r['run_s']:.1f}", "-", "-", "-", "-"])
            continue
        body.append([r["assembly"], r["parts"], f"{r['reachable']}/{r['steps']}", "yes" if r["executable"] else "no",
                     f"{r['robot_time_s']:.1f}", f"{r['table_estimate_s']:.1f}", f"{r['max_speed_share']:.2f}",
                     "clean" if r["replay_ok"] else "failed", f"{r['plan_s']:.1f}", f"{r['reach_s']:.1f}",
                     f"{r['transfer_s']:.1f}", f"{r['timing_s']:.1f}", f"{r['simulate_s']:.1f}"])
    return markdown_table(header, body)


def _picture(path: str) -> None:
    import numpy as np
    from PIL import Image

    import glare
    from glare.cell.layout import default_layout
    from glare.report.replay import replay_frames
    from glare.verify.physics import replay

    result = glare.run("example:stack", glare.RunOptions(cell=default_layout(), optimize=True, validate=False))
    report = replay(result.assembly, result.task, keep_frames=6)
    frames = replay_frames(result.assembly, report, width=400, height=300)
    Image.fromarray(np.vstack([np.hstack(frames[1:3]), np.hstack(frames[3:5])])).save(path)
    print(f"wrote {path}: {result.task.arm} assembling {result.assembly.name}, replay "
          f"{'clean' if report.ok else 'failed'}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--results", action="store_true", help="write bench/results/cell.json and .md")
    parser.add_argument("--quick", action="store_true", help="the built-in examples only (smoke run)")
    parser.add_argument("--only", nargs="+", metavar="NAME",
                        help="only the assemblies whose name contains one of these (a shorter run)")
    parser.add_argument("--picture", help="write a strip of replay frames of example:stack here, and stop")
    args = parser.parse_args(argv)
    if args.picture:
        _picture(args.picture)
        return 0

    from glare import examples

    cases = [(f"example:{n}", f"example:{n}") for n in examples.names()]
    note = shared_note()
    if not args.quick and note is None:
        cases += [(name, _step_file(SHARED / rel)) for name, rel in SHARED_CASES.items()]
        cases.append((CUSTOM_CASE, _step_file(SHARED / SHARED_CASES["pump"])))
    if args.only:
        cases = [(name, source) for name, source in cases if any(w in name for w in args.only)]
    rows = []
    for name, source in cases:
        row = _measure(name, source, _robot_with(CUSTOM_DRIVES) if name == CUSTOM_CASE else None)
        print(f"  {name:28s} {row['status']:8s} {row.get('reachable', '-')}/{row.get('steps', '-')} "
              f"{row['run_s']:6.1f} s {(row.get('reason') or '')[:80]}", flush=True)
        rows.append(row)
    table = _table(rows)
    print(table)
    if args.results:
        data = ("the built-in examples" + ("" if args.quick or note else " and the shared FreeCAD-APLAN pens, pump and "
                                           "truck") + "; the shipped cell (a Panda, robot.toml)")
        if args.only:
            data = ", ".join(name for name, _ in cases) + " (--only); the shipped cell (a Panda, robot.toml)"
        notes = [n for n in [note] if n] + [
            "robot time: the task's trajectories (TOPP-RA under the Panda's joint limits) plus tool changes; table "
            "estimate: the optimiser's table model for the same order. fastest joint / limit: the largest joint "
            "speed in the program over its limit (at most 1). replay: glare.verify.physics.replay in MuJoCo.",
            f"{CUSTOM_CASE}: the shipped cell with the tools the pump's CAD drives call for added to the racks "
            "(its 6.600 mm hexagon sockets and 22.352 mm hexagon fit no standard key or socket); the row above "
            "is the shipped cell's verdict.",
            "refused: the run raised (the reason is in cell.json), e.g. a plan without grasps or with parts left "
            "in place. Timings on a loaded 2-core machine."]
        write_results("cell", {"rows": rows}, {"main": table}, title="Robot cell: reach, trajectories, replay",
                      data=data, quick=args.quick, notes=notes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
