"""Hex-head bolts, hex nuts and plain washers at ISO sizes, and the joint that uses them.

Threads are not modelled: a bolt is a cylinder at its nominal diameter and a nut's or a
tapped hole's bore has the same diameter (zero radial gap), which is how most CAD
libraries draw them. Clearance holes follow ISO 273 (medium series), washer bores ISO
7089, so their radial gap is 5-13 % of the bolt radius and a relation extractor can tell
a clearance fit from a thread.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .builder import Builder
from .csg import Cylinder, Difference, Prism, Shape, Union, rigid, rotation_to

__all__ = ["FastenerSize", "SIZES", "size", "hexagon", "bolt", "nut", "washer", "Joint", "fasten"]


@dataclass(frozen=True)
class FastenerSize:
    """ISO dimensions (mm) of one metric size."""

    d: float           # nominal diameter
    s: float           # across flats of head and nut (ISO 4017 / 4032)
    k: float           # head height
    m: float           # nut height
    washer_d1: float   # washer bore (ISO 7089)
    washer_d2: float   # washer outer diameter
    washer_h: float    # washer thickness
    hole: float        # clearance hole, ISO 273 medium


SIZES = {
    3: FastenerSize(3, 5.5, 2.0, 2.4, 3.2, 7.0, 0.5, 3.4),
    4: FastenerSize(4, 7.0, 2.8, 3.2, 4.3, 9.0, 0.8, 4.5),
    5: FastenerSize(5, 8.0, 3.5, 4.7, 5.3, 10.0, 1.0, 5.5),
    6: FastenerSize(6, 10.0, 4.0, 5.2, 6.4, 12.0, 1.6, 6.6),
    8: FastenerSize(8, 13.0, 5.3, 6.8, 8.4, 16.0, 1.6, 9.0),
    10: FastenerSize(10, 16.0, 6.4, 8.4, 10.5, 20.0, 2.0, 11.0),
    12: FastenerSize(12, 18.0, 7.5, 10.8, 13.0, 24.0, 2.5, 13.5),
}


def size(d: int) -> FastenerSize:
    return SIZES[int(d)]


def hexagon(across_flats: float, angle: float = 0.0) -> tuple:
    """Counter-clockwise hexagon outline (6, 2) with the given width across flats (mm)."""
    r = across_flats / np.sqrt(3.0)
    a = angle + np.arange(6) * np.pi / 3
    return tuple((float(x), float(y)) for x, y in zip(r * np.cos(a), r * np.sin(a)))


def _frame(point, axis) -> np.ndarray:
    return rigid(rotation_to(axis), point)


def bolt(sz: FastenerSize, length: float, point, axis, angle: float = 0.0) -> Shape:
    """Hex bolt whose head underside is centred at `point`; the head is on the `axis` side."""
    shape = Union((Prism(hexagon(sz.s, angle), sz.k), Cylinder(sz.d / 2, length, (0.0, 0.0, -length))))
    return shape.moved(_frame(point, axis))


def nut(sz: FastenerSize, point, axis, angle: float = 0.0) -> Shape:
    """Hex nut with one face centred at `point`, extending along -`axis`; bore = nominal diameter."""
    shape = Difference(Prism(hexagon(sz.s, angle), sz.m, -sz.m), (Cylinder(sz.d / 2, sz.m + 2, (0, 0, -sz.m - 1)),))
    return shape.moved(_frame(point, axis))


def washer(sz: FastenerSize, point, axis) -> Shape:
    """Plain washer with one face centred at `point`, extending along +`axis`."""
    shape = Difference(Cylinder(sz.washer_d2 / 2, sz.washer_h),
                       (Cylinder(sz.washer_d1 / 2, sz.washer_h + 2, (0, 0, -1)),))
    return shape.moved(_frame(point, axis))


@dataclass(frozen=True)
class Joint:
    """Names of the parts one :func:`fasten` call added, in removal order, with directions."""

    removals: tuple  # of (name, direction (3,), twist)

    @property
    def names(self) -> list[str]:
        return [n for n, _, _ in self.removals]


def fasten(b: Builder, tag: str, point, axis, layers, *, d: int, tapped: float | None = None,
           washers: tuple[bool, bool] = (True, True), protrusion: float = 2.0) -> Joint:
    """Join a stack of parts with a hex bolt (and nut) along one axis.

    Parameters
    ----------
    b : Builder
    tag : str
        Suffix of the new part names (``bolt_<tag>``, ``nut_<tag>``, ``washer_<tag>a``...).
    point : (3,) float
        Where the axis leaves the top face of the stack (design frame, mm).
    axis : (3,) float
        Unit, pointing out of the stack on the head side.
    layers : list of (str, float)
        The parts the bolt passes, top to bottom, with their thickness along the axis.
        Each gets an ISO 273 clearance hole; with `tapped`, the last one gets a blind
        tapped hole instead and no nut is added.
    d : int
        Nominal diameter (a key of :data:`SIZES`).
    tapped : float, optional
        Thread engagement (mm) in the last layer.
    washers : (bool, bool)
        Washer under the head, washer under the nut.
    protrusion : float
        Length of bolt beyond the nut (mm).

    Returns
    -------
    Joint
        The removals to append to the true sequence, nut side first.
    """
    sz = size(d)
    point = np.asarray(point, dtype=np.float64)
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    r = sz.d / 2
    rng = b.rng
    angle = float(rng.uniform(0, np.pi / 3))
    clear_layers = layers[:-1] if tapped is not None else layers
    through = sum(t for _, t in clear_layers)
    top_washer = f"washer_{tag}a" if washers[0] else None
    head_at = point + axis * (sz.washer_h if top_washer else 0.0)
    if tapped is not None:
        length = (head_at - point) @ axis + through + tapped
    else:
        length = (head_at - point) @ axis + through + (sz.washer_h if washers[1] else 0.0) + sz.m + protrusion
    name = b.add(f"bolt_{tag}", bolt(sz, float(length), head_at, axis, angle), threaded=True)
    removals = []
    if top_washer:
        b.add(top_washer, washer(sz, point, axis))
        b.congruent(top_washer, layers[0][0], point, axis)
        b.congruent(name, top_washer, head_at, axis)
        b.axial(name, top_washer, point, axis, r, clearance=(sz.washer_d1 - sz.d) / 2)
    else:
        b.congruent(name, layers[0][0], point, axis)
    depth = 0.0
    for part, thickness in clear_layers:
        top = point - axis * depth
        b.cut(part, Cylinder(sz.hole / 2, thickness + 2.0, (0, 0, -thickness - 1.0)).moved(_frame(top, axis)))
        b.axial(name, part, top - axis * thickness / 2, axis, r, clearance=(sz.hole - sz.d) / 2)
        depth += thickness
    bottom = point - axis * depth
    if tapped is not None:
        part = layers[-1][0]
        # 3 mm deeper than the bolt reaches, so the tip does not touch the hole's bottom.
        hole_depth = tapped + 3.0
        b.cut(part, Cylinder(r, hole_depth + 1.0, (0, 0, -hole_depth)).moved(_frame(bottom, axis)))
        b.axial(name, part, bottom - axis * tapped / 2, axis, r, screwed=True)
        removals.append((name, axis, True))
    else:
        below = clear_layers[-1][0]
        if washers[1]:
            lower = b.add(f"washer_{tag}b", washer(sz, bottom, -axis))
            b.congruent(lower, below, bottom, -axis)
            b.axial(name, lower, bottom - axis * sz.washer_h / 2, axis, r, clearance=(sz.washer_d1 - sz.d) / 2)
            below, bottom = lower, bottom - axis * sz.washer_h
        nut_name = b.add(f"nut_{tag}", nut(sz, bottom, axis, float(rng.uniform(0, np.pi / 3))), threaded=True)
        b.congruent(nut_name, below, bottom, -axis)
        b.axial(name, nut_name, bottom - axis * sz.m / 2, axis, r, screwed=True)
        removals.append((nut_name, -axis, True))
        if washers[1]:
            removals.append((f"washer_{tag}b", -axis, False))
        removals.append((name, axis, False))
    if top_washer:
        removals.append((top_washer, axis, False))
    return Joint(tuple(removals))
