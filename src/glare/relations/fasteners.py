"""Fasteners by their shape: nuts, bolts and screws, set screws and threaded inserts.

A part's name may say it is a fastener (:mod:`~glare.relations.threads`), but CAD often
names parts ``Body``, ``Body#2``, ... Its shape says it too, where its dimensions are
those of the product standards, within the tolerance class:

- a **nut**: a prism whose sides are 6 (hexagon) or 4 (square) planes round a bore; the
  bore at an ISO 261 nominal diameter ``d`` or at its internal minor diameter ``D1``, the
  width across flats that of ISO 4032 (or ISO 272's older widths) for that ``d``. A
  hexagon standoff with a tapped bore is one too: it is threaded the same way;
- a **bolt or screw**: a shaft at an ISO 261 (or ISO 1478 self-tapping) diameter with a
  head at one end: a hexagon (ISO 4017/4032 widths), a hexagon socket (ISO 4762 and
  ISO 7380 keys), or a round head with a drive recess whose diameter is a socket cap's
  (ISO 4762), a button's (ISO 7380), a pan's (ISO 7045, ISO 7049) or a countersunk
  head's (ISO 10642, ISO 7046) and whose height is one of theirs (a pin's or a pen
  button's plain head is none);
- a **set screw**: a headless shaft at an ISO 261 diameter with a hexagon socket at one
  end of the ISO 4026 key size;
- a **threaded insert**: a short sleeve whose bore is at an ISO 261 ``d`` or ``D1`` and
  whose outside is knurled (free-form faces, or many small flats round the axis).

Each reading gives the fastener's axis and its thread's nominal diameter, so only the
thread gets screwed: a nut's bore, a bolt's shaft, never its head.
:func:`thread_cue` is the one decision shared by geometric extraction
(:mod:`~glare.relations.brep`) and the learned post-checks
(:mod:`glare.learning.predict`).

Dimensions are compared in mm (STEP readers convert to mm). A dimension matches a
table value ``v`` when it lies within ``[(1 - fastener_range)·v - dev, v + dev]``, with
``dev`` the ISO 2768 deviation of ``v`` in the tolerance class
(:attr:`~glare.tolerances.Tolerances.fastener_range`: product standards give heads and
flats as a range below the nominal).
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass

import numpy as np

from ..model.assembly import Part, SurfaceType
from ..model.relation import Evidence
from ..tolerances import Tolerances, tolerance

__all__ = ["FastenerKind", "Fastener", "PartCues", "ISO_METRIC_COARSE", "fastener_shapes", "part_cues",
           "iso_size", "is_thread_diameter", "minor_diameter", "thread_cue"]

#: ISO 261 coarse series: nominal diameter d (mm) -> pitch P (mm).
ISO_METRIC_COARSE = {
    1.0: 0.25, 1.2: 0.25, 1.4: 0.3, 1.6: 0.35, 2.0: 0.4, 2.5: 0.45, 3.0: 0.5, 3.5: 0.6,
    4.0: 0.7, 5.0: 0.8, 6.0: 1.0, 8.0: 1.25, 10.0: 1.5, 12.0: 1.75, 14.0: 2.0, 16.0: 2.0,
    18.0: 2.5, 20.0: 2.5, 22.0: 2.5, 24.0: 3.0, 27.0: 3.0, 30.0: 3.5, 33.0: 3.5, 36.0: 4.0,
    42.0: 4.5, 48.0: 5.0, 56.0: 5.5, 64.0: 6.0,
}
#: ISO 1478 self-tapping screw threads: major diameter d (mm) of ST2.2 ... ST6.3.
ISO_1478 = (2.24, 2.9, 3.53, 3.91, 4.22, 4.8, 5.46, 6.25)

#: Width across flats (mm) of hexagon heads and nuts: ISO 4032 / ISO 4017, and ISO 272's
#: older widths (DIN 934) where they differ (M10 17, M12 19, M14 22, M22 32).
HEXAGON_S = {
    1.6: (3.2,), 2.0: (4.0,), 2.5: (5.0,), 3.0: (5.5,), 3.5: (6.0,), 4.0: (7.0,), 5.0: (8.0,), 6.0: (10.0,),
    8.0: (13.0,), 10.0: (16.0, 17.0), 12.0: (18.0, 19.0), 14.0: (21.0, 22.0), 16.0: (24.0,), 18.0: (27.0,),
    20.0: (30.0,), 22.0: (34.0, 32.0), 24.0: (36.0,), 27.0: (41.0,), 30.0: (46.0,), 33.0: (50.0,),
    36.0: (55.0,), 42.0: (65.0,), 48.0: (75.0,), 56.0: (85.0,), 64.0: (95.0,),
}
#: Round head diameters dk (mm): ISO 4762 socket cap, ISO 7380 button, ISO 7045 pan,
#: ISO 10642 and ISO 7046 countersunk (theoretical, at the sharp edge).
ROUND_HEAD_DK = {
    1.6: (3.0, 3.2, 3.6), 2.0: (3.8, 4.0, 4.4), 2.5: (4.5, 5.0, 5.5), 3.0: (5.5, 5.7, 5.6, 6.72, 6.3),
    3.5: (7.0, 8.2), 4.0: (7.0, 7.6, 8.0, 8.96, 9.4), 5.0: (8.5, 9.5, 11.2, 10.4),
    6.0: (10.0, 10.5, 12.0, 13.44, 12.6), 8.0: (13.0, 14.0, 16.0, 17.92, 17.3), 10.0: (16.0, 17.5, 20.0, 22.4),
    12.0: (18.0, 21.0, 26.88), 14.0: (21.0,), 16.0: (24.0, 28.0, 33.6), 20.0: (30.0, 40.32), 24.0: (36.0,),
    30.0: (45.0,), 36.0: (54.0,),
}
#: ISO 7049 pan heads of self-tapping screws: thread d -> dk (mm).
ISO_7049_DK = {2.24: (4.0,), 2.9: (5.6,), 3.53: (7.0,), 3.91: (7.5,), 4.22: (8.0,), 4.8: (9.5,),
               5.46: (11.0,), 6.25: (12.0,)}
#: Hexagon socket key widths s (mm): ISO 4762 and ISO 7380/10642 (socket heads).
SOCKET_S = {
    1.6: (1.5,), 2.0: (1.5, 1.3), 2.5: (2.0, 1.5), 3.0: (2.5, 2.0), 4.0: (3.0, 2.5), 5.0: (4.0, 3.0),
    6.0: (5.0, 4.0), 8.0: (6.0, 5.0), 10.0: (8.0, 6.0), 12.0: (10.0, 8.0), 14.0: (12.0,), 16.0: (14.0, 10.0),
    20.0: (17.0, 12.0), 24.0: (19.0,), 30.0: (22.0,), 36.0: (27.0,),
}
#: ISO 4026 set screw key widths s (mm).
SET_SCREW_S = {1.6: (0.7,), 2.0: (0.9,), 2.5: (1.3,), 3.0: (1.5,), 4.0: (2.0,), 5.0: (2.5,), 6.0: (3.0,),
               8.0: (4.0,), 10.0: (5.0,), 12.0: (6.0,), 16.0: (8.0,), 20.0: (10.0,), 24.0: (12.0,)}

#: Side faces of a prism lie within this angle of parallel to its axis, and its flats'
#: normals within it of the regular polygon's directions (CAD exports wobble by ~0.1°).
_FLAT_ANGLE_DEG = 2.0
#: Head heights k of round heads as a share of d: ISO 7380 button 0.55, ISO 10642
#: countersunk 0.62, ISO 7045 pan 0.7, ISO 4762 socket cap 1.0 (ISO 7049 ST pan ~0.75).
_HEAD_HEIGHT = (0.4, 1.15)
#: A drive recess (cross, hexalobular, square) lies within this share of the head radius.
_RECESS_SHARE = 0.6
#: A threaded insert is short: at most this many thread diameters from end to end.
_INSERT_LENGTH = 4.0
#: ... no wider than this many thread diameters from its axis ...
_INSERT_RADIUS = 1.0
#: ... and knurled: at least this many free-form faces or small flats round its axis.
_KNURL_FACES = 8


def minor_diameter(d: float) -> float:
    """Internal thread minor diameter D1 = d - 1.0825 P (ISO 724) of ISO 261 size `d` (mm)."""
    return d - 1.0825 * ISO_METRIC_COARSE[d]


class FastenerKind(enum.StrEnum):
    NUT = "nut"
    BOLT = "bolt"            # bolts and screws with a head, self-tapping ones included
    SET_SCREW = "set screw"
    INSERT = "insert"


@dataclass(frozen=True, slots=True)
class Fastener:
    """One fastener reading of a part.

    Attributes
    ----------
    kind : FastenerKind
    feature : str
        What the shape showed: ``hexagon``, ``square``, ``socket``, ``round head``,
        ``knurl``.
    diameter : float
        The thread's nominal diameter d (mm).
    point : (3,) float
        A point on the axis, world frame.
    axis : (3,) float
        Unit axis.
    """

    kind: FastenerKind
    feature: str
    diameter: float
    point: np.ndarray
    axis: np.ndarray

    def on(self, point: np.ndarray, axis: np.ndarray, diameter: float, tol: float, cos_limit: float) -> bool:
        """True when the line (point, axis) is this fastener's axis and `diameter` (mm) its
        thread: the nominal ``d``, or a nut's or an insert's bore drawn at ``D1``."""
        if abs(float(self.axis @ axis)) < cos_limit:
            return False
        rel = np.asarray(point, dtype=np.float64) - self.point
        if np.linalg.norm(rel - (rel @ self.axis) * self.axis) > tol:
            return False
        sizes = [self.diameter]
        if self.diameter in ISO_METRIC_COARSE:
            sizes.append(minor_diameter(self.diameter))
        return any(abs(diameter - s) <= tol for s in sizes)


def iso_size(diameter: float, tolerances: Tolerances, *, minor: bool = False,
              self_tapping: bool = False) -> float | None:
    """The ISO 261 (or ISO 1478) size whose d (or D1, with `minor`) `diameter` is, within
    the class deviation of the diameter; None if none."""
    dev = tolerances.linear(diameter)
    best, err = None, dev
    for d in ISO_METRIC_COARSE:
        for value in (d, minor_diameter(d)) if minor else (d,):
            if abs(value - diameter) <= err:
                best, err = d, abs(value - diameter)
    if best is None and self_tapping:
        for d in ISO_1478:
            if abs(d - diameter) <= err:
                best, err = d, abs(d - diameter)
    return best


def is_thread_diameter(diameter: float, tolerances: Tolerances) -> bool:
    """True when `diameter` (mm) is an ISO 261 nominal or minor diameter within the class deviation."""
    return iso_size(diameter, tolerances, minor=True) is not None


@functools.lru_cache(maxsize=256)
def _bounds(table: tuple, iso_class: str, share: float) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of each table value: ``[(1 - share)·v - dev, v + dev]``."""
    values = np.array(table, dtype=np.float64).reshape(-1)
    dev = np.array([tolerance(v, iso_class) for v in values]).reshape(-1)
    return (1.0 - share) * values - dev, values + dev


