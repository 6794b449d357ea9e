"""Planning cost against reading cost, part count, cores and a naive planner (issues 16 and 25).

    python bench/scaling.py --results             # scale assemblies of 60, 300 and 1000 parts
    python bench/scaling.py --results --quick     # 60 and 120 parts (smoke run)
    python bench/scaling.py --naive MESHES        # the naive 6-axis sweep on one assembly (its child)

Each assembly is ``glare generate --family scale --count 1 --seed 1 --parts-min N
--parts-max N`` (cached under ``bench/.corpus/``). Every command runs in a fresh process,
timed from outside (wall seconds, peak resident memory from ``wait4``):

* ``glare info STEP`` and ``glare plan STEP``: planning whole process against reading;
* ``glare plan MESHES`` and ``glare validate MESHES PLAN``, each with ``--workers 1`` and
  with the default (every core), side by side: the serial/parallel pair and the speed-up
  (the two plans must be equal, timings aside);
* the planner's own time (``timings.total_s`` of the plan file, relations included) by part
  count, against the smallest assembly of the same family;
* ``glare plan MESHES`` for each FreeCAD-APLAN assembly of the shared data, whole process,
  beside a naive planner in its own process (load the meshes, then remove, round after
  round, the first part a sweep along one of the six axes takes out; no relations, rays,
  grasps or stability): the issue's "faster than a naive 6-axis sweep" ratio.

Each target of issue 25 is a row of the ``targets`` table, met or not. Timings depend on the
load of the machine: the load average (1 min) is recorded before every command.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _provenance import SHARED, corpus, markdown_table, shared_note, write_results

FULL = (60, 300, 1000)
QUICK = (60, 120)
GLARE = str(Path(sys.executable).with_name("glare"))
WORKERS = len(os.sched_getaffinity(0))


def _timed(argv: list[str]) -> dict:
    """Wall seconds, CPU seconds (its workers' included), peak RSS (MB), exit code and the
    load average before, of `argv` in a fresh process. The peak is the largest one process reached (the parent or one worker;
    forked workers share most pages with it)."""
    load = os.getloadavg()[0]
    with tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        err.seek(0)
        stderr = err.read().decode(errors="replace")
    rc = os.waitstatus_to_exitcode(status)
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "rss_mb": usage.ru_maxrss / 1024.0, "rc": rc,
            "load": round(load, 2),
            "stderr_tail": stderr[-300:] if rc not in (0, 3) else ""}


def _same_plan(a: Path, b: Path) -> bool:
    one, two = json.loads(a.read_text()), json.loads(b.read_text())
    one.pop("timings", None)
    two.pop("timings", None)
    return one == two


def _assembly(parts: int) -> Path:
    folder = corpus("scale", 1, 1, parts_min=parts, parts_max=parts)
    (case,) = [p for p in folder.iterdir() if p.is_dir()]
    return case


_TIMED = ("info_step", "plan_step", "plan_mesh_serial", "plan_mesh", "validate_mesh_serial", "validate_mesh")


def measure(sizes, work: Path) -> list[dict]:
    rows = []
    for n in sizes:
        case = _assembly(n)
        step, meshes = case / f"{case.name}.step", case / "meshes"
        plan_step, plan_mesh = work / f"{n}-step.plan.json", work / f"{n}-mesh.plan.json"
        serial_plan = work / f"{n}-mesh-serial.plan.json"
        row = {"parts": n, "case": case.name, "workers": WORKERS,
               "info_step": _timed([GLARE, "info", str(step)]),
               "plan_step": _timed([GLARE, "plan", str(step), "-o", str(plan_step)]),
               "plan_mesh_serial": _timed([GLARE, "plan", str(meshes), "-o", str(serial_plan), "--workers", "1"]),
               "plan_mesh": _timed([GLARE, "plan", str(meshes), "-o", str(plan_mesh)])}
        row["validate_mesh_serial"] = _timed([GLARE, "validate", str(meshes), str(plan_mesh), "--workers", "1"])
        row["validate_mesh"] = _timed([GLARE, "validate", str(meshes), str(plan_mesh)])
        plan = json.loads(plan_mesh.read_text())
        row["planner_s"] = plan["timings"]["total_s"]
        row["planner_serial_s"] = json.loads(serial_plan.read_text())["timings"]["total_s"]
        row["same_plan"] = _same_plan(plan_mesh, serial_plan)
        row["success"] = bool(plan["success"])
        row["valid"] = row["validate_mesh"]["rc"] == 0 and row["validate_mesh_serial"]["rc"] == 0
        rows.append(row)
        print(f"{n:5d} parts: info {row['info_step']['wall_s']:.1f} s, plan STEP {row['plan_step']['wall_s']:.1f} s, "
              f"plan meshes {row['plan_mesh_serial']['wall_s']:.1f} s serial / {row['plan_mesh']['wall_s']:.1f} s "
              f"on {WORKERS} (planner {row['planner_s']:.1f} s), validate {row['validate_mesh_serial']['wall_s']:.1f} / "
              f"{row['validate_mesh']['wall_s']:.1f} s, peak "
              f"{max(row[k]['rss_mb'] for k in ('plan_mesh', 'validate_mesh')):.0f} MB, same plan {row['same_plan']}",
              flush=True)
    return rows


def naive(meshes: str) -> dict:
    """The naive planner on the assembly at `meshes`, in this process: ``{parts, removed, seconds}``.

    Round after round, each part in place (in name order) is swept along +x, -x, +y, -y, +z,
    -z against the others; the first free sweep removes it. It stops when a round removes
    nothing. The same collision test as glare's planner, none of its reasoning.
    """
    import numpy as np

    from glare.geometry.sweep import CollisionWorld
    from glare.io.loader import load_assembly

    t0 = time.perf_counter()
    assembly = load_assembly(meshes)
    world = CollisionWorld(assembly)
    state = set(assembly.names)
    axes = np.vstack([np.eye(3), -np.eye(3)])[[0, 3, 1, 4, 2, 5]]
    while state:
        gone = next((p for p in sorted(state) if any(world.sweep(p, d, state, stop_at_first=True).free
                                                      for d in axes)), None)
        if gone is None:
            break
        state.discard(gone)
    return {"parts": len(assembly), "removed": len(assembly) - len(state), "seconds": time.perf_counter() - t0}


def shared(work: Path) -> list[dict]:
    rows = []
    for meshes in sorted((SHARED / "freecad-aplan").glob("*/meshes")):
        out = work / f"{meshes.parent.name}.plan.json"
        run = _timed([GLARE, "plan", str(meshes), "-o", str(out)])
        parts = len([p for p in meshes.iterdir() if p.suffix.lower() in (".obj", ".stl")])
        planner = json.loads(out.read_text())["timings"]["total_s"] if out.is_file() else None
        base = _timed([sys.executable, __file__, "--naive", str(meshes)])
        rows.append({"assembly": meshes.parent.name, "parts": parts, **run, "planner_s": planner,
                     "naive": base})
        print(f"{meshes.parent.name}: {run['wall_s']:.2f} s whole process, naive 6-axis sweep "
              f"{base['wall_s']:.2f} s", flush=True)
    return rows


def _targets(rows: list[dict], real: list[dict], quick: bool) -> list[list[str]]:
    """Issue 25's targets: ``[target, measured, met]`` rows."""
    def row_of(n):
        return next((r for r in rows if r["parts"] == n), None)

    def met(ok):
        return "yes" if ok else "**no**"

    out = []
    at300 = row_of(300) or rows[-1]
    ratio = at300["plan_step"]["wall_s"] / at300["info_step"]["wall_s"]
    out.append([f"{at300['parts']} parts: glare plan <= 1.3x glare info (STEP)",
                f"{at300['plan_step']['wall_s']:.1f} s / {at300['info_step']['wall_s']:.1f} s = {ratio:.2f}x",
                met(ratio <= 1.3)])
    big = row_of(1000)
    if big is None:
        out.append(["1000 parts: glare plan <= 45 s, plan + validate <= 60 s, <= 2 GB", "not run (--quick)", "-"])
    else:
        plan_s, both = big["plan_mesh"]["wall_s"], big["plan_mesh"]["wall_s"] + big["validate_mesh"]["wall_s"]
        peak = max(big["plan_mesh"]["rss_mb"], big["validate_mesh"]["rss_mb"])
        serial = big["plan_mesh_serial"]["wall_s"] + big["validate_mesh_serial"]["wall_s"]
        out.append(["1000 parts: glare plan <= 45 s (meshes)",
                    f"{plan_s:.1f} s on {big['workers']} workers ({big['plan_mesh_serial']['wall_s']:.1f} s on 1)",
                    met(plan_s <= 45.0)])
        out.append(["1000 parts: plan + validate <= 60 s within 2 GB",
                    f"{both:.1f} s on {big['workers']} ({serial:.1f} s on 1), peak {peak:.0f} MB",
                    met(both <= 60.0 and peak <= 2048.0)])
    ratios = [(r["naive"]["wall_s"] / r["wall_s"], r) for r in real if r["rc"] in (0, 3)]
    if ratios:
        worst, r = min(ratios, key=lambda x: x[0])
        out.append(["glare plan (meshes) >= 10x faster than the naive 6-axis sweep (the issue's mold is not in "
                    "../shared/data: the FreeCAD-APLAN meshes instead, the slowest ratio)",
                    f"{r['assembly']}: naive {r['naive']['wall_s']:.2f} s / glare {r['wall_s']:.2f} s = {worst:.2f}x",
                    met(worst >= 10.0)])
    else:
        out.append(["glare plan >= 10x faster than the naive 6-axis sweep", "not run (no ../shared/data)", "-"])
    small = rows[0]
    five = next((r for r in rows if r["parts"] == 5 * small["parts"]), None)
    if five is None:
        out.append(["planner time <= 5x for 5x the parts", "not run (--quick has no 5x size)", "-"])
    else:
        growth = five["planner_s"] / small["planner_s"]
        out.append([f"planner time <= 5x for 5x the parts ({small['parts']} -> {five['parts']})",
                    f"{small['planner_s']:.1f} s -> {five['planner_s']:.1f} s = {growth:.2f}x", met(growth <= 5.0)])
    speedup = at300["plan_mesh_serial"]["wall_s"] / at300["plan_mesh"]["wall_s"]
    out.append([f"parallel speed-up >= 1.6x on {at300['workers']} cores ({at300['parts']}-part glare plan)",
                f"{at300['plan_mesh_serial']['wall_s']:.1f} s / {at300['plan_mesh']['wall_s']:.1f} s = "
                f"{speedup:.2f}x, plans equal: {'yes' if at300['same_plan'] else 'NO'}",
                met(speedup >= 1.6 and at300["same_plan"])])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", action="store_true", help="write bench/results/scaling.json and .md")
    parser.add_argument("--quick", action="store_true", help="60 and 120 parts (smoke run)")
    parser.add_argument("--naive", metavar="MESHES", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.naive:
        print(json.dumps(naive(args.naive)))
        return
    sizes = QUICK if args.quick else FULL
    with tempfile.TemporaryDirectory(prefix="glare-scaling-") as tmp:
        rows = measure(sizes, Path(tmp))
        real = shared(Path(tmp)) if shared_note() is None else []
    base = rows[0]
    table = []
    for r in rows:
        pair = (r["plan_mesh_serial"]["wall_s"], r["plan_mesh"]["wall_s"])
        vpair = (r["validate_mesh_serial"]["wall_s"], r["validate_mesh"]["wall_s"])
        table.append([r["parts"], f"{r['info_step']['wall_s']:.1f}", f"{r['plan_step']['wall_s']:.1f}",
                      f"{r['plan_step']['wall_s'] / r['info_step']['wall_s']:.2f}×",
                      f"{r['planner_s']:.1f}", f"{r['planner_s'] / base['planner_s']:.2f}× for {r['parts'] / base['parts']:.0f}× parts",
                      f"{pair[0]:.1f} / {pair[1]:.1f} = {pair[0] / pair[1]:.2f}×",
                      f"{r['plan_mesh_serial']['cpu_s']:.1f} / {r['plan_mesh']['cpu_s']:.1f}",
                      f"{vpair[0]:.1f} / {vpair[1]:.1f} = {vpair[0] / vpair[1]:.2f}×",
                      f"{pair[1] + vpair[1]:.1f}",
                      f"{max(r['plan_mesh']['rss_mb'], r['validate_mesh']['rss_mb']):.0f}",
                      "yes" if r["success"] and r["valid"] and r["same_plan"] else "NO",
                      f"{min(r[k]['load'] for k in _TIMED):.1f}-{max(r[k]['load'] for k in _TIMED):.1f}"])
    tables = {"targets": markdown_table(["target (issue 25, 2 cores)", "measured", "met"],
                                        _targets(rows, real, args.quick)),
              "main": markdown_table(
        ["parts", "glare info STEP s", "glare plan STEP s", "plan / info", "planner s", "planner vs smallest",
         "glare plan meshes s, 1 / N workers", "its CPU s, 1 / N", "glare validate s, 1 / N workers", "plan + validate s (N)",
         "peak MB", "complete, valid, same plan", "load"], table)}
    if real:
        tables["shared"] = markdown_table(
            ["assembly (meshes)", "parts", "glare plan whole process s", "planner s", "peak MB",
             "naive 6-axis sweep s", "naive / glare"],
            [[r["assembly"], r["parts"], f"{r['wall_s']:.2f}", f"{r['planner_s']:.2f}" if r["planner_s"] else "-",
              f"{r['rss_mb']:.0f}", f"{r['naive']['wall_s']:.2f}", f"{r['naive']['wall_s'] / r['wall_s']:.2f}×"]
             for r in real])
    notes = [f"N = {WORKERS} workers (every core; `glare plan` and `glare validate` default). "
             "plan / info: `glare plan STEP` (load, relations, plan, grasps, --up auto, write) over `glare info STEP` "
             "(load) in the same run. planner s: the plan file's timings.total_s on N workers (relations and planning, "
             "no loading). glare plan meshes: `--workers 1` then the default, side by side; same plan: the two plan "
             "files are equal, timings aside; its CPU s: user + system seconds of the process and its workers (the "
             "work done, whatever the load). plan + validate: `glare plan MESHES` then `glare validate MESHES PLAN`, "
             "two processes, on N workers. peak MB: the largest single process (parent or one worker). load: the "
             "1-minute load average before each command of the row (the machine is shared; 2 means both cores busy "
             "with other work)."]
    if shared_note():
        notes.append(shared_note())
    if args.results:
        write_results("scaling", {"sizes": list(sizes), "rows": rows, "shared": real}, tables,
                      title="Planning cost against reading cost and part count",
                      data="glare generate --family scale --count 1 --seed 1 --parts-min N --parts-max N for N in "
                           + ", ".join(map(str, sizes)) + "; the FreeCAD-APLAN meshes of ../shared/data",
                      quick=args.quick, notes=notes)
    else:
        print("\n\n".join(tables.values()))


if __name__ == "__main__":
    main()
