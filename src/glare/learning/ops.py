"""PointNet++ sampling and grouping (farthest point sampling, ball query) in numpy.

They are computed once per sample, when a dataset is built or a pair is predicted, so
that training needs neither. A tolerance variant moves one side by at most ~1 % of the
pair's extent, so it shares its base sample's indices: a ball of radius r then groups
points within r plus that shift, a deliberate approximation that keeps shards compact.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .sampling import SampleConfig

__all__ = ["farthest_point_sample", "ball_query", "precompute_indices", "cross_part_features"]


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