def _matches(value, table, tolerances: Tolerances):
    """Whether `value` (float or (n,) array, mm) is one of `table`'s dimensions."""
    lo, hi = _bounds(tuple(table), tolerances.iso_class.value, tolerances.fastener_range)
    v = np.asarray(value, dtype=np.float64)
    hit = ((v[..., None] >= lo) & (v[..., None] <= hi)).any(axis=-1)
    return bool(hit) if hit.ndim == 0 else hit


def _frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


def _face_vertices(part: Part, face, cache: dict | None = None) -> np.ndarray:
    if cache is not None and face.index in cache:
        return cache[face.index]
    start, stop = face.triangles
    out = part.vertices[np.unique(part.triangles[start:stop])]
    if cache is not None:
        cache[face.index] = out
    return out


@dataclass(frozen=True, slots=True)
class _Polygon:
    sides: int
    across: float          # width across flats (mm)
    outer: bool            # material inside the flats (a prism), else a socket
    interval: tuple[float, float]


def _polygons(part: Part, point: np.ndarray, axis: np.ndarray, tol: float, cache: dict, widths,
              tolerances: Tolerances) -> list[_Polygon]:
    """Regular hexagons and squares of planar faces round the axis, outer or inner, whose
    width across flats is one of `widths` (mm; the fastener tables' for the axis' sizes)."""
    sin_limit = math.sin(math.radians(_FLAT_ANGLE_DEG))
    u, v = _frame(axis)
    flats = []
    if "planes" not in cache:
        planes = [f for f in part.faces if f.surface is SurfaceType.PLANE and f.triangles[1] > f.triangles[0]]
        normals = np.array([f.direction / np.linalg.norm(f.direction) for f in planes]).reshape(-1, 3)
        cache["planes"] = (planes, normals, np.array([f.origin for f in planes]).reshape(-1, 3))
    planes, normals, origins = cache["planes"]
    signed_all = np.einsum("ij,ij->i", origins - point, normals)
    # Gear teeth, a housing's walls: flats at no fastener's width are left out at once.
    side = (np.abs(normals @ axis) <= sin_limit) & _matches(2.0 * np.abs(signed_all), widths, tolerances)
    for k in np.flatnonzero(side):
        f = planes[int(k)]
        n = normals[k]
        signed = float(signed_all[k])                # > 0: the normal points away from the axis
        t = (_face_vertices(part, f, cache) - point) @ axis
        flats.append((math.atan2(float(n @ v), float(n @ u)), abs(signed), signed > 0, (float(t.min()), float(t.max()))))
    out = []
    if len(flats) < 4:
        return out
    angles = np.array([f[0] for f in flats])
    dist = np.array([f[1] for f in flats])
    outer = np.array([f[2] for f in flats])
    limit = math.radians(_FLAT_ANGLE_DEG)
    for sides in (6, 4):
        step = 2.0 * math.pi / sides
        for i in range(len(flats)):
            if dist[i] <= tol:
                continue
            phase = np.mod(angles - angles[i] + step / 2, step) - step / 2
            same = (np.abs(phase) < limit) & (np.abs(dist - dist[i]) <= tol) & (outer == outer[i])
            sector = np.round(np.mod(angles[same] - angles[i], 2 * math.pi) / step).astype(int) % sides
            if len(set(sector.tolist())) == sides:
                members = np.flatnonzero(same)
                lo = max(flats[k][3][0] for k in members)
                hi = min(flats[k][3][1] for k in members)
                out.append(_Polygon(sides, 2.0 * float(dist[i]), bool(outer[i]), (lo, hi)))
    return out


