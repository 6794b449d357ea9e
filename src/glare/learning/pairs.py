"""Sampled part pairs: the network's input.

A sample is the stacked point clouds of two sides, side 0 (part ``a``) and side 1
(part ``b``, possibly merged with a neighbouring part ``c``). Every point has 7
channels: xyz normalised jointly to [-1, 1], the unit normal of its triangle, and the
side label (paper section 3.2). Two optional cross-part channels hold the distance to
the nearest point of the other side and the dot product with that point's normal.

The paper's ISO 2768 augmentation moves each part of a pair by the class bound, plus
and minus, along its relation: 4 classes x 2 parts x 2 signs = 16 variants per pair.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ..errors import InputError
from ..model.assembly import Assembly, Part
from ..model.relation import Relation
from ..tolerances import ToleranceClass, tolerance
from .labels import relation_labels
from .ops import cross_part_features, precompute_indices
from .sampling import SampleConfig, sample_part

__all__ = ["Pair", "sample_pair", "augmentation_offsets", "candidate_pairs"]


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


def candidate_pairs(assembly: Assembly, margin: float | Callable[[Part, Part], float] | None = None
                    ) -> list[tuple[str, str]]:
    """Part pairs whose surfaces come closer than `margin` (a cheap vertex test).

    Parameters
    ----------
    margin : float or callable(Part, Part) -> float, optional
        Assembly units, for every pair or per pair; default 1 % of the assembly diagonal.

    Returns
    -------
    list of (str, str)
        In assembly order.
    """
    if margin is None:
        margin = 0.01 * assembly.diagonal
    margin_of = margin if callable(margin) else (lambda a, b: margin)
    parts = list(assembly.parts)
    bounds = np.array([p.bounds for p in parts])                  # (p, 2, 3)
    trees: dict[int, cKDTree] = {}
    out = []
    for i in range(len(parts)):
        for j in range(i + 1, len(parts)):
            m = float(margin_of(parts[i], parts[j]))
            if np.any(bounds[i, 0] > bounds[j, 1] + m) or np.any(bounds[j, 0] > bounds[i, 1] + m):
                continue
            for idx in (i, j):
                if idx not in trees:
                    trees[idx] = cKDTree(_dense_points(parts[idx]))
            dist, _ = trees[i].query(trees[j].data, distance_upper_bound=m)
            if np.isfinite(dist).any():
                out.append((parts[i].name, parts[j].name))
    return out


def _dense_points(part: Part, n: int = 4000) -> np.ndarray:
    """Vertices plus area samples, so large triangles do not hide a contact."""
    samples = sample_part(part, n, np.random.default_rng(0), edge_fraction=0.0)
    return np.concatenate([part.vertices, samples.points])
