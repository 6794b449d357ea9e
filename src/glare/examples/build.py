"""Build the generated examples with build123d and write them to ``examples/data/``.

Run ``python -m glare.examples.build`` after changing a parameter here; it rewrites
``<name>.step`` (one named solid per part, written through XCAF so the names survive) and
``<name>.relations.json`` (the true relations in ``glare.relations/1``) for every generated
example. The files are committed, so loading an example needs neither build123d nor this
module; build123d comes with the ``dev`` extra (``pip install 'glare-planner[dev]'``).

Every generated assembly is exact: parts touch on coincident faces and never overlap.
Clearance holes have a real radial clearance; a screw's shank has the radius of its threaded
hole (threads are modelled at nominal size), so the two touch.

Truth conventions (those of :class:`glare.model.Relation`): a congruent relation's direction
is the contact normal pointing from ``parts[1]`` into ``parts[0]``, its origin the centroid of
the contact; concentric and screwed relations carry the common axis, oriented the way
``parts[0]`` leaves, and a point on it in the middle of the axial overlap. There is one
relation per pair of touching B-rep faces, so the two ledges of a T-slot are two relations.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from ..errors import MissingDependencyError

try:
    from build123d import Align, Box, Cylinder, Location, Plane, Polygon, Pos, RegularPolygon, extrude
except ImportError as exc:  # the dev extra: only who rebuilds the examples needs it
    raise MissingDependencyError("glare.examples.build needs build123d: pip install 'glare-planner[dev]'") from exc

from ..io.relations_json import write_relations
from ..io.step import write_step
from ..model.relation import Relation, RelationalModel, RelationType

__all__ = ["GENERATED", "REAL_TRUTH", "DATA", "build", "write_example", "pen_truth", "beam_truth", "main"]

DATA = Path(__file__).with_name("data")

_BOTTOM = (Align.CENTER, Align.CENTER, Align.MIN)
_CONG, _CONC, _SCREW = RelationType.CONGRUENT, RelationType.CONCENTRIC, RelationType.SCREWED
_UP = (0.0, 0.0, 1.0)


def _solid(shape):
    """The single OCP solid of a build123d object."""
    return shape.solid().wrapped


def _rel(kind, a, b, origin, direction, clearance=0.0) -> Relation:
    return Relation(type=kind, parts=(a, b), origin=origin, direction=direction, clearance=clearance)


def bolted_plate(screw_clearance: float = 0.2):
    """A plate on a base, held by four M5 hex-head screws in blind threaded holes.

    Base 80 x 60 x 20 (z 0..20) with threaded holes r 2.5, 12 deep; plate 80 x 60 x 8 (z 20..28)
    with clearance holes r ``2.5 + screw_clearance``; screws: hex head 3.5 high on the plate,
    shank r 2.5 reaching z = 12 (4 mm above the hole bottom). The four screws are instances of
    one shape: ``screw``, ``screw#2``, ``screw#3``, ``screw#4``.
    """
    holes = [(30.0, 20.0), (-30.0, 20.0), (-30.0, -20.0), (30.0, -20.0)]
    base = Box(80, 60, 20, align=_BOTTOM)
    plate = Pos(0, 0, 20) * Box(80, 60, 8, align=_BOTTOM)
    for x, y in holes:
        base -= Pos(x, y, 8) * Cylinder(2.5, 12, align=_BOTTOM)
        plate -= Pos(x, y, 20) * Cylinder(2.5 + screw_clearance, 8, align=_BOTTOM)
    head = extrude(RegularPolygon(radius=4.6, side_count=6), 3.5)
    screw = (head + Pos(0, 0, -16) * Cylinder(2.5, 16, align=_BOTTOM)).solid()
    parts = [("base", _solid(base)), ("plate", _solid(plate))]
    names = ["screw"] + [f"screw#{k}" for k in range(2, len(holes) + 1)]
    relations = [_rel(_CONG, "plate", "base", (0, 0, 20), _UP)]
    for name, (x, y) in zip(names, holes):
        parts.append(("screw", screw.moved(Location((x, y, 28))).wrapped))
        relations += [
            _rel(_CONG, name, "plate", (x, y, 28), _UP),
            _rel(_CONC, name, "plate", (x, y, 24), _UP, clearance=screw_clearance),
            _rel(_SCREW, name, "base", (x, y, 16), _UP),
        ]
    return parts, RelationalModel(tuple(relations), frozenset(names))


def shaft_bearings(shaft_clearance: float = 1.0):
    """A shaft in two bearings with a spacer between them, in a housing under a cap.

    Housing: cylinder R 30, z 0..45, bore R 16 from z 5, bottom hole r ``6 + shaft_clearance``.
    Bearings (two instances, ``bearing`` below and ``bearing#2`` above): rings r 6..16, 10 high,
    at z 5..15 and 35..45. Spacer: ring r 6..10, z 15..35. Cap: disc R 30, z 45..50, hole r
    ``6 + shaft_clearance``. Shaft r 6, z -10..60. The shaft is loose in the housing and the cap
    (no relation); it touches both bearings and the spacer.
    """
    hole = 6.0 + shaft_clearance
    housing = Cylinder(30, 45, align=_BOTTOM) - Pos(0, 0, 5) * Cylinder(16, 40, align=_BOTTOM)
    housing -= Cylinder(hole, 5, align=_BOTTOM)
    bearing = (Cylinder(16, 10, align=_BOTTOM) - Cylinder(6, 10, align=_BOTTOM)).solid()
    spacer = Pos(0, 0, 15) * (Cylinder(10, 20, align=_BOTTOM) - Cylinder(6, 20, align=_BOTTOM))
    cap = Pos(0, 0, 45) * (Cylinder(30, 5, align=_BOTTOM) - Cylinder(hole, 5, align=_BOTTOM))
    shaft = Pos(0, 0, -10) * Cylinder(6, 70, align=_BOTTOM)
    parts = [
        ("housing", _solid(housing)),
        ("bearing", bearing.moved(Location((0, 0, 5))).wrapped),
        ("spacer", _solid(spacer)),
        ("bearing", bearing.moved(Location((0, 0, 35))).wrapped),
        ("cap", _solid(cap)),
        ("shaft", _solid(shaft)),
    ]
    relations = [
        _rel(_CONG, "bearing", "housing", (0, 0, 5), _UP),
        _rel(_CONC, "bearing", "housing", (0, 0, 10), _UP),
        _rel(_CONG, "spacer", "bearing", (0, 0, 15), _UP),
        _rel(_CONG, "bearing#2", "spacer", (0, 0, 35), _UP),
        _rel(_CONC, "bearing#2", "housing", (0, 0, 40), _UP),
        _rel(_CONG, "cap", "housing", (0, 0, 45), _UP),
        _rel(_CONG, "cap", "bearing#2", (0, 0, 45), _UP),
        _rel(_CONC, "shaft", "bearing", (0, 0, 10), _UP),
        _rel(_CONC, "shaft", "spacer", (0, 0, 25), _UP),
        _rel(_CONC, "shaft", "bearing#2", (0, 0, 40), _UP),
    ]
    return parts, RelationalModel(tuple(relations))


def angled_slot(angle_deg: float = 30.0):
    """A T-shaped slider in a T-slot cut at `angle_deg` in the xy-plane of a block.

    Block 120 x 80 x 30 (corner at the origin). The slot starts at a closed end at (25, 20) and
    runs along u = (cos a, sin a, 0) out of the block. Its T section, across u: a floor at z 10,
    a wide part |v| <= 10 up to z 20 and a neck |v| <= 5 open through the top. The slider fills
    the first 30 mm of the slot exactly, against the closed end, and its neck stands 6 mm
    above the block. The only way out is +u.
    """
    a = math.radians(angle_deg)
    u = np.array([math.cos(a), math.sin(a), 0.0])
    v = np.array([-math.sin(a), math.cos(a), 0.0])
    end = np.array([25.0, 20.0, 0.0])

    def t_prism(neck_top: float, length: float):
        profile = [(-10, 10), (10, 10), (10, 20), (5, 20), (5, neck_top), (-5, neck_top), (-5, 20), (-10, 20)]
        plane = Plane(origin=tuple(end), x_dir=tuple(v), z_dir=tuple(u))
        return extrude(plane * Polygon(*profile, align=None), length)

    block = Box(120, 80, 30, align=(Align.MIN, Align.MIN, Align.MIN)) - t_prism(40, 160)
    slider = t_prism(36, 30)
    mid = end + 15 * u
    z = np.array([0.0, 0.0, 1.0])
    relations = [
        _rel(_CONG, "slider", "block", mid + 10 * z, z),
        _rel(_CONG, "slider", "block", mid - 7.5 * v + 20 * z, -z),
        _rel(_CONG, "slider", "block", mid + 7.5 * v + 20 * z, -z),
        _rel(_CONG, "slider", "block", mid - 10 * v + 15 * z, v),
        _rel(_CONG, "slider", "block", mid + 10 * v + 15 * z, -v),
        _rel(_CONG, "slider", "block", mid - 5 * v + 25 * z, v),
        _rel(_CONG, "slider", "block", mid + 5 * v + 25 * z, -v),
        # The end face's contact is the T section inside the block: 200 mm² centred at z 15 and
        # 100 mm² at z 25.
        _rel(_CONG, "slider", "block", end + (55.0 / 3.0) * z, u),
    ]
    return [("block", _solid(block)), ("slider", _solid(slider))], RelationalModel(tuple(relations))


def peg_in_hole(clearance: float = 0.2):
    """A pin r ``5 - clearance``, 30 long, on the bottom of a blind hole r 5, 20 deep, in a
    40 x 40 x 30 block (hole from z 10 to 30; the pin stands 10 mm proud)."""
    block = Box(40, 40, 30, align=_BOTTOM) - Pos(0, 0, 10) * Cylinder(5, 20, align=_BOTTOM)
    peg = Pos(0, 0, 10) * Cylinder(5 - clearance, 30, align=_BOTTOM)
    relations = [
        _rel(_CONG, "peg", "block", (0, 0, 10), _UP),
        _rel(_CONC, "peg", "block", (0, 0, 20), _UP, clearance=clearance),
    ]
    return [("block", _solid(block)), ("peg", _solid(peg))], RelationalModel(tuple(relations))


def stack():
    """Three centred boxes, 60, 40 and 20 mm square and 20 high, each on the one below."""
    bottom = Box(60, 60, 20, align=_BOTTOM)
    middle = Pos(0, 0, 20) * Box(40, 40, 20, align=_BOTTOM)
    top = Pos(0, 0, 40) * Box(20, 20, 20, align=_BOTTOM)
    relations = [
        _rel(_CONG, "middle", "bottom", (0, 0, 20), _UP),
        _rel(_CONG, "top", "middle", (0, 0, 40), _UP),
    ]
    parts = [("bottom", _solid(bottom)), ("middle", _solid(middle)), ("top", _solid(top))]
    return parts, RelationalModel(tuple(relations))


def interlocked():
    """Two linked rectangular chain links (4 x 4 mm bars): no translation separates them.

    ``link_a`` lies in the xy-plane (x 0..40, y -10..10), ``link_b`` in the xz-plane
    (x 32..72, z -10..10). Each has a bar through the other's opening, and the two bars touch
    on the plane x = 36 (a 4 x 4 mm contact). Linked loops cannot be separated by any rigid
    motion, so every direction is blocked.
    """
    corner = (Align.MIN, Align.CENTER, Align.CENTER)
    link_a = Box(40, 20, 4, align=corner) - Pos(4, 0, 0) * Box(32, 12, 4, align=corner)
    link_b = Pos(32, 0, 0) * (Box(40, 4, 20, align=corner) - Pos(4, 0, 0) * Box(32, 4, 12, align=corner))
    relations = [_rel(_CONG, "link_a", "link_b", (36, 0, 0), (1, 0, 0))]
    return [("link_a", _solid(link_a)), ("link_b", _solid(link_b))], RelationalModel(tuple(relations))


def pen_truth() -> RelationalModel:
    """True relations of FreeCAD-APLAN's pen, read off its B-rep (axis along x, mm).

    The head's shoulder sits on the body's end and its r 12 spigot is in the body's bore; its
    r 6 stub is in the cartridge's bore and the cartridge ends on the head; the ink is in the
    cartridge's bore; the button's r 12 spigot is in the body's bore, its shoulder on the body's
    end; the cap's r 15 bore holds the body. The cartridge (r 9) is 3 mm clear of the body's
    bore (r 12) and the ink 2.5 mm clear of the head: no relation. The CAD places the pen's
    faces at x = k + 0.68455 mm and its axes within 1e-3 mm of the x axis.
    """
    x = (1.0, 0.0, 0.0)
    nx = (-1.0, 0.0, 0.0)
    relations = [
        _rel(_CONG, "body_001", "head_001", (16.68455, 0, 0), x),
        _rel(_CONC, "head_001", "body_001", (19.18455, 0, 0), nx),
        _rel(_CONG, "cartridge_001", "head_001", (21.68455, 0, 0), x),
        _rel(_CONC, "head_001", "cartridge_001", (24.18455, 0, 0), nx),
        _rel(_CONC, "ink_001", "cartridge_001", (69.18455, 0, 0), x),
        _rel(_CONC, "button_001", "body_001", (184.68455, 0, 0), x),
        _rel(_CONG, "button_001", "body_001", (186.68455, 0, 0), x),
        _rel(_CONC, "cap_001", "body_001", (31.68455, 0, 0), nx),
    ]
    return RelationalModel(tuple(relations))


#: ASAP beam contacts: (a, b, centroid of the contact, normal from b into a). Measured by
#: sampling each part's surface and keeping the samples within 2 µm of the other part.
#: Posts 2 and 3 stand on beam 6 with square tenons in its mortises; beams 0 and 1 sit on the
#: posts' shoulders with the posts' upper tenons in their mortises.
_BEAM_CONTACTS = [
    ("0", "2", (12.536, 3.804, 6.968), (1, 0, 0)),
    ("0", "2", (12.246, 4.296, 6.969), (0, 1, 0)),
    ("0", "2", (12.232, 3.813, 6.35), (0, 0, 1)),
    ("0", "2", (12.252, 3.334, 6.958), (0, -1, 0)),
    ("0", "2", (11.955, 3.828, 6.971), (-1, 0, 0)),
    ("1", "3", (21.426, 3.801, 6.969), (1, 0, 0)),
    ("1", "3", (21.136, 4.296, 6.976), (0, 1, 0)),
    ("1", "3", (21.144, 3.801, 6.35), (0, 0, 1)),
    ("1", "3", (21.14, 3.334, 6.96), (0, -1, 0)),
    ("1", "3", (20.845, 3.817, 6.974), (-1, 0, 0)),
    ("2", "6", (11.955, 3.815, 0.639), (1, 0, 0)),
    ("2", "6", (12.247, 3.335, 0.639), (0, 1, 0)),
    ("2", "6", (12.233, 3.808, 1.27), (0, 0, 1)),
    ("2", "6", (12.244, 4.297, 0.66), (0, -1, 0)),
    ("2", "6", (12.535, 3.812, 0.652), (-1, 0, 0)),
    ("3", "6", (20.845, 3.814, 0.643), (1, 0, 0)),
    ("3", "6", (21.128, 3.334, 0.65), (0, 1, 0)),
    ("3", "6", (21.137, 3.807, 1.27), (0, 0, 1)),
    ("3", "6", (21.132, 4.297, 0.672), (0, -1, 0)),
    ("3", "6", (21.426, 3.813, 0.657), (-1, 0, 0)),
]


def beam_truth() -> RelationalModel:
    """True relations of ASAP's beam: 20 planar contacts (a shoulder and four tenon walls for
    each of the four post-beam joints)."""
    return RelationalModel(tuple(_rel(_CONG, a, b, o, d) for a, b, o, d in _BEAM_CONTACTS))


#: Real examples whose truth is recorded here: name -> function returning it.
REAL_TRUTH = {"pen": pen_truth, "beam": beam_truth}

#: Generated examples: name -> builder returning ``(parts, truth)``.
GENERATED = {
    "bolted_plate": bolted_plate,
    "shaft_bearings": shaft_bearings,
    "angled_slot": angled_slot,
    "peg_in_hole": peg_in_hole,
    "stack": stack,
    "interlocked": interlocked,
}


def build(name: str, **params):
    """``(parts, truth)`` of generated example `name`, with builder parameters `params`.

    ``parts`` is a list of ``(part name, OCP shape)``; ``truth`` a
    :class:`~glare.model.RelationalModel`.
    """
    return GENERATED[name](**params)


def write_example(name: str, folder: Path = DATA) -> tuple[Path, Path]:
    """Write ``<name>.step`` and ``<name>.relations.json`` into `folder`."""
    parts, truth = build(name)
    step = write_step(parts, folder / f"{name}.step", name=name)
    relations = write_relations(truth, folder / f"{name}.relations.json")
    return step, relations


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Rebuild the generated example STEP files and their true relations.")
    parser.add_argument(
        "names", nargs="*", default=[*GENERATED, *REAL_TRUTH],
        help="examples to build (default: all; pen and beam get only their truth file)",
    )
    parser.add_argument("-o", "--output", type=Path, default=DATA, help="folder to write (default: the package's data)")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.names) - set(GENERATED) - set(REAL_TRUTH))
    if unknown:
        parser.error(f"unknown examples {unknown}; choose from {', '.join([*GENERATED, *REAL_TRUTH])}")
    for name in args.names:
        if name in REAL_TRUTH:
            print(write_relations(REAL_TRUTH[name](), args.output / f"{name}.relations.json"))
            continue
        step, _ = write_example(name, args.output)
        print(f"{step}  {step.stat().st_size / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