def _axes(part: Part, tol: float, cos_limit: float, tolerances: Tolerances) -> list[tuple[np.ndarray, np.ndarray]]:
    """Distinct axis lines (point, unit axis) of the part's cylinders at a thread's size:
    only there can a fastener's thread be."""
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for f in part.faces:
        if f.surface is not SurfaceType.CYLINDER or not np.any(f.direction) or not np.isfinite(f.radius):
            continue
        if iso_size(2.0 * f.radius, tolerances, minor=True, self_tapping=True) is None:
            continue
        axis = f.direction / np.linalg.norm(f.direction)
        for p, a in out:
            rel = f.origin - p
            if abs(float(a @ axis)) >= cos_limit and np.linalg.norm(rel - (rel @ a) * a) <= tol:
                break
        else:
            out.append((np.asarray(f.origin, dtype=np.float64), axis))
    return out


def _cylinders(part: Part, point: np.ndarray, axis: np.ndarray, tol: float, cos_limit: float, cache: dict):
    """(diameter, is_hole, (t_lo, t_hi)) of the full cylinders on the axis line."""
    if "cylinders" not in cache:
        faces = [f for f in part.faces if f.surface is SurfaceType.CYLINDER and np.isfinite(f.radius)
                 and f.is_hole is not None and np.any(f.direction) and f.triangles[1] > f.triangles[0]]
        axes = np.array([f.direction / np.linalg.norm(f.direction) for f in faces]).reshape(-1, 3)
        cache["cylinders"] = (faces, axes, np.array([f.origin for f in faces]).reshape(-1, 3))
    faces, axes, origins = cache["cylinders"]
    rel = origins - point
    off = np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1)
    out = []
    for k in np.flatnonzero((np.abs(axes @ axis) >= cos_limit) & (off <= tol)):
        f = faces[int(k)]
        t = (_face_vertices(part, f, cache) - point) @ axis
        out.append((2.0 * float(f.radius), bool(f.is_hole), (float(t.min()), float(t.max()))))
    return out


