"""Point labels from relation volumes (paper section 3.2).

Each true relation's contact region is thickened (congruent: the overlap polygon in its
plane; concentric/screwed: the cylindrical band of the axial interval and the radius)
and every point of an involved part inside it gets the relation's class.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable

import numpy as np
import shapely
from scipy.spatial import cKDTree

from ..model.assembly import Part
from ..model.relation import Relation, RelationType
from .sampling import PointSamples, sample_part

__all__ = ["CLASSES", "CLASS_OF", "relation_labels"]

log = logging.getLogger(__name__)

#: Point classes, in label order.
CLASSES = ("none", "congruent", "concentric", "screwed")
CLASS_OF = {RelationType.CONGRUENT: 1, RelationType.CONCENTRIC: 2, RelationType.SCREWED: 3}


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
