"""Grasps of a part, and whether a hand can hold it through a removal.

Candidates come from the part's geometry alone, once per part (:func:`grasp_candidates`):

- **Parallel grasps**: antipodal pairs of opposing faces, B-rep planes and shaft cylinders
  where the part has faces, the planar and cylindrical patches of
  :func:`glare.relations.mesh_patches.segment_patches` otherwise. Two planes pair when both
  outward normals lie within the friction cone (half-angle ``atan(mu)``) of the jaw axis and
  material lies between them; a shaft pairs across its diameter, each pad resting on the
  outermost point of the part under it (a meshed shaft's ridges stand out past the facet the
  jaw axis meets). The width lies within the
  stroke, and the pads must overlap both faces: the pad rectangle intersected with the two
  faces' common outline covers at least a tenth of the pad (or half the common outline,
  where that is smaller). Each pair gives grasps from eight approach directions about the jaw
  axis, with the pads at three depths (a quarter, half and all of the pad on the part), so a
  block in a pocket can be pinched above the rim.
- **Suction grasps**: plane faces of at least the cup's ``min_flat_area`` whose outline holds
  the cup's disc round its pole of inaccessibility, or round the
  centre of mass's foot where the disc fits there.
- **Screwdriver**: for a twist, the bit on the fastener's head along its axis
  (:meth:`Holder.hold`).
- **Socket** (a nut runner): for a part whose outside is a hexagonal prism (a nut, a bolt's
  hexagon head, a hexagon standoff) that leaves along the prism's axis, the smallest socket
  of the rack that takes its flats slides on from where the part goes, over all but the
  lowest fifth of the prism (:func:`hexagon`, :meth:`Holder.hold`). It drives a twist before
  the screwdriver is tried, and holds a part no gripper or cup can.
- **Hexagon key**: likewise for a part with a hexagonal drive (a plug, a socket head) that
  leaves along its axis: the largest key of the rack that fits goes four fifths of the way in
  (:func:`key_grasp`).

Ranking (``Grasp.quality``, higher is better): the contact area over the pad's (or disc's)
area, less the lever arm of gravity about the grasp axis (the jaw axis; for a cup, about its
contact) and the distance of the centre of mass from that axis, both over the part's
diagonal.

Holding (:class:`Holder`): a grasp holds a removal when the hand's boxes are clear of every
part in place (``CollisionWorld.convex_hits``, within the contact tolerance) on the approach
from beyond the assembly with the jaws open (``open_width``), while the pads close, closed at
the grasp, and swept with the part along the whole removal (until past every part of the
assembly, so the check holds in any order that keeps the step's ``after``). Only the hand's pieces whose boxes come near a part are checked. Candidates
are tried best first, those whose approach comes from where the part goes before the others;
up to 32 are checked per removal, not counting those whose hand enters the held part itself.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.ops import nearest_points, polylabel

from ..geometry.sweep import CollisionWorld, ConvexPiece
from ..model.assembly import Assembly, Part, SurfaceType
from ..model.hand import Grasp, HexKey, NutRunner, ParallelGripper, Screwdriver, SuctionCup, ToolKind
from ..model.plan import Plan, PrimitiveType
from ..relations.brep import plane_frame, triangle_outline
from ..relations.fasteners import fastener_shapes
from ..relations.mesh_patches import segment_patches
from ..tolerances import mm_per_unit
from .tools import Cell

__all__ = ["Candidates", "grasp_candidates", "Hexagon", "hexagon", "socket_grasp", "key_grasp", "Hold", "Holder", "plan_grasps",
           "executable"]

#: Approach directions per antipodal pair, evenly about the jaw axis.
_APPROACHES = 8
#: How much of the pad's length lies on the part, per depth tried (shallowest first).
_DEPTHS = (0.25, 0.5, 1.0)
#: Share of the pad that must lie on both faces (or of their common outline, if smaller).
_MIN_CONTACT = 0.1
#: Candidates checked per removal before the step is judged to have no grasp; those whose hand
#: enters the held part itself (a pad over a shoulder, a finger through a flange) count apart.
_MAX_CHECKS = 32
_MAX_SELF_HITS = 128
#: An approach within 30 degrees of the way the part leaves comes from the free side.
_ALIGNED = float(np.cos(np.radians(30.0)))
#: Candidates kept per part and hand, best first.
_MAX_CANDIDATES = 256
#: The largest plane faces paired, and the pairs with the largest common outline kept: mesh
#: patches of a scanned or finely tessellated part come in hundreds of slivers no pad holds.
_MAX_PLANES = 24
_MAX_PAIRS = 32
_GRAVITY_UP = np.array([0.0, 0.0, 1.0])
#: How much wider than the bit a drive may be and still take it, mm: a key runs in its socket
#: with about a tenth of a millimetre of play (ISO 2936 keys against ISO 4762 sockets).
_BIT_PLAY_MM = 0.1
#: A socket takes flats up to this much narrower than its opening: ISO 691 wrench openings run
#: about 1 % + 0.05 mm over the nominal; twice that for modelled (not measured) flats.
_SOCKET_PLAY_SHARE, _SOCKET_PLAY_MM = 0.02, 0.1
#: The share of a hexagon's height left below the socket's mouth, so its rim stays off the
#: face the nut or head sits on.
_SOCKET_MOUTH = 0.2
#: Normals within this of 60 degree steps, and flats this close (share of the apothem) to one
#: regular hexagon, make a hexagonal prism.
_HEX_ANGLE = np.radians(1.0)
_HEX_FIT = 0.01


@dataclass(frozen=True)
class Hexagon:
    """A part's hexagonal prism (the outside of a nut or a bolt's head).

    Attributes
    ----------
    axis : (3,) float
        Unit axis of the prism.
    centre : (3,) float
        A point on the axis (part's units).
    across_flats : float
        Distance between opposite flats.
    flat : (3,) float
        Unit outward normal of one flat (perpendicular to `axis`).
    span : (float, float)
        Where along `axis` (``point @ axis``) all six flats exist.
    """

    axis: np.ndarray
    centre: np.ndarray
    across_flats: float
    flat: np.ndarray
    span: tuple[float, float]


def hexagon(part: Part, *, inner: bool = False) -> Hexagon | None:
    """The hexagonal prism of `part`'s outside: six plane faces whose outward normals lie 60
    degrees apart round one axis, at one distance from it; the largest such hexagon, or None.

    A hexagonal hole (normals pointing at the axis) is none: a socket goes round flats, not in
    them. With `inner`, the hexagonal hole instead (a drive for a hexagon key; `flat` is then a
    flat's normal pointing away from the axis, into the part).
    """
    sign = -1.0 if inner else 1.0
    part = _faces(part)
    planes = sorted((f for f in part.faces if f.surface is SurfaceType.PLANE and f.area > 0), key=lambda f: -f.area)
    if len(planes) < 6:
        return None
    normals = np.array([f.direction / np.linalg.norm(f.direction) for f in planes])
    origins = np.array([f.origin for f in planes])
    best = None
    tried = set()
    first, second = np.triu_indices(len(planes), 1)
    # Only pairs near 60 degrees go on (a plate has thousands of pairs); the margin leaves
    # the exact test below to decide the borderline ones.
    near = np.abs(np.einsum("ij,ij->i", normals[first], normals[second]) - 0.5) <= np.sin(_HEX_ANGLE) + 1e-9
    for i, j in zip(first[near], second[near]):
        if abs(float(normals[i] @ normals[j]) - 0.5) > np.sin(_HEX_ANGLE):
            continue
        axis = _cross(normals[i], normals[j])
        axis /= np.linalg.norm(axis)
        if axis @ np.array([0.3, 0.5, 0.8]) < 0:
            axis = -axis
        key = tuple(np.round(axis, 3))
        if key in tried:
            continue
        tried.add(key)
        u, v = plane_frame(axis)
        side = np.flatnonzero(np.abs(normals @ axis) < np.sin(_HEX_ANGLE))
        angle = np.arctan2(normals[side] @ v, normals[side] @ u)
        slot = (angle - angle[0]) / (np.pi / 3.0)
        on = np.abs(slot - np.round(slot)) * (np.pi / 3.0) < _HEX_ANGLE
        chosen = {}
        for k, s_ in zip(side[on], np.round(slot[on]).astype(int) % 6):
            chosen.setdefault(int(s_), int(k))  # the largest face of each direction
        if len(chosen) != 6:
            continue
        ks = np.array([chosen[s_] for s_ in range(6)])
        n2 = np.column_stack([normals[ks] @ u, normals[ks] @ v])
        rhs = np.einsum("ij,ij->i", np.column_stack([origins[ks] @ u, origins[ks] @ v]), n2)
        (cx, cy, apothem), *_ = np.linalg.lstsq(np.column_stack([n2, np.ones(6)]), rhs, rcond=None)
        apothem *= sign
        if apothem <= 0 or np.max(np.abs(n2 @ [cx, cy] + sign * apothem - rhs)) > _HEX_FIT * apothem:
            continue
        lo, hi = -np.inf, np.inf
        for k in ks:
            f = planes[k]
            along = part.vertices[np.unique(part.triangles[f.triangles[0]:f.triangles[1]])] @ axis
            lo, hi = max(lo, float(along.min())), min(hi, float(along.max()))
        if hi - lo <= 0:
            continue
        if best is None or apothem > best.across_flats / 2.0:
            centre = cx * u + cy * v + lo * axis
            best = Hexagon(axis, centre, 2.0 * float(apothem), sign * normals[ks[0]], (lo, hi))
    return best


def socket_grasp(part: Part, runner: NutRunner, d: np.ndarray, *, scale: float = 1.0,
                 found: Hexagon | None = None) -> Grasp | str:
    """The socket of `runner` (scaled to `part`'s units; `scale` units per mm) over the hexagon
    of `part`, which leaves along unit `d`, or why there is none.

    The socket comes from where the part goes (approach ``-d``), its x walls on two opposite
    flats, its mouth a fifth of the hexagon's height above the hexagon's lower end (or as far up
    as its depth needs); the contacts are those flats' middles over the engaged height.
    """
    found = hexagon(part) if found is None else found
    if found is None:
        return f"no grasp: {part.name} has no hexagon"
    a = found.axis if float(found.axis @ d) > 0 else -found.axis
    if abs(float(found.axis @ d)) < np.cos(_HEX_ANGLE):
        return f"no grasp: {part.name} leaves across its hexagon's axis, the {runner.name} cannot slide on"
    opening = runner.fits(found.across_flats, _SOCKET_PLAY_SHARE * found.across_flats + _SOCKET_PLAY_MM * scale)
    if opening is None:
        return (f"no grasp: no socket of the {runner.name} takes {part.name}'s hexagon "
                f"({found.across_flats / scale:.3g} mm across flats)")
    lo, hi = sorted(float(x) * float(found.axis @ a) for x in found.span)
    mouth = max(lo + _SOCKET_MOUTH * (hi - lo), hi - 0.9 * runner.depth)
    base = found.centre - found.axis * float(found.centre @ found.axis)
    tcp = base + a * mouth
    middle = base + a * (0.5 * (mouth + hi))
    z = -a
    contacts = np.array([middle + found.flat * found.across_flats / 2.0, middle - found.flat * found.across_flats / 2.0])
    return Grasp(runner.name, ToolKind.SOCKET, contacts, z, opening, _frame(_cross(z, found.flat), z, tcp), 1.0)


def key_grasp(part: Part, key: HexKey, d: np.ndarray, *, scale: float = 1.0,
              found: Hexagon | None = None) -> Grasp | str:
    """The largest key of `key` (scaled to `part`'s units; `scale` units per mm) that fits the
    hexagon drive of `part` (`found`, where known), which leaves along unit `d`, or why there
    is none.

    The key comes from where the part goes (approach ``-d``), its tip four fifths of the way
    into the drive, its flats on two opposite flats of the drive; the contacts are those flats'
    middles over the engaged depth.
    """
    found = hexagon(part, inner=True) if found is None else found
    if found is None:
        return f"no grasp: {part.name} has no hexagon drive"
    if abs(float(found.axis @ d)) < np.cos(_HEX_ANGLE):
        return f"no grasp: {part.name} leaves across its hexagon drive's axis, the {key.name} cannot go in"
    a = found.axis if float(found.axis @ d) > 0 else -found.axis
    size = key.fits(found.across_flats, _SOCKET_PLAY_SHARE * found.across_flats + _SOCKET_PLAY_MM * scale)
    if size is None:
        below = [k for k in key.sizes if k <= found.across_flats]
        nearest = f"; its largest key under it, {max(below) / scale:.4g} mm, turns loose in it" if below else ""
        return (f"no grasp: no key of the {key.name} fits {part.name}'s hexagon drive "
                f"({found.across_flats / scale:.3g} mm across flats, no standard key size{nearest})")
    lo, hi = sorted(float(x) * float(found.axis @ a) for x in found.span)
    tip = lo + _SOCKET_MOUTH * (hi - lo)
    base = found.centre - found.axis * float(found.centre @ found.axis)
    middle = base + a * (0.5 * (tip + hi))
    z = -a
    contacts = np.array([middle + found.flat * found.across_flats / 2.0, middle - found.flat * found.across_flats / 2.0])
    return Grasp(key.name, ToolKind.HEX_KEY, contacts, z, size, _frame(_cross(z, found.flat), z, base + a * tip), 1.0)


@dataclass(frozen=True)
class Candidates:
    """The grasps a part offers, before any collision check.

    Attributes
    ----------
    grasps : tuple of Grasp
        Best first, at the assembled pose (assembly units).
    reasons : tuple of str
        Why a hand of the cell has none ("wider than the stroke", "no flat face holds the
        30 mm cup", "heavier than the gripper's payload"); empty when every hand has some.
    """

    grasps: tuple[Grasp, ...]
    reasons: tuple[str, ...] = ()


def _faces(part: Part) -> Part:
    """The part with faces: its own (B-rep) when it has plane or cylinder faces, else mesh patches."""
    if any(f.surface in (SurfaceType.PLANE, SurfaceType.CYLINDER) for f in part.faces):
        return part
    return segment_patches(part)


def _mass_point(part: Part) -> tuple[np.ndarray, float]:
    """Centre of mass (3,) and volume (units³) of a closed part; the vertex centroid and the
    box volume for open meshes."""
    mesh = part.mesh
    if mesh.is_watertight and abs(mesh.volume) > 0:
        return np.asarray(mesh.center_mass, dtype=np.float64), abs(float(mesh.volume))
    lo, hi = part.bounds
    return part.vertices.mean(axis=0), float(np.prod(hi - lo))


def _frame(y: np.ndarray, z: np.ndarray, tcp: np.ndarray) -> np.ndarray:
    """(4, 4) tool pose with jaw axis `y` and approach `z` (orthonormal) at `tcp`."""
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = _cross(y, z), y, z, tcp
    return pose


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs ten times as much on them)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _quality(area_share: float, tcp: np.ndarray, axis: np.ndarray, com: np.ndarray, diagonal: float,
             up: np.ndarray) -> float:
    """Contact share less the gravity lever about the grasp axis and the centre of mass's
    distance from it (both over the part's diagonal)."""
    arm = com - tcp
    lever = abs(float(_cross(arm, -up) @ axis))
    off = float(np.linalg.norm(arm - (arm @ axis) * axis))
    return area_share - lever / diagonal - off / diagonal


def _approaches(y: np.ndarray) -> np.ndarray:
    """(k, 3) unit approach directions perpendicular to the jaw axis `y`."""
    u, v = plane_frame(y)
    angles = np.arange(_APPROACHES) * (2.0 * np.pi / _APPROACHES)
    return np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v


def _plane_pairs(part: Part, gripper: ParallelGripper):
    """Antipodal plane pairs: (y, width, common outline (shapely, in plane_frame(y)), offset
    along y of the mid-plane)."""
    planes = sorted((f for f in part.faces if f.surface is SurfaceType.PLANE and f.area > 0),
                    key=lambda f: -f.area)[:_MAX_PLANES]
    if len(planes) < 2:
        return [], False
    normals = np.array([f.direction for f in planes])
    origins = np.array([f.origin for f in planes])
    cos_cone = np.cos(np.arctan(gripper.friction))
    i, j = np.triu_indices(len(planes), 1)
    axis = normals[i] - normals[j]
    length = np.linalg.norm(axis, axis=1)
    keep = length > 1e-9
    i, j, axis = i[keep], j[keep], axis[keep] / length[keep, None]
    # Both normals within the friction cone of the jaw axis, and material between the faces
    # (face i's outward normal points away from face j).
    keep = (np.einsum("ij,ij->i", normals[i], axis) >= cos_cone) & (np.einsum("ij,ij->i", normals[j], -axis) >= cos_cone)
    i, j, axis = i[keep], j[keep], axis[keep]
    width = np.einsum("ij,ij->i", origins[i] - origins[j], axis)
    keep = width > 0
    i, j, axis, width = i[keep], j[keep], axis[keep], width[keep]
    if len(i) == 0:
        return [], False
    too_wide = bool(np.any(width > gripper.stroke[1])) and not np.any(width <= gripper.stroke[1])
    fits = (width >= gripper.stroke[0]) & (width <= gripper.stroke[1])
    corners = part.vertices[part.triangles]
    outlines: dict[tuple, object] = {}

    def outline(k: int, y: np.ndarray, frame: np.ndarray):
        # Opposite faces of one axis share their outlines' frame; each is drawn once per axis.
        key = (k, tuple(np.round(y, 9)))
        if key not in outlines:
            f = planes[k]
            outlines[key] = triangle_outline(corners[f.triangles[0]:f.triangles[1]], frame)
        return outlines[key]

    out = []
    for a, b, y, w in zip(i[fits], j[fits], axis[fits], width[fits]):
        frame = plane_frame(y)
        common = outline(a, y, frame).intersection(outline(b, y, frame))
        if common.area <= 0 or common.geom_type not in ("Polygon", "MultiPolygon"):
            continue
        mid = 0.5 * (origins[a] @ y + origins[b] @ y)
        out.append((y, float(w), common, float(mid)))
    out.sort(key=lambda pair: -pair[2].area)
    return out[:_MAX_PAIRS], too_wide


def _parallel(part: Part, gripper: ParallelGripper, com: np.ndarray, up: np.ndarray):
    """Parallel grasps of `part` (faces filled in), best first, and the reason when there are none.

    Per antipodal pair, every approach, pad centre and depth at once: the pad rectangles
    are intersected with the pair's common outline in one vectorised shapely call.
    """
    pairs, too_wide = _plane_pairs(part, gripper)
    pad_w, pad_l = gripper.pad_width, gripper.pad_length
    pad_area = pad_w * pad_l
    diagonal = max(part.diagonal, 1e-12)
    depths = np.asarray(_DEPTHS)
    signs = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=np.float64) * 0.5
    found = []  # (tcp (n, 3), y (3,), z (n, 3), width, quality (n,), contact middles (n, 3))
    for y, width, common, mid in pairs:
        frame = plane_frame(y)
        z = _approaches(y)                                    # (a, 3)
        x = np.cross(y, z)
        x2, z2 = x @ frame.T, z @ frame.T                      # (a, 2) each, unit in the plane
        polygons = [common] if common.geom_type == "Polygon" else list(common.geoms)
        outline = np.vstack([np.asarray(g.exterior.coords) for g in polygons])  # (m, 2)
        u, v = outline @ x2.T, outline @ z2.T                  # (m, a)
        anchor = np.asarray(common.representative_point().coords[0])
        com2 = frame @ com
        # Pad centres across the jaw: the centre of mass's foot (within the outline) and a
        # point of the outline; along the approach: the pad's tip a quarter, half or all of
        # its length past the part's near edge (the hand comes from -z).
        u0 = np.stack([np.clip(com2 @ x2.T, u.min(axis=0), u.max(axis=0)), anchor @ x2.T], axis=1)  # (a, 2)
        tip = np.minimum(v.min(axis=0)[:, None] + depths * pad_l, v.max(axis=0)[:, None])          # (a, 3)
        v0 = tip - pad_l / 2.0
        centre = (u0[:, :, None, None] * x2[:, None, None, :] + v0[:, None, :, None] * z2[:, None, None, :])
        centre = centre.reshape(-1, 2)                         # (a * 2 * 3, 2)
        zz = np.repeat(z, 6, axis=0)
        xx2, zz2 = np.repeat(x2, 6, axis=0), np.repeat(z2, 6, axis=0)
        ring = (centre[:, None, :] + signs[None, :, :1] * pad_w * xx2[:, None, :]
                + signs[None, :, 1:] * pad_l * zz2[:, None, :])
        touched = shapely.intersection(shapely.polygons(ring), common)
        area = shapely.area(touched)
        keep = area >= min(_MIN_CONTACT * pad_area, 0.5 * common.area)
        # The two pad centres coincide where the centre of mass's foot is the outline's point.
        _, first = np.unique(np.round(np.column_stack([centre / diagonal, zz]), 6), axis=0, return_index=True)
        keep &= np.isin(np.arange(len(keep)), first)
        if not keep.any():
            continue
        tcp = centre[keep] @ frame + mid * y
        # The contacts: the middle of what the pad touches (its centre may hang over an edge).
        touched = touched[keep]
        middle = shapely.centroid(touched)
        outside = ~shapely.contains(touched, middle)
        middle[outside] = shapely.point_on_surface(touched[outside])
        touch = shapely.get_coordinates(middle) @ frame + mid * y
        arm = com - tcp
        lever = np.abs(np.cross(arm, -up) @ y)
        off = np.linalg.norm(arm - np.outer(arm @ y, y), axis=1)
        quality = area[keep] / pad_area - lever / diagonal - off / diagonal
        found.append((tcp, y, zz[keep], width, quality, touch))
    grasps = []
    if found:
        best = sorted(((q, k, i) for k, f in enumerate(found) for i, q in enumerate(f[4])), reverse=True)
        for q, k, i in best[:_MAX_CANDIDATES]:
            tcp, y, z, width, _, touch = found[k]
            contacts = np.array([touch[i] + y * width / 2.0, touch[i] - y * width / 2.0])
            grasps.append(Grasp(gripper.name, ToolKind.PARALLEL, contacts, z[i], width, _frame(y, z[i], tcp[i]), q))
    grasps += _shafts(part, gripper, com, up)
    if grasps:
        return grasps, ""
    if too_wide:
        return [], "wider than the stroke"
    return [], f"no opposing faces the {gripper.name}'s pads can hold"


def _shafts(part: Part, gripper: ParallelGripper, com: np.ndarray, up: np.ndarray) -> list[Grasp]:
    """Parallel grasps across shaft cylinders (line contacts along the axis)."""
    out = []
    diagonal = max(part.diagonal, 1e-12)
    pad_area = gripper.pad_width * gripper.pad_length
    shafts = sorted((f for f in part.faces if f.surface is SurfaceType.CYLINDER and f.is_hole is False
                     and np.isfinite(f.radius)), key=lambda f: -f.area)[:_MAX_PLANES // 3]
    normals = np.asarray(part.mesh.face_normals)
    corners = part.vertices[part.triangles]
    middles = corners.mean(axis=1)
    spread = np.linalg.norm(corners - middles[:, None], axis=2).max(axis=1)
    for f in shafts:
        width = 2.0 * f.radius
        if not gripper.stroke[0] <= width <= gripper.stroke[1]:
            continue
        a = f.direction / np.linalg.norm(f.direction)
        along = (part.vertices[np.unique(part.triangles[f.triangles[0]:f.triangles[1]])] - f.origin) @ a
        lo, hi = float(along.min()), float(along.max())
        if hi - lo <= 0:
            continue
        # What a pad on this shaft may rest on instead: triangles within a tenth of the radius
        # past it (beyond that the grasp is refused anyway) and a pad's reach along the axis.
        rel = middles - f.origin
        t_along = rel @ a
        off = np.linalg.norm(rel - np.outer(t_along, a), axis=1)
        pad_reach = float(np.hypot(gripper.pad_width, gripper.pad_length))
        subset = np.flatnonzero((off - spread <= 1.1 * f.radius + 1e-9) & (t_along + spread >= lo - pad_reach)
                                & (t_along - spread <= hi + pad_reach))
        search = (part.triangles[subset], middles[subset], spread[subset])
        u, v = plane_frame(a)
        for angle in np.arange(4) * (np.pi / 4):
            y = np.cos(angle) * u + np.sin(angle) * v
            for z in (_cross(a, y), -_cross(a, y), -a, a):
                x = _cross(y, z)
                # The pad's extent along the axis, and where its centre can sit.
                reach = abs(x @ a) * gripper.pad_width + abs(z @ a) * gripper.pad_length
                if abs(z @ a) > 0.5:  # end-on: the pad tip a quarter of its length over the end
                    start = lo if z @ a > 0 else hi
                    centre = start + np.sign(z @ a) * (0.25 * gripper.pad_length - gripper.pad_length / 2.0)
                    centre = float(np.clip(centre, lo - reach / 2.0, hi + reach / 2.0))
                else:
                    centre = float(np.clip((com - f.origin) @ a, lo, hi))
                covered = min(centre + reach / 2.0, hi) - max(centre - reach / 2.0, lo)
                if covered < min(_MIN_CONTACT * reach, 0.5 * (hi - lo)):
                    continue
                # A line contact: its band where the pad is within a hundredth of r of the shaft.
                # The contacts: mid-way along the stretch of the shaft under the pads.
                touch = 0.5 * (min(centre + reach / 2.0, hi) + max(centre - reach / 2.0, lo))
                out.append((f.origin + a * centre, f.origin + a * touch, y, z,
                            min(covered * 0.28 * f.radius / pad_area, 1.0), f.radius, f.triangles, search))
    if not out:
        return []
    grasps = []
    rests: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
    for tcp_k, touch_k, y_k, z_k, share_k, radius_k, (lo_t, hi_t), spheres in out:
        # The facets of a meshed shaft lie inside its nominal radius: the pads close onto the
        # facet the jaw axis meets (the one whose normal is closest to it) on either side.
        facet = normals[lo_t:hi_t]
        corner = part.vertices[part.triangles[lo_t:hi_t, 0]]
        contacts = []
        for sign in (1.0, -1.0):
            k = int(np.argmax(facet @ (sign * y_k)))
            nominal = touch_k + sign * y_k * radius_k
            contacts.append(nominal - ((nominal - corner[k]) @ facet[k]) / (y_k @ facet[k]) * y_k)
            # A patch that is only an arc (a fillet) has no surface opposite: its nearest facet
            # lies far off the nominal point, or leans out of the friction cone.
            if (np.linalg.norm(contacts[-1] - nominal) > 0.1 * radius_k
                    or sign * (facet[k] @ y_k) < np.cos(np.arctan(gripper.friction))):
                break
        if len(contacts) < 2 or np.linalg.norm(contacts[-1] - (touch_k - y_k * radius_k)) > 0.1 * radius_k:
            continue
        # Where the pad's flat face covers facets that lean away from the jaw axis (the axis
        # meets one facet off its middle, the pad spans several), their ridges stand further
        # out than the facet the axis meets: each pad rests on the outermost point under it.
        x_k = _cross(y_k, z_k)
        # A shaft's footprint is the same for opposite approaches (the prism is symmetric in x and z).
        key = (lo_t, tuple(np.round(tcp_k, 9)), tuple(np.round(y_k, 9)),
               tuple(np.round(x_k * np.sign(x_k[np.argmax(np.abs(x_k))]), 9)))
        if key not in rests:
            rests[key] = tuple(_outermost(part, tcp_k, x_k, sign * y_k, z_k, gripper.pad_width, gripper.pad_length,
                                          c, spheres) for sign, c in ((1.0, contacts[0]), (-1.0, contacts[1])))
        plus, minus = rests[key]
        # Anything standing out further than a facet under the pad (a clip, a flange) is no
        # line contact on the shaft: the pad would rest on it.
        if max(float((plus - contacts[0]) @ y_k), float((contacts[1] - minus) @ y_k)) > 0.1 * radius_k:
            continue
        width = float((plus - minus) @ y_k)
        if not gripper.stroke[0] <= width <= gripper.stroke[1] or width <= 0:
            continue
        centre = tcp_k + y_k * ((0.5 * (plus + minus) - touch_k) @ y_k)
        grasps.append(Grasp(gripper.name, ToolKind.PARALLEL, np.array([plus, minus]), z_k, width,
                            _frame(y_k, z_k, centre), _quality(share_k, centre, y_k, com, diagonal, up)))
    return grasps


def _outermost(part: Part, centre: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray, width: float,
               length: float, fallback: np.ndarray, spheres: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """The point of `part`'s surface furthest along unit `y` within the pad's footprint: the
    prism ``|(p - centre) @ x| <= width / 2``, ``|(p - centre) @ z| <= length / 2`` (a pad of
    that size facing ``-y``), on the ``+y`` side of `centre`; `fallback` (3,) where no surface
    lies there further out. `spheres` are the part's triangles to search (t, 3) int, their
    centroids (t, 3) and the radii (t,) of their bounding spheres, so that only the triangles
    near the prism are clipped.

    A linear function's maximum over a triangle clipped to the prism lies at a corner of the
    clipped polygon: a triangle corner inside the prism, an edge crossing a side of the prism,
    or a vertical edge of the prism crossing the triangle. All three are found exactly.
    """
    # A shoulder exactly at the pad's edge touches it along a line and bears nothing: the
    # footprint is taken a hair inside its edges.
    hu, hl = width / 2.0 * (1.0 - 1e-4), length / 2.0 * (1.0 - 1e-4)
    triangles, centres, radii = spheres
    rel = centres - centre
    near = (np.abs(rel @ x) <= hu + radii) & (np.abs(rel @ z) <= hl + radii) & (rel @ y > -radii)
    if not near.any():
        return fallback
    corners = part.vertices[triangles[near]] - centre  # (k, 3, 3)
    pts = np.stack([corners @ x, corners @ z, corners @ y], axis=-1)  # (k, 3 corners, (u, w, h))
    best_h = float((fallback - centre) @ y)
    found = [pts.reshape(-1, 3)]
    # Edges crossing the prism's four sides.
    a, b = pts, np.roll(pts, -1, axis=1)
    for axis, bound in ((0, hu), (0, -hu), (1, hl), (1, -hl)):
        da = a[..., axis] - bound
        db = b[..., axis] - bound
        cross = (da * db) < 0
        if cross.any():
            t = (da[cross] / (da[cross] - db[cross]))[:, None]
            found.append(a[cross] + t * (b[cross] - a[cross]))
    # The prism's vertical edges through the triangles (in the footprint's plane, a corner of
    # the footprint inside the projected triangle; its height from the triangle's plane).
    p0, p1, p2 = pts[:, 0], pts[:, 1], pts[:, 2]
    e1, e2 = p1 - p0, p2 - p0
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    ok = np.abs(det) > 1e-15

    def heights(cu: float, cw: float) -> tuple[np.ndarray, np.ndarray]:
        """The surface's heights above the footprint point (cu, cw), and the triangles (rows
        of `pts`) they lie on."""
        ru, rw = cu - p0[ok, 0], cw - p0[ok, 1]
        s1 = (ru * e2[ok, 1] - rw * e2[ok, 0]) / det[ok]
        s2 = (e1[ok, 0] * rw - e1[ok, 1] * ru) / det[ok]
        # Barycentric within a hair: a point on an edge belongs to both triangles beside it.
        inside = (s1 >= -1e-9) & (s2 >= -1e-9) & (s1 + s2 <= 1.0 + 1e-9)
        rows = np.flatnonzero(ok)[inside]
        return p0[rows, 2] + s1[inside] * e1[rows, 2] + s2[inside] * e2[rows, 2], rows

    for cu, cw in ((hu, hl), (hu, -hl), (-hu, hl), (-hu, -hl)):
        height, _ = heights(cu, cw)
        found.append(np.column_stack([np.full(len(height), cu), np.full(len(height), cw), height]))
    cand = np.vstack(found)
    eps = 1e-9 * max(width, length)  # the crossings lie on the prism's sides, give or take rounding
    keep = (np.abs(cand[:, 0]) <= hu + eps) & (np.abs(cand[:, 1]) <= hl + eps)
    if not keep.any():
        return fallback
    cand = cand[keep]
    top = float(cand[:, 2].max())
    if top <= best_h:
        return fallback
    # The pad meets a whole ridge or face at that height, and its extreme points are often a
    # rim's corners, next to the end face, 90 degrees off the jaw axis: the contact is the
    # middle of what the pad meets, where the surface reaches the top there.
    tied = cand[cand[:, 2] >= top - eps]
    mid = tied[:, :2].mean(axis=0)
    height, rows = heights(*mid)
    if not np.any(height >= top - eps):
        mid = tied[int(np.argmin(np.linalg.norm(tied[:, :2] - mid, axis=1))), :2]
        height, rows = heights(*mid)
    point = np.array([mid[0], mid[1], top])
    rows = rows[height >= top - eps]
    if len(rows) == 0:
        return centre + point[0] * x + point[1] * z + point[2] * y
    # On a ridge the pad bears on both facets beside it, the closing axis inside their normals'
    # cone; the contact goes a hair into the facet that faces the pad most squarely, so the
    # facet under it is the one that bears (the other may lie outside the friction cone).
    normals = np.cross(corners[rows, 1] - corners[rows, 0], corners[rows, 2] - corners[rows, 0])
    facing = (normals @ y) / np.maximum(np.linalg.norm(normals, axis=1), 1e-300)
    inward = pts[rows[int(np.argmax(facing))]].mean(axis=0) - point
    step = min(1e-6 * max(width, length), 0.5 * float(np.linalg.norm(inward)))
    point = point + step * inward / max(float(np.linalg.norm(inward)), 1e-300)
    return centre + point[0] * x + point[1] * z + point[2] * y


def _suction(part: Part, cup: SuctionCup, com: np.ndarray, up: np.ndarray):
    """Suction grasps of `part` (faces filled in) and the reason when there are none."""
    radius = cup.diameter / 2.0
    disc = np.pi * (cup.diameter / 2.0) ** 2
    diagonal = max(part.diagonal, 1e-12)
    corners = part.vertices[part.triangles]
    out = []
    for f in part.faces:
        if f.surface is not SurfaceType.PLANE or f.area < max(cup.min_flat_area, disc):
            continue
        n = f.direction / np.linalg.norm(f.direction)
        frame = plane_frame(n)
        outline = triangle_outline(corners[f.triangles[0]:f.triangles[1]], frame)
        if outline.is_empty or outline.area < disc:
            continue
        polygons = [outline] if outline.geom_type == "Polygon" else list(outline.geoms)
        level = float(f.origin @ n)
        centres = [np.asarray(polylabel(p, tolerance=0.01 * radius).coords[0]) for p in polygons if p.area >= disc]
        centres.append(frame @ com)
        # Where the disc cannot sit on the mass's foot (a ring's hole), also the nearest place it
        # can: on a recessed ring (a bearing in its bore) the pole of inaccessibility puts the
        # cup's holder against the bore's wall, and the lever is least there anyway. The 5 %
        # keeps the point inside the true offset where buffer's chords cut the hole's circle.
        seats = outline.buffer(-1.05 * radius)
        if not seats.is_empty and not seats.contains(shapely.Point(centres[-1])):
            near, _ = nearest_points(seats, shapely.Point(centres[-1]))
            centres.append(np.array([near.x, near.y]))
        for c in centres:
            point = shapely.Point(c)
            if not outline.contains(point) or outline.boundary.distance(point) < radius:
                continue
            tcp = frame.T @ c + level * n
            z = -n
            y = frame[0]
            out.append(Grasp(cup.name, ToolKind.SUCTION, tcp[None], z, 0.0, _frame(y, z, tcp),
                             _quality(1.0, tcp, n, com, diagonal, up)))
    if out:
        return out, ""
    return [], f"no flat face holds the {cup.diameter:g} mm cup"


def grasp_candidates(part: Part, cell: Cell, *, up=None, units: str = "mm", fastener: str = "") -> Candidates:
    """Every grasp the hands of `cell` offer on `part`, best first, before collision checks.

    Parameters
    ----------
    part : Part
        At its assembled pose; a part without plane or cylinder faces is segmented into
        mesh patches first.
    cell : Cell
        Its parallel grippers and suction cups (lengths in mm).
    up : (3,) float or None
        Against gravity, for the ranking; None ranks as if up were +z.
    units : str
        The part's length unit; the hands are scaled to it.
    fastener : str
        What the part is by its shape (:func:`glare.relations.fasteners.fastener_shapes`: "set
        screw", "bolt", ...), or empty: a cup holds only by suction and cannot undo a thread,
        so no cup takes a fastener, whatever its relations say.

    Returns
    -------
    Candidates
    """
    k = 1.0 / mm_per_unit(units)
    up = _GRAVITY_UP if up is None else np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    part = _faces(part)
    com, volume = _mass_point(part)
    mass_kg = volume * (mm_per_unit(units) * 1e-3) ** 3 * cell.density_kg_m3
    grasps, reasons = [], []
    for hand in cell.hands.values():
        if hand.kind in (ToolKind.SCREWDRIVER, ToolKind.SOCKET, ToolKind.HEX_KEY):
            continue
        if mass_kg > hand.payload_kg:
            reasons.append(f"heavier ({mass_kg:.2g} kg) than the {hand.name}'s payload")
            continue
        if fastener and hand.kind is ToolKind.SUCTION:
            reasons.append(f"the {hand.name} does not pull a {fastener} (a fastener by its shape: a thread holds it)")
            continue
        scaled = hand.scaled(k)
        found, reason = (_parallel(part, scaled, com, up) if hand.kind is ToolKind.PARALLEL
                         else _suction(part, scaled, com, up))
        grasps += sorted(found, key=lambda g: -g.quality)[:_MAX_CANDIDATES]
        if reason:
            reasons.append(reason)
    if not cell.hands or all(h.kind in (ToolKind.SCREWDRIVER, ToolKind.SOCKET, ToolKind.HEX_KEY)
                             for h in cell.hands.values()):
        reasons.append("the cell has no gripper or suction cup")
    return Candidates(tuple(sorted(grasps, key=lambda g: -g.quality)), tuple(reasons))


@dataclass(frozen=True)
class Hold:
    """Whether a step can be held, and how.

    Attributes
    ----------
    grasp : Grasp or None
        The best grasp whose hand stays clear, at the assembled pose.
    reason : str
        Why there is none ("no grasp: fingers hit X", "no grasp: wider than the stroke");
        empty with a grasp.
    blockers : tuple of str
        Parts in place the hand hit in the candidates tried: once they are gone, it may fit.
    directional : bool
        Whether another removal direction could find a grasp (some candidate failed only
        along the removal, or not every candidate was tried); False when none can in this state.
    """

    grasp: Grasp | None
    reason: str = ""
    blockers: tuple[str, ...] = ()
    directional: bool = False


def _piece(name: str) -> str:
    return "fingers" if name.startswith(("pad", "finger")) else "the cup" if name == "cup" else \
        "the bit" if name == "bit" else "the socket" if name.startswith("socket") else \
        "the key" if name == "key" else "the body"


@dataclass(frozen=True)
class _Prism:
    """A convex hand piece that is not a box (a socket's corner), for the collision checks."""

    name: str
    points: np.ndarray

    def corners(self, pose: np.ndarray | None = None) -> np.ndarray:
        return self.points if pose is None else self.points @ pose[:3, :3].T + pose[:3, 3]


class Holder:
    """Grasps of the parts of one assembly in one cell, cached per part, and the check that a
    hand holds a step (see the module docstring).

    Parameters
    ----------
    assembly : Assembly
    cell : Cell
    world : CollisionWorld
        The planner's collision world of `assembly`.
    up : (3,) float or None
        Against gravity (for the ranking).
    patched : mapping of str to Part, or None
        Parts of `assembly` without faces, by name, as
        :func:`~glare.relations.mesh_patches.segment_patches` segments them (the relations
        did already): their grasps start from these patches instead of segmenting again.
    cues : mapping of str to (Part, PartCues), or None
        What :func:`~glare.relations.extract_relations` found of each part (its ``cues``)
        at the tolerances of `world`: a part's fastener shapes are taken from there where
        it was matched as the grasps see it (the same faces), not found again.
    """

    def __init__(self, assembly: Assembly, cell: Cell, world: CollisionWorld, *, up=None, patched=None,
                 cues=None) -> None:
        self.assembly = assembly
        self.cell = cell
        self.world = world
        self.up = None if up is None else np.asarray(up, dtype=np.float64)
        self.scale = 1.0 / mm_per_unit(assembly.units)
        self.hands = {name: hand.scaled(self.scale) for name, hand in cell.hands.items()}
        self._candidates: dict[str, Candidates] = {}
        self._reach: dict[tuple, float] = {}
        self._statics: dict[tuple, tuple] = {}
        self._drivers: dict[tuple, Grasp | str] = {}
        self._sockets: dict[tuple, Grasp | str] = {}
        self._hexagons: dict[tuple[str, bool], Hexagon | None] = {}
        # A part without faces gets the patches _faces would segment: the same call's result.
        self._faces_of: dict[str, Part] = {name: part for name, part in (patched or {}).items()
                                           if not assembly.part(name).faces}
        self._cues = dict(cues or {})
        self._witness: dict[tuple, tuple] = {}
        self._last_mask: tuple = (None, 0)
        self._removals: dict[tuple, list] = {}
        #: (8, 3) corners of the assembly's bounding box
        self._corners = np.array(np.meshgrid(*assembly.bounds.T)).reshape(3, -1).T

    def candidates(self, part: str) -> Candidates:
        """The grasps `part` offers (built once), each with its contacts on the part's surface."""
        if part not in self._candidates:
            faced = self._faced(part)
            known = self._cues.get(part)
            shapes = known[1].fasteners if known is not None and known[0] is faced else \
                fastener_shapes(faced, self.world.tolerances)
            fastener = shapes[0].kind.value if shapes else ""
            found = grasp_candidates(faced, self.cell, up=self.up, units=self.assembly.units, fastener=fastener)
            if not fastener and any(g.kind is ToolKind.SUCTION for g in found.grasps):
                # A hexagon round it or in it is there to turn it: it is screwed in, and a cup
                # does not pull it (looked for only where a cup found a face: it takes a while).
                turned = [inner for inner in (False, True) if self._hexagon_of(part, inner) is not None]
                if turned:
                    what = "hexagon drive" if turned[0] else "hexagon"
                    found = Candidates(tuple(g for g in found.grasps if g.kind is not ToolKind.SUCTION),
                                       found.reasons + (f"no cup pulls a part with a {what} (it is turned in)",))
            self._candidates[part] = self._touching(part, found)
        return self._candidates[part]

    def _hexagon_of(self, part: str, inner: bool) -> Hexagon | None:
        """The hexagon round `part` (in it, `inner`: a drive), found once, or None."""
        if (part, inner) not in self._hexagons:
            self._hexagons[part, inner] = hexagon(self._faced(part), inner=inner)
        return self._hexagons[part, inner]

    def _faced(self, part: str) -> Part:
        """`part` with its faces (:func:`_faces`), segmented once for the grasps and both hexagons."""
        if part not in self._faces_of:
            self._faces_of[part] = _faces(self.assembly.part(part))
        return self._faces_of[part]

    def _touching(self, part: str, found: Candidates) -> Candidates:
        """`found` less the grasps whose contacts are off the part: flat pads closed on two faces
        that taper towards each other touch only the faces' widest edge, not the middles the
        pair's outline gives, and an outline's middle may lie over a hole. The hand would not
        hold the part where the plan says (``glare validate`` checks the contacts too)."""
        if not found.grasps:
            return found
        p = self.assembly.part(part)
        tolerance = max(10.0 * self.world.contact, 1e-3 * p.diagonal)
        contacts = np.concatenate([g.contacts for g in found.grasps])
        _, distance, _ = p.mesh.nearest.on_surface(contacts)
        counts = np.cumsum([0] + [len(g.contacts) for g in found.grasps])
        kept = tuple(g for g, lo, hi in zip(found.grasps, counts[:-1], counts[1:])
                     if float(np.max(distance[lo:hi])) <= tolerance)
        if len(kept) == len(found.grasps):
            return found
        reasons = found.reasons
        if not kept:
            reasons += ("the pads would touch only the edges of tapered faces",)
        return Candidates(kept, reasons)

    def _travel(self, parts, d: np.ndarray) -> float:
        """How far the hand rides with `parts` along `d`: until they have passed the far end of
        the whole assembly, so the hand (which may reach beyond the parts' shadow) has too, in
        any order the optimiser picks."""
        key = (tuple(parts), tuple(np.round(d, 9)))
        if key not in self._reach:
            near = min(float(np.min(self.assembly.part(p).vertices @ d)) for p in parts)
            self._reach[key] = max(float(np.max(self._corners @ d)) - near, 0.0) + self.world.contact
        return self._reach[key]

    def _boxes(self, grasp: Grasp):
        hand = self.hands[grasp.tool]
        if hand.kind is ToolKind.PARALLEL:
            return hand.boxes(hand.open_width(grasp.width)), hand.boxes(grasp.width)
        if hand.kind is ToolKind.SOCKET:
            pieces = hand.boxes(grasp.width) + tuple(_Prism(n, p) for n, p in hand.corner_prisms(grasp.width))
            return pieces, pieces
        boxes = hand.boxes(grasp.width) if hand.kind is ToolKind.HEX_KEY else hand.boxes()
        return boxes, boxes

    def _static(self, grasp: Grasp, part: str) -> list[tuple[np.ndarray, str, bool]]:
        """The hand of `grasp` on `part` before the part moves, as convex solids ``(points,
        piece, while the pads close)``: the closed hand at the grasp (the pads touch the held
        part, no more), the pads closing, and the approach from beyond the assembly with the
        jaws open. Built once per grasp."""
        key = (part, id(grasp))
        if key not in self._statics:
            pose = grasp.pose
            open_boxes, closed_boxes = self._boxes(grasp)
            # The hand comes in from beyond the assembly: far enough back along the approach
            # that no part lies ahead of its front.
            front = max(float(np.max(np.concatenate([b.corners()[:, 2] for b in open_boxes]))), 0.0)
            back_by = max(float(np.max((self._corners - pose[:3, 3]) @ -grasp.approach)) + front + self.world.contact,
                          0.0)
            shift = -grasp.approach * back_by
            solids = [(ConvexPiece(b.corners(pose)), b.name, False) for b in closed_boxes]
            if grasp.kind is ToolKind.PARALLEL:
                solids += [(ConvexPiece(np.vstack([o.corners(pose), c.corners(pose)])), o.name, True)
                           for o, c in zip(open_boxes[:2], closed_boxes[:2])]
            for box in open_boxes:
                at = box.corners(pose)
                solids.append((ConvexPiece(np.vstack([at + shift, at])), box.name, False))
            self._statics[key] = (grasp, solids)  # the grasp is kept so that its id stays its own
        return self._statics[key][1]

    def _removal(self, grasp: Grasp, parts: tuple, d: np.ndarray) -> list[tuple[ConvexPiece, str, bool]]:
        """The closed hand of `grasp` riding with `parts` along `d` past the far end of the
        assembly, as convex solids ``(piece, name, False)`` (built once per grasp and direction)."""
        key = (id(grasp), parts, tuple(np.round(d, 9)))
        if key not in self._removals:
            if len(self._removals) > 20000:
                self._removals.clear()
            _, closed_boxes = self._boxes(grasp)
            offset = d * self._travel(parts, d)
            self._removals[key] = [(ConvexPiece(np.vstack([at, at + offset])), box.name, False)
                                   for box in closed_boxes for at in (box.corners(grasp.pose),)]
        return self._removals[key]

    def _first_hit(self, key, solids, names: frozenset, mask: int, lead: str):
        """The first ``(piece, part)`` where `solids` meet a part of `names` (the pads closing
        skip the `lead` part they close on), or None; `mask` is `names` as bits of their
        world indices.

        Parts only leave while a plan is made, so in every subset of a state a part hit
        there that is still in place is the first hit again (the solids and the parts are
        tried in a fixed order), and a grasp clear there stays clear: both are kept per
        `key` with the state they were found in, and most queries cost no collision test at
        all. A state that is no such subset (the second plan of ``--up auto`` starts from
        the whole assembly again, the task's order is not the plan's) is checked afresh, so
        the answer never depends on what was asked before, or in which process.
        """
        known = self._witness.get(key)
        if known is not None:
            kind, value, found_in = known
            if not mask & ~found_in:
                if kind == "clear":
                    return None
                if value[1] in names:
                    return value
        for points, piece, closing in solids:
            wanted = names - {lead} if closing else names
            found = self.world.convex_hits([points], wanted, stop_at_first=True)
            if found:
                hit = (piece, found[0][1])
                self._witness[key] = ("hit", hit, mask)
                return hit
        self._witness[key] = ("clear", None, mask)
        return None

    def _mask(self, names) -> int:
        """`names` as an int with bit ``world.index[name]`` set for each (the last state's is kept)."""
        if self._last_mask[0] is not names:
            index = self.world.index
            self._last_mask = (names, sum(1 << index[n] for n in names))
        return self._last_mask[1]

    def _hits(self, grasp: Grasp, parts: tuple, d: np.ndarray, state) -> list[tuple[str, str]]:
        """Every ``(piece, part)`` where the hand of `grasp` holding `parts` meets a part of
        `state`: before the parts move (:meth:`_static`), then riding with them along `d`."""
        obstacles = set(state) - set(parts)
        everything = sorted(obstacles | set(parts))
        out = []
        for points, piece, closing in self._static(grasp, parts[0]):
            wanted = [n for n in everything if not (closing and n == parts[0])]
            out += [(piece, name) for _, name in self.world.convex_hits([points], wanted)]
        for points, piece, _ in self._removal(grasp, parts, d):
            out += [(piece, name) for _, name in self.world.convex_hits([points], sorted(obstacles))]
        return out

    def _blocked(self, grasp: Grasp, parts: tuple, d: np.ndarray, state: frozenset):
        """The first ``(piece, part)`` that keeps the hand of `grasp` from holding `parts`
        through their removal along `d` from `state` (None when it is clear), and whether it
        was met along the removal (else before the parts move, whatever the direction)."""
        mask = self._mask(state)
        own = sum(1 << self.world.index[p] for p in parts)
        hit = self._first_hit((id(grasp), parts), self._static(grasp, parts[0]), state | set(parts), mask | own,
                              parts[0])
        if hit is not None:
            return hit, False
        obstacles = state - set(parts)
        if obstacles:
            hit = self._first_hit((id(grasp), parts, tuple(np.round(d, 9))), self._removal(grasp, parts, d),
                                  obstacles, mask & ~own, parts[0])
        return hit, hit is not None

    def hold(self, parts, direction, state, *, twist: bool = False) -> Hold:
        """The best grasp that holds `parts` (the first one grasped) through their removal.

        Parameters
        ----------
        parts : sequence of str
            What the step moves: one part, or a group (grasped by its first part).
        direction : (3,) float
            Unit removal direction.
        state : iterable of str
            Parts in place (the moved ones among them are skipped).
        twist : bool
            The step twists a fastener out along `direction`: a socket over its hexagon, a key
            in its hexagon drive or else the screwdriver's bit on its head goes on along the
            axis, and holds it for the pull and put.

        Returns
        -------
        Hold
        """
        parts = tuple(parts)
        d = np.asarray(direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        state = frozenset(state)

        def hexagon_drives():
            found = [self._hexagon_grasp(parts[0], d, kind) for kind in (ToolKind.SOCKET, ToolKind.HEX_KEY)]
            # Why a socket or key did not fit a hexagon, where the part has one.
            unfit = [g.removeprefix("no grasp: ") for g in found if isinstance(g, str) and "mm across flats" in g]
            return [g for g in found if isinstance(g, Grasp)], unfit

        hits: list[tuple[str, str]] = []
        if twist:
            drives, unfit = hexagon_drives()
            # A hexagon takes the socket, a hexagon drive the key, any other drive the bit.
            for grasp in drives:
                hit, _ = self._blocked(grasp, parts, d, state)
                if hit is None:
                    return Hold(grasp)
                hits.append(hit)
            driver = next((h for h in self.hands.values() if isinstance(h, Screwdriver)), None)
            # A bit turns a slot or cross, not a hexagon: a head or drive with six flats that no
            # socket or key fits is not the bit's (its tip would only sit in it, round).
            hexagonal = [inner for inner in (False, True) if self._hexagon_of(parts[0], inner) is not None]
            if driver is None:
                grasp = "no grasp: the cell has no screwdriver for the twist"
            elif hexagonal:
                grasp = (f"no grasp: the {driver.name}'s bit does not turn {parts[0]}'s hexagon "
                         f"{'drive' if hexagonal[-1] else 'head'}")
            else:
                key = (parts[0], tuple(np.round(d, 9)))
                if key not in self._drivers:
                    self._drivers[key] = self._driver_grasp(parts[0], driver, d)
                grasp = self._drivers[key]
            if isinstance(grasp, Grasp):
                hit, _ = self._blocked(grasp, parts, d, state)
                if hit is None:
                    return Hold(grasp)
                hits.insert(0, hit)
            if hits:
                return Hold(None, _reason(hits), tuple(sorted({h[1] for h in hits} - set(parts))))
            return Hold(None, "; ".join([grasp] + unfit) if driver is not None else "no grasp: " + "; ".join(
                unfit or ["the cell has no screwdriver for the twist"]))
        found = self.candidates(parts[0])
        itself: list[tuple[str, str]] = []
        along = False
        # A last-resort hand's grasps come after every other hand's, with a budget of their own.
        for group in self._in_turn(found.grasps):
            checked, inside = len(hits), len(itself)
            for grasp in _ranked(group, d):
                if len(hits) - checked >= _MAX_CHECKS or len(itself) - inside >= _MAX_SELF_HITS:
                    break
                hit, on_removal = self._blocked(grasp, parts, d, state)
                if hit is None:
                    return Hold(grasp)
                if hit[1] in parts and not on_removal:
                    # The hand enters the part itself: no state clears it, so it spends no check
                    # (its verdict is kept, and the next removal skips it at no cost).
                    itself.append(hit)
                    continue
                hits.append(hit)
                along |= on_removal
        hits = hits or itself
        # Socket and key last: the gripper in hand needs no tool change. Their hexagons are
        # looked for only now (a plate's many faces take a while), when no gripper held it.
        drives, unfit = hexagon_drives()
        for grasp in drives:
            hit, on_removal = self._blocked(grasp, parts, d, state)
            if hit is None:
                return Hold(grasp)
            hits.append(hit)
            along |= on_removal
        if not hits:
            return Hold(None, "no grasp: " + ("; ".join(found.reasons + tuple(unfit)) or "no candidate was checked"))
        # A hexagon no socket or key fits says why the drives were no way out either.
        return Hold(None, "; ".join([_reason(hits)] + unfit), tuple(sorted({p for _, p in hits} - set(parts))), along)

    def _hexagon_grasp(self, part: str, d: np.ndarray, kind: ToolKind) -> Grasp | str:
        """The socket (`kind` SOCKET) or key (HEX_KEY) grasp of `part` leaving along `d`, once
        per part, direction and kind; or why there is none."""
        hand = next((h for h in self.hands.values() if h.kind is kind), None)
        if hand is None:
            return f"no grasp: the cell has no {kind}"
        key = (part, tuple(np.round(d, 9)), kind)
        if key not in self._sockets:
            found = self._hexagon_of(part, kind is ToolKind.HEX_KEY)
            if found is None:
                self._sockets[key] = f"no grasp: {part} has no hexagon"
            else:
                make = key_grasp if kind is ToolKind.HEX_KEY else socket_grasp
                self._sockets[key] = make(self.assembly.part(part), hand, d, scale=self.scale, found=found)
        return self._sockets[key]

    def feasible(self, parts, direction, state, *, twist: bool = False) -> list[Grasp]:
        """Every grasp that holds `parts` through their removal along `direction` from `state`,
        in the order :meth:`hold` tries them (its grasp first): what a cell tries in turn when
        the arm cannot reach the first. Arguments as for :meth:`hold`."""
        parts = tuple(parts)
        d = np.asarray(direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        state = frozenset(state)
        if twist:
            first = self.hold(parts, d, state, twist=True).grasp
            return [] if first is None else [first]
        drives = [self._hexagon_grasp(parts[0], d, kind) for kind in (ToolKind.SOCKET, ToolKind.HEX_KEY)]
        first, last = self._in_turn(self.candidates(parts[0]).grasps)
        tried = _ranked(first, d) + _ranked(last, d) + [g for g in drives if isinstance(g, Grasp)]
        return [g for g in tried if self._blocked(g, parts, d, state)[0] is None]

    def _in_turn(self, grasps) -> tuple[list[Grasp], list[Grasp]]:
        """`grasps` of the hands tried first, and those of the last-resort hands."""
        last = {n for n, h in self.hands.items() if getattr(h, "last_resort", False)}
        return [g for g in grasps if g.tool not in last], [g for g in grasps if g.tool in last]

    def blocking(self, grasp: Grasp, parts, direction, obstacles) -> tuple[str, ...]:
        """The parts of `obstacles` the hand of `grasp` meets holding `parts` through their
        removal along `direction` (what must be gone first), in name order."""
        d = np.asarray(direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        parts = tuple(parts)
        obstacles = set(obstacles) - set(parts)
        if not obstacles:
            return ()
        return tuple(sorted({p for _, p in self._hits(grasp, parts, d, obstacles) if p in obstacles}))

    def _driver_grasp(self, part: str, driver: Screwdriver, d: np.ndarray) -> Grasp | str:
        """The bit on the head of fastener `part`, which leaves along `d`: its tip on the axis
        line through the part's centroid, at the head's far end along `d`; the contact is the
        head's surface point nearest the tip (the rim of a socket, the middle of a hex head).
        Where that point lies beyond the bit's radius, the bit drives nothing there (a nut's
        bore, a socket wider than the bit): the reason, instead of a grasp."""
        mesh = self.assembly.part(part).mesh
        vertices = np.asarray(mesh.vertices)
        centre = vertices.mean(axis=0)
        tcp = centre + d * float(np.max((vertices - centre) @ d))
        contact = np.asarray(mesh.nearest.on_surface(tcp[None])[0])
        off = float(np.linalg.norm(contact[0] - tcp))
        if off > driver.bit_diameter / 2.0 + _BIT_PLAY_MM * self.scale + self.world.contact:
            units = self.assembly.units or "units"
            return (f"no grasp: the {driver.name}'s bit finds no drive on {part}'s head (its surface is "
                    f"{off:.3g} {units} off the axis, the bit {driver.bit_diameter / 2.0:.3g} {units})")
        z = -d
        y = plane_frame(z)[0]
        return Grasp(driver.name, ToolKind.SCREWDRIVER, contact, z, 0.0, _frame(y, z, tcp), 1.0)


def _ranked(grasps, d: np.ndarray) -> list[Grasp]:
    """`grasps` in the order to check them for a removal along `d`: those that come in from
    where the part goes (within 30 degrees: the robot reaches in from the free side) first,
    best quality first; then round-robin over the other approach directions, so the first
    few checked cover every way in and a hand blocked from one side does not hide the others."""
    ordered = sorted(grasps, key=lambda g: -g.quality)
    aligned = [g for g in ordered if float(g.approach @ -d) >= _ALIGNED]
    buckets: dict[tuple, list[Grasp]] = {}
    for g in ordered:
        if float(g.approach @ -d) < _ALIGNED:
            buckets.setdefault(tuple(np.round(g.approach, 1)), []).append(g)
    rest = sorted(buckets.values(), key=lambda b: -float(b[0].approach @ -d))
    out = aligned
    for k in range(max((len(b) for b in rest), default=0)):
        out += [b[k] for b in rest if k < len(b)]
    return out


def _reason(hits: list[tuple[str, str]]) -> str:
    """"no grasp: fingers hit X, Y" from (piece, part) pairs, most frequent piece first."""
    by_piece: dict[str, dict[str, int]] = {}
    for piece, part in hits:
        counts = by_piece.setdefault(_piece(piece), {})
        counts[part] = counts.get(part, 0) + 1
    order = sorted(by_piece, key=lambda p: -sum(by_piece[p].values()))
    phrases = []
    for piece in order[:2]:
        names = sorted(by_piece[piece], key=lambda n: (-by_piece[piece][n], n))[:3]
        verb = "hits" if piece.startswith("the ") else "hit"
        phrases.append(f"{piece} {verb} {', '.join(names)}")
    return "no grasp: " + "; ".join(phrases)


def plan_grasps(plan: Plan, holder: Holder) -> Plan:
    """`plan` with a grasp decided for every step that has none yet (group and module moves,
    the steps of subplans): each held against the parts in place at it, in the plan's order,
    and what its hand would meet of the parts removed before it added to its ``after``.

    Steps with a grasp or a ``grasp_reason`` are kept. ``executable`` is set (see
    :func:`executable`).
    """
    steps = []
    gone: list[str] = []
    for step in plan.steps:
        if step.grasp is None and not step.grasp_reason:
            state = [n for n in plan.parts if n not in set(gone)]
            twist = any(p.type is PrimitiveType.TWIST for p in step.primitives)
            hold = holder.hold(step.parts, step.direction, state, twist=twist)
            after = step.after
            if hold.grasp is not None:
                after = tuple(sorted(set(after) | set(holder.blocking(hold.grasp, step.parts, step.direction, gone))))
            step = replace(step, grasp=hold.grasp, grasp_reason=hold.reason, after=after)
        if step.subplan is not None:
            step = replace(step, subplan=plan_grasps(step.subplan, holder))
        steps.append(step)
        gone += list(step.parts)
    return executable(replace(plan, steps=tuple(steps), hands=tuple(holder.hands.values())))


def executable(plan: Plan) -> Plan:
    """`plan` with ``executable`` set: every part came out and every step has a grasp, but the
    fixture's, which stays clamped (its step says so in ``grasp_reason``)."""
    steps = tuple(replace(s, grasp_reason="the fixture: stays clamped in the cell")
                  if s.grasp is None and plan.fixture is not None and s.part == plan.fixture else s
                  for s in plan.steps)
    ok = plan.success and all(s.grasp is not None or s.part == plan.fixture for s in steps)
    return replace(plan, steps=steps, executable=ok)
