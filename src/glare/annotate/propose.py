"""Propose a relation from one picked face on each of two parts.

The annotator calls this when a person picks a face on part a and a face on part b:
two planes with opposite normals that lie on each other become ``congruent`` with their
overlap as the region; two coaxial cylinders (or cones) become ``concentric``, or
``screwed`` when either part is marked threaded or a face is a modelled thread *and* the
hole grips the shaft (a threaded screw in a clearance bore is concentric: it slides out
once unscrewed from the nut beyond). The same conditions the paper uses for its geometric
analysis (section 3.2: parallelism, coincidence and overlap for planes; concentricity and
overlap for cylinders), with the ISO 2768 deviation of the smaller part as the coincidence
tolerance, and the same grip rule as the geometric extraction
(:data:`glare.relations.brep.THREAD_GAP_RATIO`).

:func:`clash` tells when a relation repeats or contradicts another on the same faces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..errors import InputError
from ..model.assembly import Face, Part, SurfaceType
from ..model.relation import Region, Relation, RelationSource, RelationType
from ..relations.brep import THREAD_GAP_RATIO
from ..tolerances import TOLERANCES, Tolerances

__all__ = ["Proposal", "clash", "propose_relation"]

_AXIAL = (SurfaceType.CYLINDER, SurfaceType.CONE)


@dataclass(frozen=True, slots=True)
class Proposal:
    """A proposed relation and what the person should know about it.

    Attributes
    ----------
    relation : Relation
        ``source=user``, confidence 1 (a person picked the faces).
    notes : tuple of str
        Measurements worth a look (gap between the planes, radial clearance).
    """

    relation: Relation
    notes: tuple[str, ...] = ()


def _face(part: Part, index: int) -> tuple[Face, np.ndarray]:
    """The face record and its (k,) triangle indices; InputError when the part has no such face."""
    index = int(index)
    if index < 0:
        raise InputError(
            f"part {part.name!r} has no face data at the picked point (a mesh without B-rep faces "
            "or patches); pick on a part read from STEP, or add the relation in the JSON file"
        )
    face = part.face(index)
    triangles = np.flatnonzero(part.face_ids == index)
    if len(triangles) == 0:
        raise InputError(f"part {part.name!r}: face {index} has no triangles; the mesh and faces disagree")
    return face, triangles


def _plane_basis(normal: np.ndarray) -> np.ndarray:
    """(2, 3) float: two unit vectors spanning the plane orthogonal to `normal`."""
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.array([u, np.cross(normal, u)])


def _footprint(part: Part, triangles: np.ndarray, origin: np.ndarray, basis: np.ndarray, grow: float):
    """Union of the face's triangles projected to the plane (a shapely geometry in plane coordinates)."""
    corners = part.vertices[part.triangles[triangles]] - origin  # (k, 3, 3)
    flat = corners @ basis.T  # (k, 3, 2)
    polygons = shapely.polygons(flat)
    # Grow by the tolerance so the seams between triangles and slightly imprecise CAD still merge.
    return shapely.union_all(shapely.buffer(polygons, grow, join_style="mitre"))


def _congruent(part_a, fa, tri_a, part_b, fb, tri_b, tol: float, tolerances: Tolerances, units: str) -> Proposal:
    n_a, n_b = fa.direction, fb.direction
    cos_limit = np.cos(np.radians(tolerances.angle_deg))
    if float(n_a @ n_b) > -cos_limit:
        between = np.degrees(np.arccos(np.clip(n_a @ n_b, -1.0, 1.0)))
        facing = "point the same way" if between < tolerances.angle_deg else f"are {between:.1f}° apart"
        raise InputError(
            f"the two planar faces do not face each other: their outward normals {facing}, and touching faces "
            f"point opposite ways (180°, within {tolerances.angle_deg}°); pick the two faces that touch"
        )
    # Contact normal from b into a: b's outward normal, averaged with a's inward one.
    normal = n_b - n_a
    normal /= np.linalg.norm(normal)
    gap = float((fa.origin - fb.origin) @ normal)
    if abs(gap) > tol:
        raise InputError(
            f"the planar faces are parallel but {abs(gap):.3g} {units} apart (tolerance {tol:.3g}); "
            "pick faces that lie on each other"
        )
    origin_plane = (fa.origin + fb.origin) / 2.0
    basis = _plane_basis(normal)
    overlap = _footprint(part_a, tri_a, origin_plane, basis, tol).intersection(
        _footprint(part_b, tri_b, origin_plane, basis, tol)
    ).buffer(-tol, join_style="mitre")  # undo the growth, so the area is the true overlap
    if overlap.is_empty or overlap.area <= tol * tol:
        raise InputError("the planar faces lie in one plane but do not overlap; pick faces that touch")
    largest = max(getattr(overlap, "geoms", [overlap]), key=lambda g: g.area)
    # (k, 2) without the closing point; simplify drops the repeated corners the buffering leaves.
    ring = np.asarray(largest.simplify(tol * 0.1).exterior.coords)[:-1]
    polygon = origin_plane + ring @ basis
    centre = np.asarray(overlap.centroid.coords[0])
    relation = Relation(
        type=RelationType.CONGRUENT,
        parts=(part_a.name, part_b.name),
        origin=origin_plane + centre @ basis,
        direction=normal,
        faces=((fa.index,), (fb.index,)),
        region=Region(polygon=polygon, area=float(overlap.area)),
        clearance=gap,
        confidence=1.0,
        source=RelationSource.USER,
    )
    return Proposal(relation, (f"overlap {overlap.area:.4g} {units}²", f"gap {gap:.3g} {units}"))