def _knurled(part: Part, point: np.ndarray, axis: np.ndarray, bore: float) -> bool:
    """Free-form faces, or small flats parallel to the axis, outside the bore: a knurl."""
    sin_limit = math.sin(math.radians(_FLAT_ANGLE_DEG))
    count = 0
    for f in part.faces:
        if f.surface in (SurfaceType.BSPLINE, SurfaceType.OTHER):
            count += 1
        elif f.surface is SurfaceType.PLANE and abs(float(f.direction @ axis)) <= sin_limit:
            rel = f.origin - point
            if abs(float(rel @ f.direction)) > 0.5 * bore:
                count += 1
    return count >= _KNURL_FACES


def fastener_shapes(part: Part, tolerances: Tolerances) -> tuple[Fastener, ...]:
    """Every fastener the part's shape shows, one per axis at most.

    Parameters
    ----------
    part : Part
        With faces (B-rep or mesh patches); a part without faces shows none.
    tolerances : Tolerances
        ``iso_class`` and ``fastener_range`` bound the dimensions; ``angle_deg`` the axes.

    Returns
    -------
    tuple of Fastener
    """
    if not part.faces:
        return ()
    tol = tolerances.linear(part.diagonal)
    cos_limit = math.cos(math.radians(tolerances.angle_deg))
    rel = part.vertices
    out = []
    cache: dict = {}
    for point, axis in _axes(part, tol, cos_limit, tolerances):
        cylinders = _cylinders(part, point, axis, tol, cos_limit, cache)
        sizes = {iso_size(dia, tolerances, minor=not shaft, self_tapping=shaft)
                 for dia, hole, _ in cylinders for shaft in (not hole,)} - {None}
        widths = [w for d in sizes for table in (HEXAGON_S, SOCKET_S, SET_SCREW_S) for w in table.get(d, ())]
        polygons = _polygons(part, point, axis, tol, cache, widths, tolerances)
        t_all = (rel - point) @ axis
        r_all = np.linalg.norm((rel - point) - np.outer(t_all, axis), axis=1)
        recess = _recess(part, point, axis, tolerances.linear(part.diagonal), cache)
        found = _nut(cylinders, polygons, tolerances) or _bolt(cylinders, polygons, t_all, r_all, tolerances, recess) \
            or _insert(part, point, axis, cylinders, t_all, r_all, tolerances)
        if found is not None:
            kind, feature, d = found
            out.append(Fastener(kind, feature, float(d), point.copy(), axis.copy()))
    return tuple(out)


