"""``glare generate``: parametric assemblies with true relations and a true sequence."""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

from typing import TYPE_CHECKING

from . import command, console

if TYPE_CHECKING:
    from rich.table import Table

__all__: list[str] = []


def _family(name: str) -> str:
    """``--family``, checked against the generator's families (imported here, not at start)."""
    from ..generate.families import FAMILIES

    if name != "all" and name not in FAMILIES:
        choices = ", ".join(repr(n) for n in ("all", *FAMILIES))
        raise argparse.ArgumentTypeError(f"invalid choice: {name!r} (choose from {choices})")
    return name


class _HelpWithFamilies(argparse.Action):
    """``glare generate -h``: the family list needs the generator imported, so only then."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from ..generate.families import FAMILIES

        parser.description += " Families: " + "; ".join(
            f"{f.name} ({f.parts[0]}-{f.parts[1]} parts): {f.description}" for f in FAMILIES.values())
        parser.print_help()
        parser.exit()


@command
def _add_generate(sub) -> None:
    p = sub.add_parser(
        "generate", add_help=False,
        help="generate assemblies with ground truth (STEP, meshes, true relations and sequence)",
        description=(
            "Generate COUNT assemblies of a family (or of all families, round robin) into folder DIR. Each gets "
            "DIR/<name>/<name>.step (one named solid per part), meshes/<part>.obj (world frame), relations.json "
            "(true relations, glare.relations/1) and truth.json (one feasible disassembly sequence, glare.truth/1); "
            "DIR/index.csv lists them. Every assembly is self-checked (no overlaps, no floating parts, the true "
            "sequence sweeps free) and the run is deterministic for a seed."
        ),
    )
    p.add_argument("-h", "--help", action=_HelpWithFamilies, help="show this help message and exit")
    p.add_argument("--family", default="all", type=_family, metavar="FAMILY",
                   help="family to generate (listed below), or all (default; 2-60 parts unless "
                        "--parts-min/--parts-max say otherwise)")
    p.add_argument("--count", type=int, default=10, help="number of assemblies (default 10)")
    p.add_argument("--seed", type=int, default=0, help="corpus seed (default 0)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR", help="folder to write into")
    p.add_argument("--parts-min", type=int, default=None, help="fewest parts per assembly")
    p.add_argument("--parts-max", type=int, default=None, help="most parts per assembly")
    p.add_argument("--tolerance-variants", action="store_true",
                   help="also write the 16 ISO 2768 f/m/c/v variants of every related pair into DIR/variants/")
    p.add_argument("--workers", type=int, default=1, help="processes to generate with (default 1)")
    p.set_defaults(func=_cmd_generate)


def _cmd_generate(args) -> int:
    from ..generate import generate_corpus

    from .progress import progress_bar

    rows = []
    variants = 0
    start = time.perf_counter()
    with progress_bar("generate") as progress:
        progress(0, args.count, "")
        for item in generate_corpus(args.output, args.family, args.count, args.seed, parts_min=args.parts_min,
                                    parts_max=args.parts_max, tolerance_variants=args.tolerance_variants,
                                    workers=args.workers):
            rows.append(item.row)
            variants += item.variants
            progress(len(rows), args.count, f"{item.row['name']} ({item.row['parts']} parts)")
    elapsed = time.perf_counter() - start
    console.print(_summary(rows, variants, elapsed))
    console.print(f"wrote {len(rows)} assemblies to {args.output} (index: {args.output / 'index.csv'})")
    return 0


def _summary(rows, variants: int, elapsed: float) -> Table:
    from rich.table import Table

    table = Table(title=f"{len(rows)} assemblies in {elapsed:.1f} s" + (f", {variants} tolerance variants" if variants else ""))
    for column in ("family", "assemblies", "parts min-max", "congruent", "concentric", "screwed", "interlocked"):
        table.add_column(column, justify="left" if column == "family" else "right")
    by_family: dict[str, list] = {}
    for row in rows:
        by_family.setdefault(row["family"], []).append(row)
    for family, items in sorted(by_family.items()):
        parts = [r["parts"] for r in items]
        total = Counter()
        for r in items:
            total.update({k: r[k] for k in ("congruent", "concentric", "screwed")})
        table.add_row(family, str(len(items)), f"{min(parts)}-{max(parts)}", str(total["congruent"]),
                      str(total["concentric"]), str(total["screwed"]),
                      str(sum(r["translational"] == "false" for r in items)))
    return table
