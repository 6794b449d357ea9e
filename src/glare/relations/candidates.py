"""Candidate part pairs: parts whose bounding volumes come within the contact tolerance.

An R-tree (a BVH over the parts' axis-aligned boxes, each expanded by its part's
margin) proposes the pairs, in O(n log n) rather than all n² pairs. With ``exact=True``
a BVH distance query (coal) between the two triangle meshes then keeps only pairs whose
surfaces are closer than the sum of the margins. Relation extraction does not need
that second stage: its face tests (coincident planes with overlapping outlines, coaxial
cylinders with overlapping extents) already imply surfaces within the margin, and on the
clutch of ``../shared/data`` the meshes' BVHs cost a third of the extraction time
without removing a single relation.
"""

from __future__ import annotations

import coal
import numpy as np
import rtree

from ..model.assembly import Part
from ..tolerances import Tolerances

__all__ = ["part_tolerances", "candidate_pairs", "surface_distance"]


def part_tolerances(parts, tolerances: Tolerances) -> np.ndarray:
    """ISO 2768 deviation of each part, from its bounding-box diagonal (paper, section 4.2).

    Parameters
    ----------
    parts : sequence of Part
    tolerances : Tolerances
        Its ``iso_class`` picks the row of the table.

    Returns
    -------
    (n,) float
        Permissible deviation (±, model units) per part.
    """
    return np.array([tolerances.linear(p.diagonal) for p in parts], dtype=np.float64)


def _bvh(part: Part) -> coal.BVHModelOBBRSS:
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(part.triangles), len(part.vertices))
    model.addVertices(np.asarray(part.vertices, dtype=np.float64))
    model.addTriangles(np.asarray(part.triangles, dtype=np.int32))
    model.endModel()
    return model


def surface_distance(a: coal.BVHModelOBBRSS, b: coal.BVHModelOBBRSS) -> float:
    """Smallest distance between two meshes' surfaces (0 or less when they intersect)."""
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    identity = coal.Transform3s()
    return float(coal.distance(a, identity, b, identity, request, result))


def candidate_pairs(parts, margins: np.ndarray, *, extra: float = 0.0, exact: bool = False) -> list[tuple[int, int]]:
    """Index pairs ``(i, j)``, ``i < j``, of parts whose surfaces lie within reach.

    Parameters
    ----------
    parts : sequence of Part
    margins : (n,) float
        Per-part margin (model units); a pair is kept when its surface distance is at
        most ``margins[i] + margins[j] + extra``.
    extra : float
        Added reach for the pair, e.g. the radial fit clearance of a hole and a shaft.
    exact : bool
        Also require the meshes' surface distance (coal BVH query) to be within reach;
        otherwise the expanded boxes overlapping is enough.

    Returns
    -------
    list of (int, int)
        Sorted pairs.
    """
    margins = np.asarray(margins, dtype=np.float64)
    boxes = np.array([p.bounds for p in parts]).reshape(len(parts), 6)
    grow = (margins + extra / 2.0)[:, None]
    lo, hi = boxes[:, :3] - grow, boxes[:, 3:] + grow
    props = rtree.index.Property(dimension=3)
    index = rtree.index.Index(
        ((i, (*lo[i], *hi[i]), None) for i in range(len(parts))), properties=props
    )
    proposed = set()
    for i in range(len(parts)):
        for j in index.intersection((*lo[i], *hi[i])):
            if j > i:
                proposed.add((i, int(j)))
    if not exact:
        return sorted(proposed)
    bvhs: dict[int, coal.BVHModelOBBRSS] = {}
    pairs = []
    for i, j in sorted(proposed):
        for k in (i, j):
            if k not in bvhs:
                bvhs[k] = _bvh(parts[k])
        if surface_distance(bvhs[i], bvhs[j]) <= margins[i] + margins[j] + extra:
            pairs.append((i, j))
    return pairs
