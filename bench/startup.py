"""How long the ``glare`` command takes to start, and which heavy libraries a command loads.

    python bench/startup.py --results                 # bench/results/startup.json and .md
    python bench/startup.py --results --compare c084fa2  # the same commands on an older commit too
    python bench/startup.py --runs 3 --quick          # smoke run

Each command runs once to warm up and then ``--runs`` times in a fresh process; the table
gives the median and the fastest wall time (the fastest is the least disturbed by other load on the machine). The
mesh command reads the built-in ``beam`` (ASAP meshes), so it shows what mesh input costs
without OpenCascade. ``--compare REV`` checks REV out into a temporary git worktree and
runs the same commands against its ``src/`` (``PYTHONPATH``), in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _provenance import ROOT, markdown_table, write_results

#: Libraries issue 16 keeps out of the start (import names).
HEAVY = ("OCP", "trimesh", "torch", "coal", "matplotlib")


def _commands() -> list[tuple[str, list[str]]]:
    from glare import examples

    glare = str(Path(sys.executable).with_name("glare"))
    beam = str(examples.path("beam"))
    return [("glare --help", [glare, "--help"]),
            ("python -c 'import glare'", [sys.executable, "-c", "import glare"]),
            ("glare info BEAM (meshes)", [glare, "info", beam])]


def _env(src: Path | None) -> dict:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _time(argv: list[str], runs: int, env: dict) -> dict:
    # One run first, not counted: it writes the tree's __pycache__ and warms the file cache.
    subprocess.run(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    walls = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        walls.append(time.perf_counter() - t0)
    return {"median_s": statistics.median(walls), "min_s": min(walls), "runs": walls}


def _heavy_after(argv: list[str], env: dict) -> list[str]:
    """The HEAVY modules loaded by the same command, run through glare.cli.main in one interpreter."""
    if Path(argv[0]).name == "glare":
        code = f"import sys\nfrom glare.cli import main\ntry:\n    main({argv[1:]!r})\nexcept SystemExit:\n    pass\n"
    else:
        code = argv[2] + "\nimport sys\n"
    code += f"import json\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _measure(src: Path | None, runs: int) -> list[dict]:
    env = _env(src)
    rows = []
    for label, argv in _commands():
        rows.append({"command": label, **_time(argv, runs, env), "heavy_loaded": _heavy_after(argv, env)})
        print(f"{label:28s} median {rows[-1]['median_s']:.3f} s  min {rows[-1]['min_s']:.3f} s  "
              f"loads {', '.join(rows[-1]['heavy_loaded']) or 'none of ' + '/'.join(HEAVY)}", flush=True)
    return rows


def _worktree(rev: str, where: Path) -> Path:
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(where), rev], check=True)
    return where


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=9, help="runs per command (default 9)")
    parser.add_argument("--compare", metavar="REV", help="also time these commands on commit REV")
    parser.add_argument("--quick", action="store_true", help="3 runs per command (smoke run)")
    parser.add_argument("--results", action="store_true", help="write bench/results/startup.json and .md")
    args = parser.parse_args(argv)
    runs = 3 if args.quick else args.runs
    print("this tree:")
    rows = _measure(None, runs)
    before = None
    if args.compare:
        tmp = Path(tempfile.mkdtemp(prefix="glare-startup-"))
        try:
            tree = _worktree(args.compare, tmp / "tree")
            print(f"{args.compare}:")
            before = _measure(tree / "src", runs)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tmp / "tree")], check=False)
            shutil.rmtree(tmp, ignore_errors=True)
    header = ["command", "median s", "fastest s", "heavy libraries loaded"]
    if before:
        header += [f"{args.compare}: median s", f"{args.compare}: loaded"]
    body = []
    for i, r in enumerate(rows):
        line = [r["command"], f"{r['median_s']:.3f}", f"{r['min_s']:.3f}", ", ".join(r["heavy_loaded"]) or "none"]
        if before:
            line += [f"{before[i]['median_s']:.3f}", ", ".join(before[i]["heavy_loaded"]) or "none"]
        body.append(line)
    table = markdown_table(header, body)
    print(table)
    if args.results:
        write_results("startup", {"runs_per_command": runs, "heavy": list(HEAVY), "rows": rows,
                                  "compare": args.compare, "before": before},
                      {"main": table}, title="Start-up time of the glare command", quick=args.quick,
                      data=f"{runs} fresh processes per command; heavy libraries checked: {', '.join(HEAVY)}"
                           + (f"; the same commands on commit {args.compare} in the same run" if before else ""),
                      notes=["Wall time of the whole process, measured by the parent. Issue 16 asks for "
                             "`glare --help` under 0.3 s and no OpenCascade (OCP) for mesh input."])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
