"""Plan and validate assemblies; print wall time, per-stage times and peak memory.

Each assembly runs in its own child process, so its peak memory (max RSS) is its own::

    python bench/plan_folder.py --relations extract --results   # the README's table (shared data)
    python bench/plan_folder.py --quick --results                # smoke run: built-in examples + one pen
    python bench/plan_folder.py PATH [PATH ...] --relations extract --json out.json

A PATH is an assembly (STEP file or mesh folder) or a folder of them; ``example:NAME`` names
a built-in example. Without PATHs: the real assemblies of ``../shared/data`` the README
quotes (skipped, and said so, when that folder is missing; the built-in examples then).
``--relations none`` plans from geometry alone, ``extract`` runs
``glare.relations.extract_relations`` first (its time is reported apart), ``truth`` uses an
example's true relations. Success is the validator's verdict (``glare.validate``), never
the planner's claim. ``--results`` writes ``bench/results/plan_folder.json`` and ``.md``.
Planning is seeded (``--seed``). Each assembly runs twice, side by side: with ``workers=1``
(serial) and with every core (the default, :mod:`glare.parallel`); the table gives both
plan and validate times, the number of workers and the speed-up, and the two plans must be
the same (timings aside).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

from _provenance import SHARED, markdown_table, provenance, shared_note, write_results

#: (label, path under ../shared/data) of the README's planning table.
DEFAULT_SHARED = [
    ("pen, simple (STEP)", "freecad-aplan/001_bourjault_pen_simple/asm_bourjault_ballpoint.stp"),
    ("pen, complex (STEP)", "freecad-aplan/002_bourjault_pen_complex/asm_bourjault_ballpoint.stp"),
    ("ASAP beam (meshes)", "asap/beam_assembly"),
    ("clutch (meshes, 14 nodes)", "freecad-aplan/003_multiplate_clutch/meshes"),
    ("clutch (STEP, screws apart)", "freecad-aplan/003_multiplate_clutch/asm_multiplate_clutch.step"),
    ("diaphragm pump (STEP)", "freecad-aplan/006_diaphragm_pump/asm_diaphragm_pump.step"),
    ("toy truck (STEP)", "freecad-aplan/008_toy_truck/asm_cement_mixer_truck.stp"),
]
QUICK_SHARED = DEFAULT_SHARED[:1]
QUICK_EXAMPLES = ("bolted_plate", "interlocked")


WORKERS = len(os.sched_getaffinity(0))


def _one(target: str, relations: str, seed: int, workers: int) -> dict:
    """Plan and validate one assembly in this process (:func:`glare.run`); return the measurements."""
    from functools import partial

    from glare import RunOptions, examples, run, validate
    from glare.io import step  # noqa: F401 - OpenCascade's import is not reading time
    from glare.io.plan_json import plan_to_dict

    if target.startswith("example:"):
        name = target.split(":", 1)[1]
    else:
        name = Path(target).name
        if name == "meshes":
            name = Path(target).parent.name
    if relations == "truth" and target.startswith("example:"):
        source = examples.truth(name)
    else:
        source = "none" if relations == "none" else None  # None: plan() extracts them and times it
    result = run(target, RunOptions(seed=seed, workers=workers), relations=source,
                 validator=partial(validate, seed=seed, workers=workers))
    assembly, planned, report, times = result.assembly, result.plan, result.validation, result.timings
    t = planned.timings
    fingerprint = plan_to_dict(result.final)
    fingerprint.pop("timings")
    return {
        "workers": workers, "plan": json.dumps(fingerprint, sort_keys=True),
        "assembly": name, "parts": len(assembly), "triangles": int(sum(len(p.triangles) for p in assembly.parts)),
        "relations": relations, "removed": len(planned.steps), "planner_success": planned.success,
        "valid": report.valid, "success": planned.success and report.valid,
        "failures": [str(f) for f in report.failures][:10], "interfering": len(planned.interfering),
        "load_s": times["load_s"], "plan_s": times["plan_s"], "validate_s": times["validate_s"],
        "relations_s": t.relations_s, "raycast_s": t.raycast_s, "directions_s": t.directions_s,
        "collision_s": t.collision_s, "symbolic_s": t.symbolic_s,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def _targets(paths: list[str], quick: bool) -> tuple[list[tuple[str, str]], list[str]]:
    """(label, target) pairs to run, and notes on what was left out."""
    notes = []
    if not paths:
        from glare import examples

        out = [(f"example:{n}", f"example:{n}") for n in QUICK_EXAMPLES] if quick else []
        note = shared_note()
        if note:
            notes.append(note)
            out = out or [(f"example:{n}", f"example:{n}") for n in examples.names()]
        else:
            out += [(label, str(SHARED / p)) for label, p in (QUICK_SHARED if quick else DEFAULT_SHARED)
                    if (SHARED / p).exists()]
        return out, notes
    out = []
    for p in paths:
        path = Path(p)
        if p.startswith("example:") or path.is_file() or any(path.glob("*.obj")) or (path / "config.json").exists():
            out.append((p, p))
        elif path.is_dir():
            out += [(str(c), str(c)) for c in sorted(path.iterdir())
                    if c.is_dir() or c.suffix.lower() in (".step", ".stp")]
    return out, notes


def _markdown(rows: list[dict]) -> str:
    body = []
    for r in rows:
        if "error" in r:
            body.append([r["label"], "-", "error (see the JSON)", "-", "-", "-", "-", "-", "-"])
            continue
        verdict = "yes" if r["success"] else ("plan rejected" if not r["valid"] else
                                              f"no ({r['parts'] - r['removed']} parts stuck)")
        serial = r["serial"]
        body.append([r["label"], r["parts"], verdict,
                     f"{serial['plan_s']:.2f} / {r['plan_s']:.2f} = {serial['plan_s'] / r['plan_s']:.2f}×",
                     " / ".join(f"{r[k]:.2f}" for k in ("raycast_s", "directions_s", "collision_s", "symbolic_s")),
                     f"{r['relations_s']:.2f}",
                     f"{serial['validate_s']:.2f} / {r['validate_s']:.2f} = {serial['validate_s'] / r['validate_s']:.2f}×",
                     "yes" if r["same_plan"] else "**NO**", f"{r['peak_mb']:.0f}"])
    return markdown_table(["assembly", "parts", "valid plan", f"plan s, 1 / {WORKERS} workers",
                           f"rays / dirs / collision / symbolic s ({WORKERS})", "relations s",
                           f"validate s, 1 / {WORKERS} workers", "same plan", "peak MB"], body)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", help="assemblies, folders of assemblies, or example:NAME")
    parser.add_argument("--relations", choices=["none", "extract", "truth"], default="none",
                        help="where relations come from (default none: geometry alone)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="two built-in examples and one pen only (smoke run)")
    parser.add_argument("--results", action="store_true",
                        help="write bench/results/plan_folder.json and .md (what the README quotes)")
    parser.add_argument("--json", type=Path, help="also write the rows, command, commit and CPU here")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    parser.add_argument("--workers", type=int, default=WORKERS, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(_one(args.one, args.relations, args.seed, args.workers)))
        return 0
    rows = []
    header = (f"{'assembly':28s} {'parts':>5s} {'ok':>3s} {'plan s':>7s} {'rays':>6s} {'dirs':>6s} {'coll':>6s} "
              f"{'symb':>6s} {'rel s':>6s} {'valid s':>7s} {'peak MB':>8s}")
    print(header)
    targets, notes = _targets(args.paths, args.quick)
    for label, target in targets:
        relations = args.relations if args.relations != "truth" or target.startswith("example:") else "extract"
        found = []
        for workers in (1, WORKERS):
            proc = subprocess.run([sys.executable, __file__, "--one", target, "--relations", relations,
                                   "--seed", str(args.seed), "--workers", str(workers)], capture_output=True, text=True)
            if proc.returncode != 0:
                break
            found.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        if proc.returncode != 0:
            print(f"{target}: failed\n{proc.stderr[-2000:]}")
            rows.append({"label": label, "assembly": target, "error": proc.stderr[-2000:]})
            continue
        serial, row = found
        row = {"label": label, **row, "same_plan": serial.pop("plan") == row.pop("plan"),
               "serial": {k: serial[k] for k in ("plan_s", "validate_s", "peak_mb", "valid")}}
        rows.append(row)
        ok = "yes" if row["success"] else ("inv" if not row["valid"] else "no")
        print(f"{label[:28]:28s} {row['parts']:5d} {ok:>3s} {row['plan_s']:7.2f} (serial {row['serial']['plan_s']:.2f}, "
              f"same plan {row['same_plan']}) {row['raycast_s']:6.2f} "
              f"{row['directions_s']:6.2f} {row['collision_s']:6.2f} {row['symbolic_s']:6.2f} {row['relations_s']:6.2f} "
              f"{row['validate_s']:7.2f} {row['peak_mb']:8.0f}", flush=True)
        for failure in row["failures"][:3]:
            print(f"    {failure}")
    if args.json:
        args.json.write_text(json.dumps({**provenance(), "rows": rows}, indent=1) + "\n")
    if args.results:
        where = {"none": "no relations (geometry alone)", "extract": "relations extracted geometrically "
                 "(glare.extract_relations, timed in the relations column)", "truth": "the examples' true relations"}
        names = ", ".join(label for label, _ in targets)
        write_results("plan_folder", {"relations": args.relations, "seed": args.seed, "rows": rows},
                      {"main": _markdown(rows)}, title="Planning on real assemblies", quick=args.quick,
                      data=f"{names}; {where[args.relations]}; planner seed {args.seed}; each in its own process",
                      notes=notes + [f"Each assembly planned and validated with workers=1, then on {WORKERS} workers "
                                     "(every core), each in its own process; the stage columns are the parallel "
                                     "run's (summed over workers). same plan: both plans equal, timings aside. "
                                     "valid plan: every part removed and glare.validate accepts the plan. "
                                     "plan s includes the relations column when relations are extracted; "
                                     "stages can repeat per part, so they need not sum to plan s."])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