def _axial(part_a, fa, tri_a, part_b, fb, tri_b, tol, tolerances: Tolerances, threaded, units: str) -> Proposal:
    axis = fa.direction
    cos_limit = np.cos(np.radians(tolerances.angle_deg))
    if abs(float(axis @ fb.direction)) < cos_limit:
        angle = np.degrees(np.arccos(np.clip(abs(axis @ fb.direction), -1.0, 1.0)))
        raise InputError(f"the two axes are {angle:.1f}° apart (at most {tolerances.angle_deg}°); pick coaxial faces")
    offset = fb.origin - fa.origin
    off_axis = float(np.linalg.norm(offset - (offset @ axis) * axis))
    if off_axis > tol:
        raise InputError(
            f"the axes are parallel but {off_axis:.3g} {units} apart (tolerance {tol:.3g}); pick coaxial faces"
        )
    along_a = (part_a.vertices[np.unique(part_a.triangles[tri_a])] - fa.origin) @ axis
    along_b = (part_b.vertices[np.unique(part_b.triangles[tri_b])] - fa.origin) @ axis
    lo, hi = max(along_a.min(), along_b.min()), min(along_a.max(), along_b.max())
    if hi < lo - tol:
        raise InputError(f"the faces are coaxial but {lo - hi:.3g} {units} apart along the axis; they do not overlap")
    # a leaves its partner towards the side where more of a sticks out of the overlap.
    whole_a = (part_a.vertices - fa.origin) @ axis
    if whole_a.max() - hi < lo - whole_a.min():
        axis = -axis
        lo, hi = -hi, -lo
    centre = (lo + hi) / 2.0
    origin = fa.origin + centre * axis
    radii = [r for r in (fa.radius, fb.radius) if np.isfinite(r)]
    radius = min(radii) if radii else float("nan")
    clearance = abs(radii[0] - radii[1]) if len(radii) == 2 else 0.0
    thread = part_a.name in threaded or part_b.name in threaded or fa.helical or fb.helical
    grip = THREAD_GAP_RATIO * radius if np.isfinite(radius) else float("inf")
    gap = _radial_gap(fa, fb)
    # A thread holds only where the hole is as tight as the thread: a clearance bore (ISO 273
    # leaves at least ~5 % of the radius) lets the screw slide once its nut is off.
    is_screwed = thread and gap <= grip
    relation = Relation(
        type=RelationType.SCREWED if is_screwed else RelationType.CONCENTRIC,
        parts=(part_a.name, part_b.name),
        origin=origin,
        direction=axis,
        faces=((fa.index,), (fb.index,)),
        region=Region(
            area=float(2 * np.pi * radius * max(hi - lo, 0.0)) if np.isfinite(radius) else 0.0,
            interval=(lo - centre, hi - centre),
            radius=radius,
        ),
        clearance=clearance,
        confidence=1.0,
        source=RelationSource.USER,
    )
    notes = [f"axial overlap {max(hi - lo, 0.0):.4g} {units}", f"radial clearance {clearance:.3g} {units}"]
    shaft = 2.0 * radius if np.isfinite(radius) else 0.0
    if clearance > tolerances.radial_clearance(shaft) + tol:
        notes.append("the radii differ more than a fit: check that these faces really mate")
    if is_screwed:
        notes.append("screwed because a part is marked threaded" if not (fa.helical or fb.helical) else "screwed: a face is a modelled thread")
    elif thread:
        notes.append(f"concentric, not screwed: the {gap:.3g} {units} radial gap is a clearance bore (a thread grips "
                     f"within {grip:.2g} {units}); a thread grips only in a hole that fits it (tapped, or a nut)")
    return Proposal(relation, tuple(notes))


