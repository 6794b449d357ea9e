"""Precision and recall of geometric relation extraction against known true relations.

    python bench/relations_vs_truth.py /work/data/gen100               # STEP, threaded parts from the truth
    python bench/relations_vs_truth.py /work/data/gen100 --input mesh --detect-threads
    python bench/relations_vs_truth.py --examples                      # the built-in examples only
    python bench/relations_vs_truth.py CORPUS --examples --json out.json

A corpus is a folder of assembly folders, as ``glare generate`` writes them: each holds
``<name>.step``, ``meshes/`` and ``relations.json`` (the truth); ``index.csv`` at the top
gives the order and the family of each (without it, every sub-folder with a
``relations.json`` is taken, family unknown). Each assembly is loaded from its STEP
(B-rep faces) or from its meshes (faces found by patch segmentation), its relations are
extracted with :func:`glare.relations.extract_relations`, and
:func:`glare.relations.compare` matches them with the truth (``--max-distance`` mm and
``--max-angle`` degrees, the defaults being compare's). The threaded parts are the
truth's ``threaded`` set, declared as the user would (``--detect-threads`` declares none
and relies on detection). The built-in examples (``--examples``) are measured from STEP
and from their meshes against :func:`glare.examples.truth` (the beam, stored as meshes,
from its meshes both times).

Printed: one table per input with tp / predicted / truth, precision and recall per
relation type and overall, the same per family, and the first mismatches with their
assembly. Extraction is deterministic, so there is no seed.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

from rich.console import Console
from rich.table import Table

from glare import examples
from glare.io import load_assembly
from glare.io.meshes import write_mesh_folder
from glare.io.relations_json import read_relations
from glare.relations import compare, extract_relations

TYPES = ("congruent", "concentric", "screwed")


def corpus_items(folder: Path) -> list[tuple[str, str, Path]]:
    """(assembly name, family, assembly folder) of a corpus, in index order."""
    index = folder / "index.csv"
    if index.is_file():
        with index.open(newline="") as f:
            return [(row["name"], row.get("family", "?"), folder / row["name"]) for row in csv.DictReader(f)]
    return [(d.name, "?", d) for d in sorted(folder.iterdir()) if (d / "relations.json").is_file()]


def _source(directory: Path, name: str, kind: str) -> Path:
    return directory / f"{name}.step" if kind == "step" else directory / "meshes"


def _counts(result: dict) -> dict:
    return {t: {k: result[t][k] for k in ("tp", "predicted", "truth")} for t in (*TYPES, "all")}


def _add(total: dict, counts: dict) -> None:
    for t, c in counts.items():
        for k, v in c.items():
            total[t][k] += v


def _ratios(c: dict) -> tuple[float, float]:
    precision = c["tp"] / c["predicted"] if c["predicted"] else 1.0
    recall = c["tp"] / c["truth"] if c["truth"] else 1.0
    return precision, recall


def _describe(relation) -> str:
    return f"{relation.type.value} {relation.parts[0]}–{relation.parts[1]} clearance {relation.clearance:+.3f}"


def measure(items, kind: str, *, detect: bool, max_distance: float, max_angle: float, console: Console) -> dict:
    """Totals per type and per family, the mismatches, and the time, for one input kind."""
    total = defaultdict(lambda: Counter(tp=0, predicted=0, truth=0))
    families: dict[str, dict] = defaultdict(lambda: defaultdict(lambda: Counter(tp=0, predicted=0, truth=0)))
    mismatches, seconds = [], 0.0
    for n, (name, family, assembly_source, truth) in enumerate(items, 1):
        assembly = load_assembly(assembly_source)
        start = time.perf_counter()
        predicted = extract_relations(assembly, threaded=() if detect else truth.threaded)
        seconds += time.perf_counter() - start
        result = compare(predicted, truth, max_distance=max_distance, max_angle_deg=max_angle)
        counts = _counts(result)
        _add(total, counts)
        _add(families[family], counts)
        mismatches += [(name, "missed", _describe(r)) for r in result["missed"]]
        mismatches += [(name, "extra", _describe(r)) for r in result["extra"]]
        console.log(f"{kind} {n}/{len(items)} {name}: {counts['all']['tp']}/{counts['all']['predicted']}/"
                    f"{counts['all']['truth']}", highlight=False)
    return {"kind": kind, "assemblies": len(items), "extract_s": round(seconds, 2),
            "total": {t: dict(c) for t, c in total.items()},
            "families": {f: {t: dict(c) for t, c in fam.items()} for f, fam in sorted(families.items())},
            "mismatches": mismatches}


def _table(title: str, rows: dict) -> Table:
    table = Table(title=title)
    for col in ("type", "tp", "predicted", "truth", "precision", "recall"):
        table.add_column(col, justify="left" if col == "type" else "right")
    for t in (*TYPES, "all"):
        c = rows[t]
        p, r = _ratios(c)
        table.add_row(t, str(c["tp"]), str(c["predicted"]), str(c["truth"]), f"{p:.4f}", f"{r:.4f}")
    return table


def _family_table(title: str, families: dict) -> Table:
    table = Table(title=title)
    table.add_column("family")
    for t in (*TYPES, "all"):
        table.add_column(f"{t} P / R", justify="right")
    for family, rows in families.items():
        table.add_row(family, *(" / ".join(f"{v:.3f}" for v in _ratios(rows[t])) for t in (*TYPES, "all")))
    return table


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("corpus", nargs="?", type=Path, help="folder of assembly folders (glare generate's layout)")
    parser.add_argument("--input", choices=("step", "mesh", "both"), default="step",
                        help="load each corpus assembly from its STEP, its meshes, or both (default step)")
    parser.add_argument("--examples", action="store_true", help="also measure the built-in examples (STEP and mesh)")
    parser.add_argument("--detect-threads", action="store_true",
                        help="declare no threaded parts; rely on thread detection")
    parser.add_argument("--limit", type=int, default=None, help="only the first N corpus assemblies")
    parser.add_argument("--max-distance", type=float, default=1.0, help="origin threshold, mm (default 1)")
    parser.add_argument("--max-angle", type=float, default=5.0, help="direction threshold, degrees (default 5)")
    parser.add_argument("--show", type=int, default=20, help="mismatches to print per input (default 20)")
    parser.add_argument("--json", type=Path, help="write the totals, per family, and every mismatch here")
    args = parser.parse_args(argv)
    if args.corpus is None and not args.examples:
        parser.error("give a corpus folder, --examples, or both")
    console = Console()
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        if args.corpus is not None:
            if not args.corpus.is_dir():
                parser.error(f"{args.corpus} is not a folder")
            listed = corpus_items(args.corpus)[:args.limit]
            kinds = ("step", "mesh") if args.input == "both" else (args.input,)
            for kind in kinds:
                items = [(name, family, _source(d, name, kind), read_relations(d / "relations.json"))
                         for name, family, d in listed]
                runs.append((f"{args.corpus.name} ({kind})", measure(
                    items, kind, detect=args.detect_threads, max_distance=args.max_distance,
                    max_angle=args.max_angle, console=console)))
        if args.examples:
            for kind in ("step", "mesh"):
                items = []
                for name in examples.names():
                    # An example stored as meshes (the beam) is measured from them both times.
                    source = examples.path(name)
                    if kind == "mesh" and source.suffix.lower() in (".step", ".stp"):
                        source = Path(tmp) / name
                        write_mesh_folder(examples.load(name), source)
                    items.append((name, "example", source, examples.truth(name)))
                runs.append((f"examples ({kind})", measure(
                    items, kind, detect=args.detect_threads, max_distance=args.max_distance,
                    max_angle=args.max_angle, console=console)))
    for title, run in runs:
        console.print(_table(f"{title}: {run['assemblies']} assemblies, extraction {run['extract_s']} s", run["total"]))
        if len(run["families"]) > 1:
            console.print(_family_table(f"{title}: per family", run["families"]))
        for name, what, text in run["mismatches"][:args.show]:
            console.print(f"  {name}: {what} {text}", highlight=False)
        if len(run["mismatches"]) > args.show:
            console.print(f"  … {len(run['mismatches']) - args.show} more mismatches")
    if args.json:
        args.json.write_text(json.dumps({"command": " ".join(sys.argv), "runs": dict(runs)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