def _nut(cylinders, polygons, tolerances):
    for dia, hole, (lo, hi) in cylinders:
        if not hole:
            continue
        d = iso_size(dia, tolerances, minor=True)
        if d is None:
            continue
        for p in polygons:
            # The prism's flats run along the bore.
            overlap = min(hi, p.interval[1]) - max(lo, p.interval[0])
            if p.outer and overlap > 0.5 * (hi - lo) and _matches(p.across, HEXAGON_S.get(d, ()), tolerances):
                return FastenerKind.NUT, "hexagon" if p.sides == 6 else "square", d
    return None


def _recess(part: Part, point: np.ndarray, axis: np.ndarray, eps: float, cache: dict):
    """``recess(lo, hi, radius, up)``: True when a face that is no cylinder lies wholly
    within 0.6 `radius` of the axis, inside the head's axial interval ``[lo, hi]`` and
    below its end face (at ``hi`` when `up`, else at ``lo``): the walls or bottom of a
    cross, hexalobular or square drive."""
    faces: list = []

    def recess(lo: float, hi: float, radius: float, up: bool) -> bool:
        if not faces:
            for f in part.faces:
                if f.surface is SurfaceType.CYLINDER or f.triangles[1] <= f.triangles[0]:
                    continue
                rel = _face_vertices(part, f, cache) - point
                t = rel @ axis
                faces.append((t, np.linalg.norm(rel - np.outer(t, axis), axis=1)))
        end = hi if up else lo
        return any(r.max() < _RECESS_SHARE * radius and t.min() >= lo - eps and t.max() <= hi + eps
                   and np.abs(t - end).max() > eps for t, r in faces)

    return recess


