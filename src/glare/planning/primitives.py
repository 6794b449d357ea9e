"""Manipulation primitives of a removal: twist, pull, move, put (the paper's section on primitives).

A screwed part leaving along its thread axis gets ``twist`` (axis, the ISO 261 coarse pitch for
its diameter, turns = engaged length / pitch), then ``pull``; any other constrained part (lin,
fits, rot, fix) gets ``pull``; free and agpp parts ``move``. All end with ``put``. Tool:
``screwdriver`` for a twist, else ``gripper``.
"""

from __future__ import annotations

import numpy as np

from ..model.assembly import Assembly
from ..model.plan import Primitive, PrimitiveType, SDof
from ..model.relation import Relation
from ..tolerances import mm_per_unit

__all__ = ["ISO_COARSE_PITCH", "iso_coarse_pitch", "unscrew", "removal_primitives"]

#: ISO 261 coarse thread pitch (mm) by nominal diameter (mm).
ISO_COARSE_PITCH = (
    (1.0, 0.25), (1.2, 0.25), (1.6, 0.35), (2.0, 0.4), (2.5, 0.45), (3.0, 0.5), (3.5, 0.6), (4.0, 0.7),
    (5.0, 0.8), (6.0, 1.0), (8.0, 1.25), (10.0, 1.5), (12.0, 1.75), (14.0, 2.0), (16.0, 2.0), (20.0, 2.5),
    (24.0, 3.0), (30.0, 3.5), (36.0, 4.0), (42.0, 4.5), (48.0, 5.0), (56.0, 5.5), (64.0, 6.0),
)


def iso_coarse_pitch(diameter_mm: float) -> float:
    """Coarse pitch (mm) of the ISO metric thread nearest to `diameter_mm`.

    >>> iso_coarse_pitch(5.0), iso_coarse_pitch(7.9)
    (0.8, 1.25)
    """
    sizes = np.array([s for s, _ in ISO_COARSE_PITCH])
    return ISO_COARSE_PITCH[int(np.argmin(np.abs(sizes - diameter_mm)))][1]


def unscrew(assembly: Assembly, part: str, relation: Relation) -> tuple[np.ndarray, float, float]:
    """Axis (3,), pitch (units) and turns to unscrew `part` from the other part of `relation`.

    The turns are the engaged length (the relation's axial interval, else where the two parts
    overlap along the axis) over the ISO 261 coarse pitch of the thread's diameter (the
    relation's radius, else how far the part reaches from the axis where it is engaged).
    """
    axis = relation.direction_for(part)
    mine = assembly.part(part).vertices
    theirs = assembly.part(relation.other(part)).vertices
    along_mine = (mine - relation.origin) @ axis
    along_theirs = (theirs - relation.origin) @ axis
    lo = max(along_mine.min(), along_theirs.min())
    hi = min(along_mine.max(), along_theirs.max())
    region = relation.region
    if region is not None and region.interval is not None:
        engaged = abs(region.interval[1] - region.interval[0])
    else:
        engaged = max(hi - lo, 0.0)
    if region is not None and np.isfinite(region.radius):
        radius = region.radius
    else:
        # The thread's radius: how far the part reaches from the axis where it is engaged.
        inside = (along_mine >= lo) & (along_mine <= hi)
        pts = mine[inside] if inside.any() else mine
        radial = np.linalg.norm(np.cross(pts - relation.origin, axis), axis=1)
        radius = float(np.percentile(radial, 95))
    mm = mm_per_unit(assembly.units)
    pitch = iso_coarse_pitch(2.0 * radius * mm) / mm
    return axis, pitch, float(engaged / pitch) if pitch > 0 else 0.0


def removal_primitives(assembly: Assembly, part: str, sdof: SDof, direction: np.ndarray, distance: float,
                       screw: Relation | None = None) -> tuple[tuple[Primitive, ...], str]:
    """The primitives that take `part` out along the unit `direction` by `distance` (units),
    and the tool: a twist first when `screw` (a screwed relation along `direction`) holds it.

    Examples
    --------
    >>> from glare import examples
    >>> prims, tool = removal_primitives(examples.load("stack"), "top", SDof.FREE, np.array([0, 0, 1.0]), 5.0)
    >>> [p.type.value for p in prims], tool
    (['move', 'put'], 'gripper')
    """
    primitives = []
    tool = "gripper"
    if screw is not None:
        axis, pitch, turns = unscrew(assembly, part, screw)
        primitives.append(Primitive(PrimitiveType.TWIST, axis=axis, turns=turns, pitch=pitch))
        tool = "screwdriver"
    kind = PrimitiveType.MOVE if sdof in (SDof.FREE, SDof.AGPP) and screw is None else PrimitiveType.PULL
    primitives.append(Primitive(kind, direction=direction, distance=distance))
    primitives.append(Primitive(PrimitiveType.PUT))
    return tuple(primitives), tool
