"""Training data for relation segmentation: labelled point samples of part pairs.

A sample is the stacked point clouds of two sides, side 0 (part ``a``) and side 1
(part ``b``, possibly merged with a neighbouring part ``c``). Every point has 7
channels: xyz normalised jointly to [-1, 1], the unit normal of its triangle, and the
side label (paper section 3.2). Two optional cross-part channels hold the distance to
the nearest point of the other side and the dot product with that point's normal.

Labels come from relation volumes: each true relation's contact region is thickened
(congruent: the overlap polygon in its plane; concentric/screwed: the cylindrical band
of the axial interval and the radius) and every point of an involved part inside it
gets the relation's class. The paper's ISO 2768 augmentation moves each part of a pair
by the class bound, plus and minus, along its relation: 4 classes x 2 parts x 2 signs
= 16 variants per pair.

Sampling and grouping indices of PointNet++ (farthest point sampling, ball query) are
computed here, once per sample, so that training needs neither. A variant moves one
side by at most ~1 % of the pair's extent, so it shares its base sample's indices:
a ball of radius r then groups points within r plus that shift, a deliberate
approximation that keeps the shards compact.

On disk (``glare.pairs/1``): ``dataset.json`` plus ``.npz`` shards per split; the
split is by assembly, never by pair, so no assembly leaks from train into test.
"""

from __future__ import annotations

import json
import logging
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import shapely
from scipy.spatial import cKDTree

from ..errors import InputError, MissingPathError
from ..model.assembly import Assembly, Part
from ..model.relation import Relation, RelationalModel, RelationType
from ..tolerances import ToleranceClass, tolerance

__all__ = [
    "CLASSES", "CLASS_OF", "TOLERANCE_GROUPS", "FORMAT",
    "SampleConfig", "PointSamples", "Pair",
    "sample_part", "relation_labels", "farthest_point_sample", "ball_query",
    "precompute_indices", "cross_part_features", "sample_pair", "augmentation_offsets",
    "candidate_pairs", "build_dataset", "PairDataset", "load_corpus_item", "corpus_folders",
]

log = logging.getLogger(__name__)

#: Point classes, in label order.
CLASSES = ("none", "congruent", "concentric", "screwed")
CLASS_OF = {RelationType.CONGRUENT: 1, RelationType.CONCENTRIC: 2, RelationType.SCREWED: 3}
#: Group of a sample: the unmoved pair ("none"), the ISO 2768 class of its shift, a pair
#: with a neighbouring part merged into side 1, or a nearby pair without relations.
TOLERANCE_GROUPS = ("none", "f", "m", "c", "v", "merged", "negative")
FORMAT = "glare.pairs/1"


@dataclass(frozen=True, slots=True)
class SampleConfig:
    """How a pair is turned into points. Stored with the dataset and the model.

    Attributes
    ----------
    n_points : int
        Points per pair, half on each side.
    edge_fraction : float
        Share of a part's points placed on sharp edges (keeps small holes visible).
    edge_angle_deg : float
        Dihedral angle above which a mesh edge counts as sharp; above the facet angle
        of tessellated cylinders, below the 90° of a hole's rim.
    thickness : float
        Half-thickness of the relation volumes as a fraction of the smaller part's
        bounding-box diagonal.
    n_centres, radii, k : tuple
        PointNet++ set-abstraction levels: centres kept by farthest point sampling,
        ball radii in normalised units, neighbours per ball.
    crop : float or None
        Sample both sides only inside the overlap of their bounding boxes, grown by
        this fraction of the smaller side's diagonal. Every contact lies in that
        overlap, so nothing is lost, and a screw in a large plate gets its hole's wall
        sampled instead of the far plate (the paper samples whole parts; with 512
        points per part its small holes get almost none). None samples whole parts.
    """

    n_points: int = 1024
    edge_fraction: float = 0.25
    edge_angle_deg: float = 30.0
    thickness: float = 0.02
    n_centres: tuple[int, ...] = (256, 64, 16)
    radii: tuple[float, ...] = (0.1, 0.2, 0.4)
    k: tuple[int, ...] = (32, 32, 16)
    crop: float | None = 0.25

    def __post_init__(self) -> None:
        for name in ("n_centres", "radii", "k"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if self.n_points < 32 or self.n_points % 2:
            raise InputError(f"n_points must be an even number >= 32, got {self.n_points}")
        if not (len(self.n_centres) == len(self.radii) == len(self.k)) or not self.n_centres:
            raise InputError("n_centres, radii and k need one entry per set-abstraction level")
        sizes = (self.n_points, *self.n_centres)
        for level, (m, k) in enumerate(zip(self.n_centres, self.k)):
            if m > sizes[level] or k > sizes[level]:
                raise InputError(
                    f"level {level}: {m} centres / {k} neighbours from {sizes[level]} points; lower them"
                )
        if not 0.0 <= self.edge_fraction < 1.0:
            raise InputError(f"edge_fraction must lie in [0, 1), got {self.edge_fraction}")
        if not self.thickness > 0:
            raise InputError(f"thickness must be > 0, got {self.thickness}")

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict) -> "SampleConfig":
        known = {k: v for k, v in data.items() if k in cls.__dataclass_fields__}
        return cls(**known)


@dataclass(frozen=True, slots=True)
class PointSamples:
    """Points on one part.

    Attributes
    ----------
    points : (n, 3) float64
        World frame, assembly units.
    normals : (n, 3) float64
        Unit outward normals of the triangles the points lie on.
    triangles : (n,) int64
        Triangle index of each point in ``Part.triangles``.
    """

    points: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray


def _welded(part: Part):
    """Triangles re-indexed onto welded vertices: tessellations per B-rep face share no
    vertices, and without welding the sharp edges between faces would not be found."""
    scale = max(part.diagonal, 1e-12) * 1e-7
    _, inverse = np.unique(np.round(part.vertices / scale), axis=0, return_inverse=True)
    return inverse.reshape(-1)[part.triangles]


def _triangle_frames(part: Part) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    corners = part.vertices[part.triangles]                       # (m, 3, 3)
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    double_area = np.linalg.norm(cross, axis=1)
    normals = cross / np.maximum(double_area, 1e-300)[:, None]
    return corners, normals, 0.5 * double_area


def _sharp_edges(part: Part, normals: np.ndarray, angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Sharp edges as (e, 2) welded-vertex pairs with the (e, 2) triangles beside them."""
    tris = _welded(part)
    edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    owner = np.tile(np.arange(len(tris)), 3)
    key = np.sort(edges, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, owner = key[order], owner[order]
    same = np.all(key[1:] == key[:-1], axis=1)
    first = np.flatnonzero(same)                                  # manifold pairs (i, i + 1)
    tri_pairs = np.stack([owner[first], owner[first + 1]], axis=1)
    cos = np.einsum("ij,ij->i", normals[tri_pairs[:, 0]], normals[tri_pairs[:, 1]])
    sharp = cos < math.cos(math.radians(angle_deg))
    return key[first][sharp], tri_pairs[sharp]


def _in_box(points: np.ndarray, box: np.ndarray | None) -> np.ndarray:
    if box is None:
        return np.ones(len(points), bool)
    return np.all((points >= box[0]) & (points <= box[1]), axis=1)


def _draw(weights: np.ndarray, n: int, rng: np.random.Generator, place, box: np.ndarray | None,
          lo: np.ndarray, hi: np.ndarray):
    """`n` samples of elements drawn by weight and placed by ``place(index, k)``; inside
    `box` only, among the elements whose bounds (`lo`, `hi`: (e, 3)) touch it, by
    rejection with a growing batch (a box may cover a sliver of a big triangle).
    Returns (points, element index) or None when nothing falls inside."""
    if box is not None:
        touching = np.all((lo <= box[1]) & (hi >= box[0]), axis=1)
        weights = np.where(touching, weights, 0.0)
    if not weights.sum() > 0:
        return None
    cum = np.cumsum(weights)
    kept_p, kept_i, have = [], [], 0
    batch = n
    for _ in range(8):
        idx = np.minimum(np.searchsorted(cum, rng.random(batch) * cum[-1], side="right"), len(cum) - 1)
        pts = place(idx, batch)
        inside = _in_box(pts, box)
        kept_p.append(pts[inside])
        kept_i.append(idx[inside])
        have += int(inside.sum())
        if have >= n:
            break
        batch = min(batch * 4, 1 << 20)
    if have == 0:
        return None
    pts, idx = np.concatenate(kept_p), np.concatenate(kept_i)
    pick = np.arange(n) if have >= n else rng.integers(0, have, n)   # repeat points of a tiny crop
    return pts[pick], idx[pick]


def sample_part(part: Part, n: int, rng: np.random.Generator, *, edge_fraction: float = 0.25,
                edge_angle_deg: float = 30.0, box: np.ndarray | None = None) -> PointSamples:
    """Area-uniform points plus points on sharp edges of one part.

    Parameters
    ----------
    part : Part
    n : int
        Number of points.
    rng : numpy.random.Generator
    edge_fraction : float
        Share of the `n` points on sharp edges, length-uniform; 0 when the part has none.
    edge_angle_deg : float
        Dihedral angle above which an edge is sharp.
    box : (2, 3) float, optional
        Sample only inside this axis-aligned box (min and max corners, world frame).
        When the part's surface misses the box, the whole part is sampled.

    Returns
    -------
    PointSamples
        `n` points; an edge point takes the normal of one of its two triangles at random.
    """
    corners, normals, areas = _triangle_frames(part)
    if not areas.sum() > 0:
        raise InputError(f"part {part.name!r} has zero surface area; it cannot be sampled")

    def on_triangles(tri, k):
        u, v = rng.random((2, k))
        flip = u + v > 1.0                                        # fold into the triangle
        u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
        c = corners[tri]
        return c[:, 0] + u[:, None] * (c[:, 1] - c[:, 0]) + v[:, None] * (c[:, 2] - c[:, 0])

    edge = None
    if edge_fraction > 0:
        edges, tri_pairs = _sharp_edges(part, normals, edge_angle_deg)
        if len(edges):
            # Welded ids index rounded unique vertices, so positions come from the triangles.
            start, stop = _edge_positions(part, tri_pairs, edges)
            edge = _draw(np.linalg.norm(stop - start, axis=1), int(round(n * edge_fraction)), rng,
                         lambda e, k: start[e] + rng.random(k)[:, None] * (stop[e] - start[e]), box,
                         np.minimum(start, stop), np.maximum(start, stop))
    n_edge = 0 if edge is None else len(edge[0])
    area = _draw(areas, n - n_edge, rng, on_triangles, box, corners.min(axis=1), corners.max(axis=1))
    if area is None:
        if box is not None:
            return sample_part(part, n, rng, edge_fraction=edge_fraction, edge_angle_deg=edge_angle_deg)
        raise InputError(f"part {part.name!r} could not be sampled")
    points, tri = area
    if edge is not None:
        edge_points, edge_index = edge
        edge_tri = tri_pairs[edge_index, rng.integers(0, 2, len(edge_index))]
        points, tri = np.concatenate([points, edge_points]), np.concatenate([tri, edge_tri])
    return PointSamples(points=points, normals=normals[tri], triangles=tri.astype(np.int64))


def _edge_positions(part: Part, tri_pairs: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions of welded edge endpoints, read from the first adjacent triangle."""
    welded = _welded(part)
    tri = tri_pairs[:, 0]
    local = welded[tri]                                           # (e, 3) welded ids of the triangle
    raw = part.triangles[tri]                                     # (e, 3) original vertex ids
    out = []
    for end in (0, 1):
        slot = np.argmax(local == edges[:, end][:, None], axis=1)
        out.append(part.vertices[raw[np.arange(len(tri)), slot]])
    return out[0], out[1]


def _basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


def _face_mask(relation: Relation, side_names: np.ndarray, face_ids: np.ndarray) -> np.ndarray:
    mask = np.zeros(len(face_ids), bool)
    for name, faces in zip(relation.parts, relation.faces):
        if faces:
            mask |= (side_names == name) & np.isin(face_ids, faces)
    return mask


def relation_labels(points: np.ndarray, normals: np.ndarray, point_parts: np.ndarray, face_ids: np.ndarray,
                    relations: Iterable[Relation], thickness: float,
                    parts: dict[str, Part] | None = None) -> np.ndarray:
    """Label points by the thickened contact regions of true relations.

    Parameters
    ----------
    points : (n, 3) float
        World frame.
    normals : (n, 3) float
        Unit normals of the points.
    point_parts : (n,) str
        Name of the part each point lies on; a relation labels only its own two parts.
    face_ids : (n,) int
        Face id of each point's triangle (-1 unknown).
    relations : iterable of Relation
    thickness : float
        Half-thickness of every volume (assembly units). Radially it is capped at half
        the radius so that a small pin's band does not swallow its axis.
    parts : dict of str to Part, optional
        The parts, for relations that carry neither a region nor faces: their contact
        region is then found on dense samples of both parts (see Notes).

    Returns
    -------
    (n,) int8
        Class index into :data:`CLASSES`. Where volumes overlap, axial classes win over
        congruent: they are the smaller, rarer features.

    Notes
    -----
    The volume of a relation is, in order of preference: its region (congruent: the
    overlap polygon thickened along the normal; axial: the band of the radius over the
    axial interval); its faces on both parts near the plane; or, for a relation with
    only an origin and a direction, the points of each part that face the other part's
    surface: congruent, parallel to the plane within `thickness` with a facing point of
    the other part at the same place in the plane; axial, on a surface around the axis
    with a point of the other part at the same radius and axial position.
    """
    points = np.asarray(points, dtype=np.float64)
    labels = np.zeros(len(points), np.int8)
    ordered = sorted(relations, key=lambda r: CLASS_OF[r.type])
    dense_cache: dict = {}
    for relation in ordered:
        involved = np.isin(point_parts, relation.parts)
        inside = _inside_volume(points, relation, thickness)
        if inside is None and any(relation.faces):
            inside = _face_mask(relation, point_parts, face_ids) & _near_plane_or_axis(points, relation, thickness)
        if inside is None and parts is not None:
            inside = _facing_mask(points, normals, point_parts, relation, parts, thickness, dense_cache)
        if inside is None:
            log.warning("relation %s-%s has no region, faces or parts; its points stay unlabelled", *relation.parts)
            continue
        labels[inside & involved] = CLASS_OF[relation.type]
    return labels


_FIT_GAP = 0.5                               # radial gap of a clearance fit still labelled, units
_FACING_COS = math.cos(math.radians(20.0))   # a contact surface's normals lie within 20° of the relation's


_DENSE = 20000                               # samples per part standing in for its surface


def _dense_samples(part: Part, cache: dict) -> PointSamples:
    if part.name not in cache:
        cache[part.name] = sample_part(part, _DENSE, np.random.default_rng(0), edge_fraction=0.0)
    return cache[part.name]


def _facing_mask(points: np.ndarray, normals: np.ndarray, point_parts: np.ndarray, relation: Relation,
                 parts: dict[str, Part], thickness: float, dense_cache: dict) -> np.ndarray:
    origin, direction = relation.origin, relation.direction
    u, v = _basis(direction)
    inside = np.zeros(len(points), bool)
    for name, other in (relation.parts, relation.parts[::-1]):
        mine = np.flatnonzero(point_parts == name)
        if not len(mine):
            continue
        dense = _dense_samples(parts[other], dense_cache)
        spacing = math.sqrt(parts[other].mesh.area / _DENSE)
        reach = spacing + thickness
        coords_mine = _contact_coords(points[mine], normals[mine], origin, direction, u, v, relation, thickness, reach)
        coords_other = _contact_coords(dense.points, dense.normals, origin, direction, u, v, relation, thickness, reach)
        ok_mine, ok_other = np.isfinite(coords_mine[:, 0]), np.isfinite(coords_other[:, 0])
        if not ok_mine.any() or not ok_other.any():
            continue
        tree = cKDTree(coords_other[ok_other])
        dist, _ = tree.query(coords_mine[ok_mine], distance_upper_bound=reach)
        hit = np.zeros(len(mine), bool)
        hit[np.flatnonzero(ok_mine)[np.isfinite(dist)]] = True
        inside[mine[hit]] = True
    return inside


def _contact_coords(points, normals, origin, direction, u, v, relation: Relation, thickness: float,
                    reach: float) -> np.ndarray:
    """2D coordinates in which facing points of a contact coincide; NaN for points that
    cannot take part (wrong orientation, off the plane)."""
    rel = points - origin
    along = rel @ direction
    cos = normals @ direction
    out = np.full((len(points), 2), np.nan)
    if relation.type is RelationType.CONGRUENT:
        ok = (np.abs(cos) >= _FACING_COS) & (np.abs(along) <= thickness)
        out[ok] = np.stack([rel[ok] @ u, rel[ok] @ v], axis=1)
    else:
        radial = np.linalg.norm(rel - along[:, None] * direction, axis=1)
        ok = np.abs(cos) <= math.sin(math.radians(20.0))
        # Radii are scaled so that within `reach` they may differ by the thickness plus a
        # fit clearance of 0.5 units (a pin in a clearance hole) while the axial
        # positions must agree to the sample spacing.
        out[ok] = np.stack([along[ok], radial[ok] * reach / (thickness + _FIT_GAP)], axis=1)
    return out


def _near_plane_or_axis(points: np.ndarray, relation: Relation, thickness: float) -> np.ndarray:
    """(n,) bool: congruent, within `thickness` of the contact plane; axial, every point (its
    cylindrical faces already place it, and a relation without a region carries no radius)."""
    if relation.is_axial:
        return np.ones(len(points), bool)
    return np.abs((points - relation.origin) @ relation.direction) <= thickness


def _inside_volume(points: np.ndarray, relation: Relation, thickness: float) -> np.ndarray | None:
    """Mask of points inside the relation volume; None when the relation has no region."""
    region = relation.region
    origin, direction = relation.origin, relation.direction
    rel = points - origin
    along = rel @ direction
    if relation.type is RelationType.CONGRUENT:
        if region is None or region.polygon is None or len(region.polygon) < 3:
            return None
        u, v = _basis(direction)
        poly = region.polygon - origin
        outline = shapely.Polygon(np.stack([poly @ u, poly @ v], axis=1)).buffer(thickness)
        near = np.abs(along - float(np.mean(poly @ direction))) <= thickness
        inside = np.zeros(len(points), bool)
        if near.any():
            inside[near] = shapely.contains_xy(outline, rel[near] @ u, rel[near] @ v)
        return inside
    if region is None or region.interval is None or not np.isfinite(region.radius):
        return None
    lo, hi = region.interval
    radial = np.linalg.norm(rel - along[:, None] * direction, axis=1)
    band = min(thickness, 0.5 * region.radius)
    gap = max(relation.clearance, 0.0)
    return ((along >= min(lo, hi) - thickness) & (along <= max(lo, hi) + thickness)
            & (radial >= region.radius - band) & (radial <= region.radius + gap + band))


def farthest_point_sample(xyz: np.ndarray, m: int) -> np.ndarray:
    """Indices of `m` points chosen by iterative farthest point sampling from point 0.

    Parameters
    ----------
    xyz : (n, 3) float
    m : int

    Returns
    -------
    (m,) int64
    """
    chosen = np.empty(m, np.int64)
    chosen[0] = 0
    dist = np.einsum("ij,ij->i", xyz - xyz[0], xyz - xyz[0])
    for i in range(1, m):
        j = int(np.argmax(dist))
        chosen[i] = j
        d = xyz - xyz[j]
        np.minimum(dist, np.einsum("ij,ij->i", d, d), out=dist)
    return chosen


def ball_query(xyz: np.ndarray, centres: np.ndarray, radius: float, k: int) -> np.ndarray:
    """The first `k` points (in index order) within `radius` of each centre.

    Balls with fewer points repeat their first one, as in PointNet++. Every centre is
    one of `xyz`, so no ball is empty.

    Parameters
    ----------
    xyz : (n, 3) float
    centres : (m, 3) float
    radius : float
    k : int

    Returns
    -------
    (m, k) int64
    """
    d2 = ((centres[:, None, :] - xyz[None, :, :]) ** 2).sum(axis=2)
    within = d2 <= radius * radius
    order = np.argsort(~within, axis=1, kind="stable")[:, :k]
    count = within.sum(axis=1)
    pad = np.arange(k)[None, :] >= count[:, None]
    return np.where(pad, order[:, :1], order)


def precompute_indices(xyz: np.ndarray, config: SampleConfig) -> list[tuple[np.ndarray, np.ndarray]]:
    """Farthest-point centres and ball groups for every set-abstraction level.

    Parameters
    ----------
    xyz : (n, 3) float
        Normalised coordinates.

    Returns
    -------
    list of ((m_l,) int16, (m_l, k_l) int16)
        Level l indexes the points of level l - 1 (level 0: the input points).
    """
    out = []
    current = xyz
    for m, radius, k in zip(config.n_centres, config.radii, config.k):
        centres = farthest_point_sample(current, m)
        groups = ball_query(current, current[centres], radius, k)
        out.append((centres.astype(np.int16), groups.astype(np.int16)))
        current = current[centres]
    return out


def cross_part_features(xyz: np.ndarray, normals: np.ndarray, side: np.ndarray) -> np.ndarray:
    """Distance to the other side and normal alignment with its nearest point.

    Parameters
    ----------
    xyz : (n, 3) float
        Normalised coordinates.
    normals : (n, 3) float
    side : (n,) int
        0 or 1.

    Returns
    -------
    (n, 2) float32
        Column 0: distance (normalised units, clipped to 2); column 1: dot product of the
        point's normal with the nearest other-side point's normal (-1 for facing surfaces).
    """
    out = np.zeros((len(xyz), 2), np.float32)
    for s in (0, 1):
        mine, other = np.flatnonzero(side == s), np.flatnonzero(side != s)
        if not len(mine) or not len(other):
            continue
        dist, nearest = cKDTree(xyz[other]).query(xyz[mine])
        out[mine, 0] = np.minimum(dist, 2.0)
        out[mine, 1] = np.einsum("ij,ij->i", normals[mine], normals[other[nearest]])
    return out


@dataclass(frozen=True)
class Pair:
    """One sampled part pair, ready for the network.

    Attributes
    ----------
    names : (tuple of str, tuple of str)
        Part names on side 0 and side 1.
    points : (n, 3) float64
        World frame.
    xyz : (n, 3) float32
        Normalised: ``(points - centre) / scale`` lies in [-1, 1].
    normals : (n, 3) float32
    side : (n,) int8
    part_names : (n,) str
        Part each point lies on.
    triangles : (n,) int64
        Triangle of each point in its part.
    face_ids : (n,) int64
        Face id of that triangle, -1 unknown.
    centre : (3,) float64
    scale : float
    indices : list of ((m_l,) int16, (m_l, k_l) int16)
        See :func:`precompute_indices`.
    labels : (n,) int8 or None
        Relation-volume labels when true relations were given.
    """

    names: tuple[tuple[str, ...], tuple[str, ...]]
    points: np.ndarray
    xyz: np.ndarray
    normals: np.ndarray
    side: np.ndarray
    part_names: np.ndarray
    triangles: np.ndarray
    face_ids: np.ndarray
    centre: np.ndarray
    scale: float
    indices: list = field(repr=False)
    labels: np.ndarray | None = None

    def features(self, cross: bool = False) -> np.ndarray:
        """(n, 7) float32 network input, or (n, 9) with the cross-part channels."""
        base = np.concatenate([self.xyz, self.normals, self.side[:, None].astype(np.float32)], axis=1)
        if not cross:
            return base.astype(np.float32)
        return np.concatenate([base, cross_part_features(self.xyz, self.normals, self.side)], axis=1).astype(np.float32)


def _split_counts(total: int, parts: Sequence[Part]) -> list[int]:
    """Points per part of one side, proportional to area, at least 8 each."""
    areas = np.array([p.mesh.area for p in parts], float)
    share = np.maximum(np.round(total * areas / areas.sum()).astype(int), min(8, total // len(parts)))
    share[np.argmax(share)] += total - share.sum()
    return share.tolist()


def _crop_box(sides: list[list[Part]], crop: float | None) -> np.ndarray | None:
    """(2, 3) overlap of the sides' bounding boxes grown by `crop` x the smaller diagonal;
    along an axis where the boxes do not overlap, the gap between them."""
    if crop is None:
        return None
    boxes = []
    for parts in sides:
        b = np.array([p.bounds for p in parts])
        boxes.append(np.array([b[:, 0].min(axis=0), b[:, 1].max(axis=0)]))
    margin = crop * min(float(np.linalg.norm(b[1] - b[0])) for b in boxes)
    lo = np.maximum(boxes[0][0], boxes[1][0])
    hi = np.minimum(boxes[0][1], boxes[1][1])
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    return np.array([lo - margin, hi + margin])


def sample_pair(assembly: Assembly, side_a: Sequence[str], side_b: Sequence[str], config: SampleConfig,
                rng: np.random.Generator, relations: Iterable[Relation] | None = None) -> Pair:
    """Sample, normalise, (optionally) label and index one pair of sides.

    Parameters
    ----------
    assembly : Assembly
    side_a, side_b : sequence of str
        Part names of side 0 and side 1 (usually one each; side 1 may add a neighbour).
    config : SampleConfig
    rng : numpy.random.Generator
    relations : iterable of Relation, optional
        True relations; those between the two sides label the points.

    Returns
    -------
    Pair
    """
    half = config.n_points // 2
    sides = [[assembly.part(n) for n in names] for names in (side_a, side_b)]
    box = _crop_box(sides, config.crop)
    chunks = []
    for side, parts in enumerate(sides):
        for part, count in zip(parts, _split_counts(half, parts)):
            s = sample_part(part, count, rng, edge_fraction=config.edge_fraction,
                            edge_angle_deg=config.edge_angle_deg, box=box)
            chunks.append((side, part, s))
    points = np.concatenate([c[2].points for c in chunks])
    normals = np.concatenate([c[2].normals for c in chunks])
    triangles = np.concatenate([c[2].triangles for c in chunks])
    side = np.concatenate([np.full(len(c[2].points), c[0], np.int8) for c in chunks])
    part_names = np.concatenate([np.full(len(c[2].points), c[1].name, dtype=object) for c in chunks])
    face_ids = np.concatenate([c[1].face_ids[c[2].triangles] for c in chunks])
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    scale = float(max((hi - lo).max() / 2.0, 1e-12))
    xyz = ((points - centre) / scale).astype(np.float32)
    labels = None
    if relations is not None:
        a_set, b_set = set(side_a), set(side_b)
        crossing = [r for r in relations if (r.parts[0] in a_set and r.parts[1] in b_set)
                    or (r.parts[0] in b_set and r.parts[1] in a_set)]
        smallest = min(assembly.part(n).diagonal for n in (*side_a, *side_b))
        parts = {n: assembly.part(n) for n in (*side_a, *side_b)}
        labels = relation_labels(points, normals, part_names, face_ids, crossing, config.thickness * smallest, parts)
    return Pair(
        names=(tuple(side_a), tuple(side_b)), points=points, xyz=xyz, normals=normals.astype(np.float32),
        side=side, part_names=part_names, triangles=triangles, face_ids=face_ids, centre=centre,
        scale=scale, indices=precompute_indices(xyz, config), labels=labels,
    )


def augmentation_offsets(assembly: Assembly, relations: Sequence[Relation], a: str, b: str,
                         rng: np.random.Generator) -> list[tuple[int, str, np.ndarray]]:
    """The 16 ISO 2768 shifts of a related pair (paper section 4.2).

    For each class f, m, c, v, each part (side 0 = `a`, side 1 = `b`) and each sign,
    the part moves by the class's upper bound for its characteristic length (the
    bounding-box diagonal) along the direction of one of the pair's relations (chosen
    at random when the pair has several).

    Returns
    -------
    list of (side, class, (3,) float)
        Side moved, ISO class letter, offset in world units.
    """
    if not relations:
        raise InputError(f"parts {a!r} and {b!r} have no relation to shift along")
    out = []
    for cls in ToleranceClass:
        for side, name in enumerate((a, b)):
            bound = tolerance(assembly.part(name).diagonal, cls)
            for sign in (1.0, -1.0):
                relation = relations[int(rng.integers(len(relations)))]
                out.append((side, cls.value, sign * bound * relation.direction))
    return out


def candidate_pairs(assembly: Assembly, margin: float | None = None) -> list[tuple[str, str]]:
    """Part pairs whose surfaces come closer than `margin` (a cheap vertex test).

    Parameters
    ----------
    margin : float, optional
        Assembly units; default 1 % of the assembly diagonal.

    Returns
    -------
    list of (str, str)
        In assembly order.
    """
    margin = 0.01 * assembly.diagonal if margin is None else margin
    parts = list(assembly.parts)
    bounds = np.array([p.bounds for p in parts])                  # (p, 2, 3)
    trees: dict[int, cKDTree] = {}
    out = []
    for i in range(len(parts)):
        for j in range(i + 1, len(parts)):
            if np.any(bounds[i, 0] > bounds[j, 1] + margin) or np.any(bounds[j, 0] > bounds[i, 1] + margin):
                continue
            for idx in (i, j):
                if idx not in trees:
                    trees[idx] = cKDTree(_dense_points(parts[idx]))
            dist, _ = trees[i].query(trees[j].data, distance_upper_bound=margin)
            if np.isfinite(dist).any():
                out.append((parts[i].name, parts[j].name))
    return out


def _dense_points(part: Part, n: int = 4000) -> np.ndarray:
    """Vertices plus area samples, so large triangles do not hide a contact."""
    samples = sample_part(part, n, np.random.default_rng(0), edge_fraction=0.0)
    return np.concatenate([part.vertices, samples.points])


def corpus_folders(source) -> list[Path]:
    """Assembly folders of a corpus (each holding ``relations.json``), sorted by name."""
    root = Path(source)
    if not root.is_dir():
        raise MissingPathError(f"corpus folder {root} does not exist; generate one with `glare generate -o {root}`")
    folders = sorted(p.parent for p in root.glob("*/relations.json"))
    if (root / "relations.json").is_file():
        folders = [root]
    if not folders:
        raise InputError(f"{root} holds no assembly folders with a relations.json (glare.relations/1)")
    return folders


def load_corpus_item(folder: Path) -> tuple[Assembly, RelationalModel]:
    """An assembly folder and its true relations.

    A single STEP file in the folder is preferred over the per-part meshes: its B-rep
    faces let extraction map points back to exact planes and cylinders.
    """
    from ..errors import RelationsFileError
    from ..io import load_assembly, read_relations

    folder = Path(folder)
    steps = sorted([*folder.glob("*.step"), *folder.glob("*.stp")])
    if len(steps) == 1:
        assembly = load_assembly(steps[0])
        try:
            return assembly, read_relations(folder / "relations.json", assembly)
        except RelationsFileError as exc:
            log.info("%s: STEP part names do not fit relations.json (%s); using the meshes", folder, exc)
    assembly = load_assembly(folder)
    return assembly, read_relations(folder / "relations.json", assembly)


# ---------------------------------------------------------------------------------------
# Dataset on disk


_BASE_KEYS = ("xyz", "normals", "side", "labels")


class _ShardWriter:
    def __init__(self, root: Path, split: str, config: SampleConfig, shard_size: int):
        self.root, self.split, self.config, self.shard_size = root, split, config, shard_size
        self.files: list[str] = []
        self.counts = np.zeros(len(CLASSES), np.int64)
        self.n_samples = 0
        self._reset()

    def _reset(self) -> None:
        self.base = {k: [] for k in _BASE_KEYS}
        self.idx: list[list] = []
        self.meta: list[str] = []
        self.samples = {"base": [], "side": [], "offset": [], "tol": [], "cross": []}

    def add(self, pair: Pair, assembly_name: str, variants: list[tuple[int, str, np.ndarray]],
            kind: str = "none") -> None:
        b = len(self.meta)
        self.base["xyz"].append(pair.xyz)
        self.base["normals"].append(pair.normals.astype(np.float16))
        self.base["side"].append(pair.side)
        self.base["labels"].append(pair.labels)
        self.idx.append(pair.indices)
        self.meta.append(f"{assembly_name}|{'+'.join(pair.names[0])}|{'+'.join(pair.names[1])}")
        rows = [(-1, kind, np.zeros(3))] + variants
        for side, cls, offset in rows:
            xyz = pair.xyz.copy()
            shift = (offset / pair.scale).astype(np.float32)
            if side >= 0:
                xyz[pair.side == side] += shift
            self.samples["base"].append(b)
            self.samples["side"].append(side)
            self.samples["offset"].append(shift)
            self.samples["tol"].append(TOLERANCE_GROUPS.index(cls))
            self.samples["cross"].append(cross_part_features(xyz, pair.normals, pair.side).astype(np.float16))
            self.counts += np.bincount(pair.labels, minlength=len(CLASSES))
            self.n_samples += 1
        if len(self.meta) >= self.shard_size:
            self.flush()

    def flush(self) -> None:
        if not self.meta:
            return
        arrays = {k: np.stack(v) for k, v in self.base.items()}
        for level in range(len(self.config.n_centres)):
            arrays[f"centres{level}"] = np.stack([i[level][0] for i in self.idx])
            arrays[f"groups{level}"] = np.stack([i[level][1] for i in self.idx])
        arrays["meta"] = np.array(self.meta)
        arrays["sample_base"] = np.array(self.samples["base"], np.int32)
        arrays["sample_side"] = np.array(self.samples["side"], np.int8)
        arrays["sample_offset"] = np.stack(self.samples["offset"]).astype(np.float32)
        arrays["sample_tol"] = np.array(self.samples["tol"], np.int8)
        arrays["sample_cross"] = np.stack(self.samples["cross"])
        name = f"{self.split}-{len(self.files):04d}.npz"
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=self.root)
        with os.fdopen(fd, "wb") as handle:
            np.savez_compressed(handle, **arrays)
        os.chmod(tmp, 0o644)               # mkstemp makes it private; shards are shared data
        os.replace(tmp, self.root / name)
        self.files.append(name)
        self._reset()


def _neighbour(model: RelationalModel, a: str, b: str, rng: np.random.Generator) -> str | None:
    """A part related to `b` but not to `a`, to merge into side 1."""
    options = sorted({r.other(b) for r in model.of_part(b)} - {a} - {r.other(a) for r in model.of_part(a)})
    return options[int(rng.integers(len(options)))] if options else None


def build_dataset(source, out_dir, *, config: SampleConfig = SampleConfig(), seed: int = 0,
                  fractions: tuple[float, float, float] = (0.8, 0.1, 0.1), augment: bool = True,
                  neighbours: bool = True, negatives: int = 2, shard_size: int = 256,
                  max_pairs: int | None = None,
                  progress: Callable[[int, int, str], None] | None = None) -> dict:
    """Build a ``glare.pairs/1`` dataset from assemblies with true relations.

    Parameters
    ----------
    source : path or sequence of (Assembly, RelationalModel)
        A corpus folder (one sub-folder per assembly with ``relations.json``, as
        ``glare generate`` writes) or assemblies in memory.
    out_dir : path
        Created; shards and ``dataset.json`` go here.
    config : SampleConfig
    seed : int
        Seeds the split and all sampling.
    fractions : (float, float, float)
        Train, validation and test shares of the assemblies (by assembly, never by pair).
    augment : bool
        Add the 16 ISO 2768 variants of every related pair.
    neighbours : bool
        Add one sample per related pair with a neighbouring part merged into side 1.
    negatives : int
        Per assembly, up to this many nearby pairs without relations (all points none).
    max_pairs : int, optional
        Cap on related pairs per assembly (random subset), for very large assemblies.
    progress : callable(done, total, name), optional

    Returns
    -------
    dict
        The ``dataset.json`` content.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(source, (str, os.PathLike)):
        folders = corpus_folders(source)
        items = [(f.name, f) for f in folders]
    else:
        items = [(a.name, (a, m)) for a, m in source]
    if not items:
        raise InputError("build_dataset needs at least one assembly")
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(items))
    n_train = max(1, int(round(fractions[0] * len(items))))
    n_val = int(round(fractions[1] * len(items)))
    split_of = {}
    for rank, i in enumerate(order):
        split_of[i] = "train" if rank < n_train else "val" if rank < n_train + n_val else "test"
    writers = {s: _ShardWriter(out, s, config, shard_size) for s in ("train", "val", "test")}
    assemblies = {"train": [], "val": [], "test": []}
    skipped = []
    for done, (i, (name, item)) in enumerate(zip(range(len(items)), items)):
        if progress:
            progress(done, len(items), name)
        try:
            assembly, model = load_corpus_item(item) if isinstance(item, Path) else item
        except InputError as exc:
            log.warning("skipping %s: %s", name, exc)
            skipped.append(f"{name}: {exc}")
            continue
        split = split_of[i]
        assemblies[split].append(assembly.name)
        item_rng = np.random.default_rng([seed, i])
        _add_assembly(writers[split], assembly, model, config, item_rng, augment=augment,
                      neighbours=neighbours, negatives=negatives, max_pairs=max_pairs)
    for w in writers.values():
        w.flush()
    info = {
        "format": FORMAT,
        "config": config.to_dict(),
        "seed": seed,
        "classes": list(CLASSES),
        "tolerance_groups": list(TOLERANCE_GROUPS),
        "augment": augment, "neighbours": neighbours, "negatives": negatives,
        "splits": {
            s: {"shards": w.files, "samples": w.n_samples, "assemblies": assemblies[s],
                "point_counts": w.counts.tolist()}
            for s, w in writers.items()
        },
        "skipped": skipped,
    }
    (out / "dataset.json").write_text(json.dumps(info, indent=1) + "\n", encoding="utf-8")
    if progress:
        progress(len(items), len(items), "")
    return info


def _add_assembly(writer: _ShardWriter, assembly: Assembly, model: RelationalModel, config: SampleConfig,
                  rng: np.random.Generator, *, augment: bool, neighbours: bool, negatives: int,
                  max_pairs: int | None) -> None:
    related = sorted({tuple(r.parts) for r in model.relations})
    if max_pairs is not None and len(related) > max_pairs:
        related = [related[i] for i in sorted(rng.choice(len(related), max_pairs, replace=False))]
    for a, b in related:
        pair_relations = model.between(a, b)
        pair = sample_pair(assembly, [a], [b], config, rng, pair_relations)
        variants = augmentation_offsets(assembly, pair_relations, a, b, rng) if augment else []
        writer.add(pair, assembly.name, variants)
        if neighbours:
            c = _neighbour(model, a, b, rng)
            if c is not None:
                merged = sample_pair(assembly, [a], [b, c], config, rng, model.relations)
                writer.add(merged, assembly.name, [], "merged")
    if negatives:
        linked = {frozenset(r.parts) for r in model.relations}
        unrelated = [p for p in candidate_pairs(assembly) if frozenset(p) not in linked]
        for k in rng.permutation(len(unrelated))[:negatives]:
            a, b = unrelated[k]
            writer.add(sample_pair(assembly, [a], [b], config, rng, ()), assembly.name, [], "negative")


class PairDataset:
    """One split of a ``glare.pairs/1`` dataset, held in memory.

    Parameters
    ----------
    root : path
        The dataset folder (with ``dataset.json``).
    split : {"train", "val", "test"}

    Attributes
    ----------
    config : SampleConfig
    tolerance_group : (s,) int8
        Index into :data:`TOLERANCE_GROUPS` per sample.
    meta : (b,) str
        ``assembly|side0|side1`` per base pair.
    sample_base : (s,) int
        Base pair of each sample.
    """

    def __init__(self, root, split: str = "train"):
        root = Path(root)
        info_path = root / "dataset.json"
        if not info_path.is_file():
            raise MissingPathError(f"{root} is not a dataset (no dataset.json); build one with `glare dataset`")
        try:
            info = json.loads(info_path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise InputError(f"{info_path} is not valid JSON: {exc}") from None
        if info.get("format") != FORMAT:
            raise InputError(f"{info_path}: format must be {FORMAT!r}, got {info.get('format')!r}")
        if split not in info["splits"]:
            raise InputError(f"unknown split {split!r}; use one of {', '.join(info['splits'])}")
        self.root, self.split, self.info = root, split, info
        self.config = SampleConfig.from_dict(info["config"])
        levels = len(self.config.n_centres)
        parts: dict[str, list] = {}
        offset = 0
        for name in info["splits"][split]["shards"]:
            try:
                with np.load(root / name, allow_pickle=False) as shard:
                    data = {k: shard[k] for k in shard.files}
            except (OSError, ValueError, KeyError) as exc:
                raise InputError(f"dataset shard {root / name} is unreadable ({exc}); rebuild the dataset") from None
            data["sample_base"] = data["sample_base"] + offset
            offset += len(data["meta"])
            for k, v in data.items():
                parts.setdefault(k, []).append(v)
        if not parts:
            raise InputError(f"split {split!r} of {root} is empty; use more assemblies or other fractions")
        arrays = {k: np.concatenate(v) for k, v in parts.items()}
        self.xyz, self.normals = arrays["xyz"], arrays["normals"].astype(np.float32)
        self.side, self.labels = arrays["side"], arrays["labels"]
        # int16 in memory too; batches widen them to int64 for torch's indexing.
        self.centres = [arrays[f"centres{l}"] for l in range(levels)]
        self.groups = [arrays[f"groups{l}"] for l in range(levels)]
        self.meta = arrays["meta"]
        self.sample_base, self.sample_side = arrays["sample_base"], arrays["sample_side"]
        self.sample_offset, self.tolerance_group = arrays["sample_offset"], arrays["sample_tol"]
        self.cross = arrays["sample_cross"]

    def __len__(self) -> int:
        return len(self.sample_base)

    @property
    def assemblies(self) -> list[str]:
        return list(self.info["splits"][self.split]["assemblies"])

    def class_counts(self) -> np.ndarray:
        """(4,) int: points per class over all samples."""
        return np.bincount(self.labels[self.sample_base].reshape(-1), minlength=len(CLASSES))

    def batch(self, index, cross: bool = False) -> dict:
        """Arrays of the samples `index` for the network.

        Returns
        -------
        dict
            ``features`` (b, n, 7 or 9) float32, ``labels`` (b, n) int64,
            ``centres`` list of (b, m_l) int64, ``groups`` list of (b, m_l, k_l) int64,
            ``tolerance`` (b,) int.
        """
        index = np.asarray(index, dtype=np.int64)
        base = self.sample_base[index]
        xyz = self.xyz[base].copy()
        side = self.side[base]
        moved = (side == self.sample_side[index][:, None])          # side -1 matches nothing
        xyz += moved[:, :, None] * self.sample_offset[index][:, None, :]
        features = [xyz, self.normals[base], side[:, :, None].astype(np.float32)]
        if cross:
            features.append(self.cross[index].astype(np.float32))
        return {
            "features": np.concatenate(features, axis=2),
            "labels": self.labels[base].astype(np.int64),
            "centres": [c[base].astype(np.int64) for c in self.centres],
            "groups": [g[base].astype(np.int64) for g in self.groups],
            "tolerance": self.tolerance_group[index],
        }
