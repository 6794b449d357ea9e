"""Time STEP loading (parse + transfer, then tessellation and face classification).

    python bench/load_step.py                      # the truck (if ../shared is there), pen, examples
    python bench/load_step.py FILE.step ... --repeat 5 --json out.json
    python bench/load_step.py --instances 400      # adds a pathological file: one shape placed 400 times

Prints a table and writes JSON with the command, git commit, CPU and per-file seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from _provenance import git_commit as _commit, cpu as _cpu

ROOT = Path(__file__).resolve().parents[1]
TRUCK = ROOT.parent / "shared" / "data" / "freecad-aplan" / "008_toy_truck" / "asm_cement_mixer_truck.stp"


def _parse_seconds(path: Path) -> float:
    """Seconds for OCCT alone to parse and transfer the file into an XCAF document."""
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDocStd import TDocStd_Document

    start = time.perf_counter()
    doc = TDocStd_Document(TCollection_ExtendedString("XCAF"))
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    reader.ReadFile(str(path))
    reader.Transfer(doc)
    return time.perf_counter() - start


def _instanced(folder: Path, count: int) -> Path:
    """A STEP file with one screw-like cylinder placed `count` times on a grid."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Trsf, gp_Vec
    from OCP.TopLoc import TopLoc_Location

    from glare.io.step import write_step

    pin = BRepPrimAPI_MakeCylinder(2.5, 16.0).Shape()
    side = max(1, int(count**0.5))
    parts = []
    for k in range(count):
        trsf = gp_Trsf()
        trsf.SetTranslation(gp_Vec(10.0 * (k % side), 10.0 * (k // side), 0.0))
        parts.append(("pin", pin.Located(TopLoc_Location(trsf))))
    return write_step(parts, folder / f"instanced_{count}.step", name=f"instanced_{count}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="*", type=Path, help="STEP files (default: truck, pen, generated examples)")
    parser.add_argument("--repeat", type=int, default=3, help="loads per file; the table shows min and median")
    parser.add_argument("--deflection", type=float, default=0.002, help="relative chordal deflection")
    parser.add_argument("--instances", type=int, default=0, help="add a file with one shape placed N times")
    parser.add_argument("--json", type=Path, default=ROOT / "bench" / "results" / "load_step.json", help="JSON output")
    args = parser.parse_args(argv)

    import glare.io.step as step  # timed apart from the loads
    from glare import examples

    paths = list(args.paths)
    if not paths:
        paths = ([TRUCK] if TRUCK.is_file() else []) + [
            examples.path(n) for n in examples.names() if examples.path(n).suffix == ".step"
        ]
    tmp = tempfile.TemporaryDirectory()
    if args.instances:
        paths.append(_instanced(Path(tmp.name), args.instances))

    rows = []
    for path in paths:
        seconds = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            assembly = step.read_step(path, deflection=args.deflection)
            seconds.append(time.perf_counter() - start)
        parse = min(_parse_seconds(path) for _ in range(args.repeat))
        rows.append({
            "file": str(path),
            "parts": len(assembly),
            "triangles": int(sum(len(p.triangles) for p in assembly)),
            "faces": int(sum(len(p.faces) for p in assembly)),
            "seconds": seconds,
            "min_s": min(seconds),
            "median_s": statistics.median(seconds),
            "parse_transfer_s": parse,
            "mesh_classify_s": max(min(seconds) - parse, 0.0),
        })
    tmp.cleanup()

    header = f"{'file':40s} {'parts':>5s} {'tris':>8s} {'faces':>6s} {'min s':>7s} {'median s':>8s} {'parse s':>7s} {'mesh s':>7s}"
    print(header)
    print("-" * len(header))
    for r in rows:
        print(f"{Path(r['file']).name[:40]:40s} {r['parts']:5d} {r['triangles']:8d} {r['faces']:6d} "
              f"{r['min_s']:7.3f} {r['median_s']:8.3f} {r['parse_transfer_s']:7.3f} {r['mesh_classify_s']:7.3f}")
    result = {
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "git_commit": _commit(),
        "cpu": _cpu(),
        "cpu_count": os.cpu_count(),
        "load_average": os.getloadavg(),
        "python": platform.python_version(),
        "deflection": args.deflection,
        "repeat": args.repeat,
        "results": rows,
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