def _bolt(cylinders, polygons, t_all, r_all, tolerances, recess):
    shafts = sorted(((dia, iv) for dia, hole, iv in cylinders if not hole), key=lambda c: c[1][0] - c[1][1])
    for dia, (lo, hi) in shafts:
        d = iso_size(dia, tolerances, self_tapping=True)
        if d is None:
            continue
        radius = dia / 2.0
        wide = r_all > radius + max(tolerances.linear(dia), 0.05 * radius)
        eps = tolerances.linear(dia)
        above, below = wide & (t_all >= hi - eps), wide & (t_all <= lo + eps)
        beside = wide & ~above & ~below
        if beside.any():
            continue   # material wider than the shaft along it: a stepped part, not a screw
        if above.any() == below.any():
            # No head (or one at each end): a set screw has a socket at one end, sunk in its
            # own shaft (no deeper than the shaft is long: a head's short rim with the head's
            # socket beyond it is no set screw).
            sockets = [p for p in polygons if not p.outer and p.sides == 6
                       and p.interval[1] - p.interval[0] <= hi - lo + eps
                       and _matches(p.across, SET_SCREW_S.get(d, ()), tolerances)]
            if not above.any() and sockets:
                return FastenerKind.SET_SCREW, "socket", d
            continue
        head = above if above.any() else below
        # The head is all that lies beyond the shaft's end, its crown narrower than the shaft
        # included (a button head's dome round its socket).
        beyond = t_all >= hi - eps if above.any() else t_all <= lo + eps
        t_head = t_all[beyond]
        head_lo, head_hi = float(t_head.min()), float(t_head.max())
        for p in polygons:
            inside = p.interval[1] >= head_lo - eps and p.interval[0] <= head_hi + eps
            if p.outer and p.sides == 6 and inside and _matches(p.across, HEXAGON_S.get(d, ()), tolerances):
                return FastenerKind.BOLT, "hexagon", d
            if not p.outer and p.sides == 6 and inside and _matches(p.across, SOCKET_S.get(d, ()), tolerances):
                return FastenerKind.BOLT, "socket", d
        # A round head alone is also a pin's or a button's: it counts at a standard
        # diameter and height, with a drive recess in it.
        dk = 2.0 * float(r_all[head].max())
        k = head_hi - head_lo
        if _matches(dk, ROUND_HEAD_DK.get(d, ()) + ISO_7049_DK.get(d, ()), tolerances) and \
                _HEAD_HEIGHT[0] * d <= k <= _HEAD_HEIGHT[1] * d and recess(head_lo, head_hi, dk / 2.0, above.any()):
            return FastenerKind.BOLT, "round head", d
    return None


