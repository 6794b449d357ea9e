"""Points on part surfaces: area-uniform samples plus samples on sharp edges.

:class:`SampleConfig` says how a pair becomes points (count, edge share, crop, the
PointNet++ levels); it is stored with every dataset and checkpoint, so prediction
samples exactly as training did.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InputError
from ..model.assembly import Part

__all__ = ["SampleConfig", "PointSamples", "sample_part"]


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