def _radial_gap(fa: Face, fb: Face) -> float:
    """Hole radius minus shaft radius (negative: they interfere, as a thread modelled at
    nominal size in a hole modelled at its minor diameter); 0 when a radius is unknown."""
    if not (np.isfinite(fa.radius) and np.isfinite(fb.radius)):
        return 0.0
    if fa.is_hole is None and fb.is_hole is None:
        return abs(fa.radius - fb.radius)
    hole, shaft = (fa, fb) if fa.is_hole or fb.is_hole is False else (fb, fa)
    return float(hole.radius - shaft.radius)


def clash(new: Relation, old: Relation) -> str | None:
    """Whether `new` repeats or contradicts `old` on the same faces.

    Returns
    -------
    str or None
        ``"duplicate"`` (same type on a shared face of each part), ``"contradicts"``
        (another type there), or None (no face in common, or faces unknown).

    Examples
    --------
    >>> a = Relation("concentric", ("peg", "plate"), (0, 0, 0), (0, 0, 1), faces=((0,), (3,)))
    >>> clash(a, a.swapped()), clash(a, Relation("screwed", ("plate", "peg"), (0, 0, 0), (0, 0, 1), faces=((3,), (0,))))
    ('duplicate', 'contradicts')
    """
    if set(new.parts) != set(old.parts):
        return None
    mine, theirs = dict(zip(new.parts, new.faces)), dict(zip(old.parts, old.faces))
    if not all(set(mine[p]) & set(theirs[p]) for p in new.parts):
        return None
    return "duplicate" if new.type is old.type else "contradicts"


def propose_relation(part_a: Part, face_a: int, part_b: Part, face_b: int, *, threaded=(),
                     tolerances: Tolerances = TOLERANCES, units: str = "mm") -> Proposal:
    """Propose the relation between two picked faces.

    Parameters
    ----------
    part_a, part_b : Part
        Two different parts.
    face_a, face_b : int
        Face ids (values of ``Part.face_ids``) picked on each.
    threaded : collection of str
        Parts marked threaded; a coaxial pair with one of them is ``screwed``.
    tolerances : Tolerances
        ``angle_deg`` for parallelism; the ISO 2768 deviation of the smaller part's
        diagonal (class ``tolerances.iso_class``) for coincidence.
    units : str
        Length unit of the parts, for the notes.

    Returns
    -------
    Proposal
        The relation (``source=user``) and notes on its measurements.

    Raises
    ------
    InputError
        When the faces cannot form a relation; the message says which condition failed.
    """
    if part_a.name == part_b.name:
        raise InputError(f"both faces are on part {part_a.name!r}; pick a face on each of two parts")
    fa, tri_a = _face(part_a, face_a)
    fb, tri_b = _face(part_b, face_b)
    tol = tolerances.linear(min(part_a.diagonal, part_b.diagonal)) + tolerances.contact
    if fa.surface is SurfaceType.PLANE and fb.surface is SurfaceType.PLANE:
        return _congruent(part_a, fa, tri_a, part_b, fb, tri_b, tol, tolerances, units)
    if fa.surface in _AXIAL and fb.surface in _AXIAL:
        return _axial(part_a, fa, tri_a, part_b, fb, tri_b, tol, tolerances, frozenset(threaded), units)
    raise InputError(_unrelatable(part_a, fa, part_b, fb, tolerances))


def _unrelatable(part_a: Part, fa: Face, part_b: Part, fb: Face, tolerances: Tolerances) -> str:
    """Why two picked faces form no relation, and what to pick instead.

    The reader gives free-form faces that are planes, cylinders, cones, spheres or tori
    within tolerance their canonical type, so a face still free-form here truly has none.
    """
    pair = f"cannot relate a {fa.surface.value} face to a {fb.surface.value} face"
    for part, face in ((part_a, fa), (part_b, fb)):
        where = f"face {face.index} of {part.name!r}"
        if face.helical:
            return (f"{pair}: {where} is a modelled thread, which has no single axis or radius; pick the cylinder "
                    f"next to it or the bore it screws into, and mark {part.name!r} threaded to make the pair screwed")
        if face.surface in (SurfaceType.BSPLINE, SurfaceType.OTHER):
            return (f"{pair}: {where} is free-form: it is no plane, cylinder or cone within "
                    f"{tolerances.canonical_deviation:.2g} of its size, so it has no normal or axis to relate; pick a "
                    "planar or cylindrical face where the parts meet, or add the relation to the relations file")
        if face.surface in (SurfaceType.SPHERE, SurfaceType.TORUS):
            return (f"{pair}: {where} is a {face.surface.value}, which no relation type uses; pick a planar or "
                    "cylindrical face where the parts meet")
    return f"{pair}: pick two planar faces (congruent) or two cylindrical faces (concentric or screwed)"