def _insert(part, point, axis, cylinders, t_all, r_all, tolerances):
    for dia, hole, _ in cylinders:
        if not hole:
            continue
        d = iso_size(dia, tolerances, minor=True)
        # The whole part is the sleeve: short, and no wider than twice its thread (heat-set
        # inserts: M2 3.5 mm, M3 4.6-5 mm across), never a plate round a tapped hole.
        if d is not None and np.ptp(t_all) <= _INSERT_LENGTH * d and r_all.max() <= _INSERT_RADIUS * d \
                and _knurled(part, point, axis, dia):
            return FastenerKind.INSERT, "knurl", d
    return None


@dataclass(frozen=True, slots=True)
class PartCues:
    """A part's thread cues, found once per extraction.

    Attributes
    ----------
    fasteners : tuple of Fastener
        :func:`fastener_shapes` of the part.
    helix : bool
        One of its faces is a modelled thread (:func:`glare.relations.threads.has_thread_face`).
    """

    fasteners: tuple[Fastener, ...] = ()
    helix: bool = False


def part_cues(part: Part, tolerances: Tolerances) -> PartCues:
    """The part's :class:`PartCues`."""
    from .threads import has_thread_face

    return PartCues(fastener_shapes(part, tolerances), has_thread_face(part))


def thread_cue(shaft: Part, hole: Part, point: np.ndarray, axis: np.ndarray, r_shaft: float, r_hole: float,
               tolerances: Tolerances, *, shapes=None) -> Evidence | None:
    """Why a gripping (or interfering) axial contact is a thread, if anything says so.

    Parameters
    ----------
    shaft, hole : Part
        The part whose cylinder is the shaft, and the one whose cylinder is the bore.
    point, axis : (3,) float
        The contact's axis line; `axis` unit.
    r_shaft, r_hole : float
        The two cylinders' radii (mm).
    tolerances : Tolerances
    shapes : mapping of str to PartCues, optional
        :func:`part_cues` per part name, computed once per assembly; a part missing
        from it has its cues computed here.

    Returns
    -------
    Evidence or None
        ``HELIX`` for a modelled thread face on either part; ``SHAPE`` when the shaft
        part is a bolt or set screw whose thread is this shaft, the bore's part a nut or
        an insert round it, or the two are an ISO 261 thread drawn as its nominal
        diameter in a bore at its minor diameter; ``NAME`` when either part's name says
        fastener and the shaft is at an ISO size; None otherwise.
    """
    from .threads import fastener_name

    cues = [shapes[p.name] if shapes is not None and p.name in shapes else part_cues(p, tolerances)
            for p in (shaft, hole)]
    if any(c.helix for c in cues):
        return Evidence.HELIX
    tol = max(tolerances.linear(2.0 * r_shaft), tolerances.linear(2.0 * r_hole))
    cos_limit = math.cos(math.radians(tolerances.angle_deg))
    for c in cues:
        readings = c.fasteners
        if any(f.on(point, axis, 2.0 * r_shaft, tol, cos_limit) or f.on(point, axis, 2.0 * r_hole, tol, cos_limit)
               for f in readings):
            return Evidence.SHAPE
    d = iso_size(2.0 * r_shaft, tolerances)
    if d is not None and r_hole < r_shaft and abs(2.0 * r_hole - minor_diameter(d)) <= tol:
        return Evidence.SHAPE      # a tapped hole drawn at the minor diameter round a shaft at d
    if d is not None and (fastener_name(shaft.name) or fastener_name(hole.name)):
        return Evidence.NAME
    return None
