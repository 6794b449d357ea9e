"""Plan and validate assemblies; print wall time, per-stage times and peak memory.

Each assembly runs in its own child process, so its peak memory (max RSS) is its own::

    .venv/bin/python bench/plan_folder.py                      # built-in examples + ../shared/data
    .venv/bin/python bench/plan_folder.py PATH [PATH ...] --relations extract --json out.json

A PATH is an assembly (STEP file or mesh folder) or a folder of them; ``example:NAME`` names
a built-in example. ``--relations none`` plans from geometry alone, ``extract`` runs
``glare.relations.extract_relations`` first (its time is reported apart), ``truth`` uses an
example's true relations. Success is the validator's verdict, never the planner's claim.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
DEFAULT_SHARED = [
    "freecad-aplan/001_bourjault_pen_simple/meshes", "freecad-aplan/002_bourjault_pen_complex/meshes",
    "asap/beam_assembly", "freecad-aplan/003_multiplate_clutch/meshes", "freecad-aplan/006_diaphragm_pump/meshes",
    "freecad-aplan/008_toy_truck/meshes",
]


def _one(target: str, relations: str, seed: int) -> dict:
    """Plan and validate one assembly in this process; return the measurements."""
    from glare import examples
    from glare.io import load_assembly
    from glare.model import RelationalModel
    from glare.planning import plan, validate

    t0 = time.perf_counter()
    if target.startswith("example:"):
        name = target.split(":", 1)[1]
        assembly = examples.load(name)
    else:
        name, assembly = Path(target).name, load_assembly(target)
        if name == "meshes":
            name = Path(target).parent.name
    load_s = time.perf_counter() - t0
    if relations == "none":
        rels = RelationalModel()
    elif relations == "truth" and target.startswith("example:"):
        rels = examples.truth(name)
    else:
        rels = None  # plan() extracts them and times it
    t0 = time.perf_counter()
    result = plan(assembly, rels, seed=seed)
    plan_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    report = validate(assembly, result, seed=seed)
    validate_s = time.perf_counter() - t0
    t = result.timings
    return {
        "assembly": name, "parts": len(assembly), "triangles": int(sum(len(p.triangles) for p in assembly.parts)),
        "relations": relations, "removed": len(result.steps), "planner_success": result.success,
        "valid": report.valid, "success": result.success and report.valid,
        "failures": [str(f) for f in report.failures][:10], "interfering": len(result.interfering),
        "load_s": load_s, "plan_s": plan_s, "validate_s": validate_s,
        "relations_s": t.relations_s, "raycast_s": t.raycast_s, "directions_s": t.directions_s,
        "collision_s": t.collision_s, "symbolic_s": t.symbolic_s,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def _targets(paths: list[str]) -> list[str]:
    if not paths:
        from glare import examples

        out = [f"example:{n}" for n in examples.names()]
        out += [str(SHARED / p) for p in DEFAULT_SHARED if (SHARED / p).exists()]
        return out
    out = []
    for p in paths:
        path = Path(p)
        if p.startswith("example:") or path.is_file() or any(path.glob("*.obj")) or (path / "config.json").exists():
            out.append(p)
        elif path.is_dir():
            out += [str(c) for c in sorted(path.iterdir()) if c.is_dir() or c.suffix.lower() in (".step", ".stp")]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", help="assemblies, folders of assemblies, or example:NAME")
    parser.add_argument("--relations", choices=["none", "extract", "truth"], default="none",
                        help="where relations come from (default none: geometry alone)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="also write the rows, command, commit and CPU here")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(_one(args.one, args.relations, args.seed)))
        return 0
    rows = []
    header = (f"{'assembly':28s} {'parts':>5s} {'ok':>3s} {'plan s':>7s} {'rays':>6s} {'dirs':>6s} {'coll':>6s} "
              f"{'symb':>6s} {'rel s':>6s} {'valid s':>7s} {'peak MB':>8s}")
    print(header)
    for target in _targets(args.paths):
        relations = args.relations if args.relations != "truth" or target.startswith("example:") else "extract"
        proc = subprocess.run([sys.executable, __file__, "--one", target, "--relations", relations,
                               "--seed", str(args.seed)], capture_output=True, text=True)
        if proc.returncode != 0:
            print(f"{target}: failed\n{proc.stderr[-2000:]}")
            rows.append({"assembly": target, "error": proc.stderr[-2000:]})
            continue
        row = json.loads(proc.stdout.strip().splitlines()[-1])
        rows.append(row)
        ok = "yes" if row["success"] else ("inv" if not row["valid"] else "no")
        print(f"{row['assembly'][:28]:28s} {row['parts']:5d} {ok:>3s} {row['plan_s']:7.2f} {row['raycast_s']:6.2f} "
              f"{row['directions_s']:6.2f} {row['collision_s']:6.2f} {row['symbolic_s']:6.2f} {row['relations_s']:6.2f} "
              f"{row['validate_s']:7.2f} {row['peak_mb']:8.0f}")
        for failure in row["failures"][:3]:
            print(f"    {failure}")
    if args.json:
        commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
        meta = {"command": " ".join([sys.executable] + sys.argv), "commit": commit, "cpu": platform.processor(),
                "cores": os.cpu_count(), "load": os.getloadavg(), "rows": rows}
        args.json.write_text(json.dumps(meta, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
