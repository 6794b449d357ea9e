"""``glare info``, ``glare examples``, ``glare export`` and ``glare demo``."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from . import command, console

if TYPE_CHECKING:
    from rich.table import Table

    from ..model.assembly import Assembly

__all__ = ["info_table"]

_SHORT = {"plane": "plane", "cylinder": "cyl", "cone": "cone", "sphere": "sph", "torus": "tor", "bspline": "bsp", "other": "other"}


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def info_table(assembly: Assembly) -> Table:
    """A rich table with one row per part and a totals row."""
    from rich.table import Table

    from ..io.summary import part_summaries

    rows = part_summaries(assembly)
    table = Table(title=f"{assembly.name}: {len(rows)} parts ({assembly.units})", title_justify="left")
    table.add_column("part", no_wrap=True, min_width=min(max(len(r.name) for r in rows), 40))
    table.add_column("tris", justify="right")
    table.add_column("faces by type")
    table.add_column("bbox size", justify="right")
    table.add_column("volume", justify="right")
    table.add_column("closed")
    for r in rows:
        faces = " ".join(f"{n} {_SHORT[t]}" for t, n in r.faces_by_type.items()) or "-"
        table.add_row(
            r.name,
            str(r.triangles),
            faces,
            "x".join(_fmt(x) for x in r.size),
            f"{r.volume:.6g}" if r.watertight else f"({r.volume:.6g})",
            "yes" if r.watertight else "[yellow]no[/]",
        )
    closed = sum(r.watertight for r in rows)
    table.add_section()
    table.add_row(
        "total", str(sum(r.triangles for r in rows)), f"{sum(sum(r.faces_by_type.values()) for r in rows)} faces",
        "x".join(_fmt(x) for x in assembly.bounds[1] - assembly.bounds[0]), "", f"{closed}/{len(rows)}",
    )
    table.caption = "bbox size: x, y, z extent; (volume): the mesh is open, so the volume is unreliable"
    return table


def _export(assembly: Assembly, out: Path, fmt: str, source: Path | None = None) -> list[Path]:
    """Write `assembly` as ``step`` (a copy of its STEP source), ``glb`` or ``obj`` (a folder)."""
    from ..errors import UnsupportedFormatError
    from ..io.loader import export_glb
    from ..io.meshes import write_mesh_folder

    if fmt == "glb":
        return [export_glb(assembly, out / f"{assembly.name}.glb")]
    if fmt == "obj":
        return write_mesh_folder(assembly, out / assembly.name, ".obj")
    if source is None or source.suffix.lower() not in (".step", ".stp"):
        raise UnsupportedFormatError(
            f"{assembly.name} was not read from STEP, so it cannot be written as STEP; use --format glb or obj"
        )
    out.mkdir(parents=True, exist_ok=True)
    return [Path(shutil.copy(source, out / f"{assembly.name}.step"))]


@command
def _add_info(sub) -> None:
    p = sub.add_parser("info", help="load an assembly and print a table of its parts",
                       description="Load a STEP file, a folder of per-part STEP files or meshes, an ASAP folder, a "
                                   "Fusion 360 Gallery assembly folder or a GLB/GLTF/OBJ scene and "
                                   "print per part: triangles, B-rep faces by type, bounding box, volume and "
                                   "whether its mesh is closed. Volumes in parentheses are of open meshes. "
                                   "Under the table: what loading got past (parser warnings, skipped "
                                   "shapes, unit conversion).")
    p.add_argument("path", type=Path, help="STEP file, mesh file, or folder (per-part STEP files or meshes, ASAP, "
                                           "Fusion 360 Gallery assembly.json)")
    p.add_argument("--deflection", type=float, default=0.002,
                   help="STEP tessellation deflection as a fraction of each part's bounding-box diagonal (default 0.002)")
    p.set_defaults(func=_cmd_info)


def _cmd_info(args) -> int:
    from ..geometry.overlap import DEEP_SHARE, deep_overlaps
    from ..io.loader import load_assembly
    from ..io.summary import SHOWN_WARNINGS, warning_lines

    assembly = load_assembly(args.path, deflection=args.deflection)
    console.print(info_table(assembly))
    for line in warning_lines(assembly):
        console.print(line, style="yellow", highlight=False, markup=False)
    deep = deep_overlaps(assembly)
    if deep:
        console.print(f"{len(deep)} pair(s) overlap at rest by more than {DEEP_SHARE:.0%} of the smaller part:",
                      style="yellow", highlight=False, markup=False)
        for overlap in deep[:SHOWN_WARNINGS]:
            console.print(f"  {overlap.message(assembly.units)}", style="yellow", highlight=False, markup=False)
        if len(deep) > SHOWN_WARNINGS:
            console.print(f"  ... and {len(deep) - SHOWN_WARNINGS} more", style="yellow", markup=False)
    return 0


@command
def _add_examples(sub) -> None:
    p = sub.add_parser("examples", help="list the built-in examples, or export one",
                       description="Without NAME, list the built-in examples. With NAME, write it to DIR "
                                   "in the chosen format, with its true relations as NAME.relations.json.")
    p.add_argument("name", nargs="?", help="example to export")
    p.add_argument("-o", "--output", type=Path, default=Path("."), help="folder to write into (default: .)")
    p.add_argument("-f", "--format", choices=("step", "glb", "obj"), default="step",
                   help="step: the example's STEP file (ASAP's beam: its folder); glb: one file; obj: a folder "
                        "with one OBJ per part (default: step)")
    p.set_defaults(func=_cmd_examples)


def _cmd_examples(args) -> int:
    from rich.table import Table

    from .. import examples
    from ..io.relations_json import write_relations

    if args.name is None:
        table = Table(title="built-in examples", title_justify="left")
        table.add_column("name")
        table.add_column("description")
        for name in examples.names():
            table.add_row(name, examples.describe(name))
        console.print(table)
        console.print("export one with: glare examples NAME -o DIR [-f step|glb|obj]")
        return 0
    assembly = examples.load(args.name)
    source = examples.path(args.name)
    if args.format == "step" and source.is_dir():
        written = [Path(shutil.copytree(source, args.output / args.name, dirs_exist_ok=True))]
    else:
        written = _export(assembly, args.output, args.format, source)
    written.append(write_relations(examples.truth(args.name), args.output / f"{args.name}.relations.json"))
    for path in written:
        console.print(f"wrote {path}")
    return 0


@command
def _add_export(sub) -> None:
    p = sub.add_parser("export", help="write an assembly as GLB (one node per part) or a folder of OBJ",
                       description="Load PATH and write it to OUT: a .glb file with one named node per "
                                   "part, or, when OUT has no suffix, a folder with one OBJ per part. Both are "
                                   "in the world frame, so `glare info OUT` lists the same parts.")
    p.add_argument("path", type=Path, help="assembly to read (STEP, mesh folder, ASAP folder, GLB/GLTF/OBJ)")
    p.add_argument("out", type=Path, help="output .glb file or folder")
    p.set_defaults(func=_cmd_export)


def _cmd_export(args) -> int:
    from ..errors import UnsupportedFormatError
    from ..io.loader import export_glb, load_assembly
    from ..io.meshes import write_mesh_folder

    assembly = load_assembly(args.path)
    suffix = args.out.suffix.lower()
    if suffix == ".glb":
        written = [export_glb(assembly, args.out)]
    elif suffix == "":
        written = write_mesh_folder(assembly, args.out, ".obj")
    else:
        raise UnsupportedFormatError(f"cannot export to {args.out}: use a .glb file or a folder name without suffix")
    console.print(f"wrote {len(assembly)} parts to {written[0] if len(written) == 1 else args.out}")
    return 0


@command
def _add_demo(sub) -> None:
    p = sub.add_parser("demo", help="run the whole pipeline on a built-in example",
                       description="Load a built-in example, extract its relations, plan and validate its "
                                   "disassembly, optimise the robot time, and write the relations, the plan "
                                   "and an HTML report with pictures to OUT.")
    p.add_argument("name", nargs="?", default="bolted_plate", help="example name (default: bolted_plate; see `glare examples`)")
    p.add_argument("-o", "--output", type=Path, default=Path("out/demo"), help="folder to write (default: out/demo)")
    p.set_defaults(func=_cmd_demo)


def _cmd_demo(args) -> int:
    from .. import examples
    from ..io.loader import export_glb
    from ..io.plan_json import write_plan
    from ..io.relations_json import write_relations
    from ..pipeline import RunOptions, run
    from .plan import print_steps, stability_line
    from .progress import progress_bar

    assembly = examples.load(args.name)
    console.print(info_table(assembly))
    out = args.output
    with progress_bar("demo") as progress:
        result = run(assembly, RunOptions(optimize=True), report=out / "report", progress=progress)
    relations, plan = result.relations, result.final
    counts = ", ".join(f"{n} {t}" for t, n in relations.counts().items())
    console.print(f"relations: {counts}; threaded: {', '.join(sorted(relations.threaded)) or 'none'}")
    print_steps(plan)
    console.print(f"robot time {plan.cost.total_s:.1f} s ({plan.cost.method}"
                  f"{', proven optimal' if plan.cost.optimal else ''}); "
                  f"validator: {'[green]valid[/]' if result.valid else '[red]INVALID[/]'}")
    console.print(stability_line(plan), highlight=False)
    written = [write_relations(relations, out / f"{args.name}.relations.json"),
               write_plan(plan, out / f"{args.name}.plan.json"),
               export_glb(assembly, out / f"{args.name}.glb"), result.report_index]
    for path in written:
        console.print(f"wrote {path}", highlight=False)
    return 0 if result.success else 3
