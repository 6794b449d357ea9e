"""Planning cost against reading cost and against part count (issue 16's speed figures).

    python bench/scaling.py --results             # scale assemblies of 60, 300 and 1000 parts
    python bench/scaling.py --results --quick     # 60 and 120 parts (smoke run)

Each assembly is ``glare generate --family scale --count 1 --seed 1 --parts-min N
--parts-max N`` (cached under ``bench/.corpus/``). Every command runs in a fresh process,
timed from outside (wall seconds, peak resident memory from ``wait4``):

* ``glare info STEP`` and ``glare plan STEP``: planning whole process against reading;
* ``glare plan MESHES`` and ``glare validate MESHES PLAN``: the plan and its validation;
* the planner's own time (``timings.total_s`` of the plan file, relations included) by part
  count, against the smallest assembly of the same family;
* ``glare plan MESHES`` for each FreeCAD-APLAN assembly of the shared data, whole process.

Timings depend on the load of the machine: the load average is recorded with them.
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


def _timed(argv: list[str]) -> dict:
    """Wall seconds, peak RSS (MB) and exit code of `argv` in a fresh process."""
    with tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        err.seek(0)
        stderr = err.read().decode(errors="replace")
    rc = os.waitstatus_to_exitcode(status)
    return {"wall_s": wall, "rss_mb": usage.ru_maxrss / 1024.0, "rc": rc,
            "stderr_tail": stderr[-300:] if rc not in (0, 3) else ""}


def _assembly(parts: int) -> Path:
    folder = corpus("scale", 1, 1, parts_min=parts, parts_max=parts)
    (case,) = [p for p in folder.iterdir() if p.is_dir()]
    return case


def measure(sizes, work: Path) -> list[dict]:
    rows = []
    for n in sizes:
        case = _assembly(n)
        step, meshes = case / f"{case.name}.step", case / "meshes"
        plan_step, plan_mesh = work / f"{n}-step.plan.json", work / f"{n}-mesh.plan.json"
        row = {"parts": n, "case": case.name,
               "info_step": _timed([GLARE, "info", str(step)]),
               "plan_step": _timed([GLARE, "plan", str(step), "-o", str(plan_step)]),
               "plan_mesh": _timed([GLARE, "plan", str(meshes), "-o", str(plan_mesh)])}
        row["validate_mesh"] = _timed([GLARE, "validate", str(meshes), str(plan_mesh)])
        plan = json.loads(plan_mesh.read_text())
        row["planner_s"] = plan["timings"]["total_s"]
        row["success"] = bool(plan["success"])
        row["valid"] = row["validate_mesh"]["rc"] == 0
        rows.append(row)
        print(f"{n:5d} parts: info {row['info_step']['wall_s']:.1f} s, plan STEP {row['plan_step']['wall_s']:.1f} s, "
              f"plan meshes {row['plan_mesh']['wall_s']:.1f} s (planner {row['planner_s']:.1f} s), "
              f"validate {row['validate_mesh']['wall_s']:.1f} s, peak {max(row[k]['rss_mb'] for k in ('plan_mesh', 'validate_mesh')):.0f} MB",
              flush=True)
    return rows


def shared(work: Path) -> list[dict]:
    rows = []
    for meshes in sorted((SHARED / "freecad-aplan").glob("*/meshes")):
        out = work / f"{meshes.parent.name}.plan.json"
        run = _timed([GLARE, "plan", str(meshes), "-o", str(out)])
        parts = len([p for p in meshes.iterdir() if p.suffix.lower() in (".obj", ".stl")])
        planner = json.loads(out.read_text())["timings"]["total_s"] if out.is_file() else None
        rows.append({"assembly": meshes.parent.name, "parts": parts, **run, "planner_s": planner})
        print(f"{meshes.parent.name}: {run['wall_s']:.2f} s whole process", flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--results", action="store_true", help="write bench/results/scaling.json and .md")
    parser.add_argument("--quick", action="store_true", help="60 and 120 parts (smoke run)")
    args = parser.parse_args()
    sizes = QUICK if args.quick else FULL
    with tempfile.TemporaryDirectory(prefix="glare-scaling-") as tmp:
        rows = measure(sizes, Path(tmp))
        real = shared(Path(tmp)) if shared_note() is None else []
    base = rows[0]
    table = []
    for r in rows:
        table.append([r["parts"], f"{r['info_step']['wall_s']:.1f}", f"{r['plan_step']['wall_s']:.1f}",
                      f"{r['plan_step']['wall_s'] / r['info_step']['wall_s']:.2f}×",
                      f"{r['planner_s']:.1f}", f"{r['planner_s'] / base['planner_s']:.2f}× for {r['parts'] / base['parts']:.0f}× parts",
                      f"{r['plan_mesh']['wall_s']:.1f}", f"{r['validate_mesh']['wall_s']:.1f}",
                      f"{r['plan_mesh']['wall_s'] + r['validate_mesh']['wall_s']:.1f}",
                      f"{max(r['plan_mesh']['rss_mb'], r['validate_mesh']['rss_mb']):.0f}",
                      "yes" if r["success"] and r["valid"] else "NO"])
    tables = {"main": markdown_table(
        ["parts", "glare info STEP s", "glare plan STEP s", "plan / info", "planner s", "planner vs smallest",
         "glare plan meshes s", "glare validate s", "plan + validate s", "peak MB", "complete and valid"], table)}
    if real:
        tables["shared"] = markdown_table(
            ["assembly (meshes)", "parts", "glare plan whole process s", "planner s", "peak MB"],
            [[r["assembly"], r["parts"], f"{r['wall_s']:.2f}", f"{r['planner_s']:.2f}" if r["planner_s"] else "-",
              f"{r['rss_mb']:.0f}"] for r in real])
    notes = ["plan / info: `glare plan STEP` (load, relations, plan, write) over `glare info STEP` (load) in the same run. "
             "planner s: the plan file's timings.total_s (relations and planning, no loading). "
             "plan + validate: `glare plan MESHES` then `glare validate MESHES PLAN`, two processes."]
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
