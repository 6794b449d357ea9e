"""Visibility ray casting and candidate removal directions (the mapping f_ra of the paper).

For the part being planned, rays leave its surface samples along every direction of its
relative disassembly space W_r and are cast (embree, all at once) against the parts still in
place. A ray *escapes* when it enters no other part: hits on the part itself are stepped over,
and so are back faces of another part (the sample started inside it: a screw modelled at
nominal size in its hole), so that only real occlusion counts. The escaping directions are
clustered by angle, each cluster is accumulated into its escape-weighted mean direction, and
the clusters are ranked.

Ranking (the paper ranks by the number of escaped rays; we refine it, because that number
grows with the area facing a direction, so a blocked large face would beat a free small one):

1. the best escape fraction in the cluster (1.0: no ray from the part is occluded),
2. whether the cluster's seed is a special direction (a constraint axis, a contact normal, a
   cone edge, a world axis, the LP centre of W_r), whose exact value is then kept instead
   of the mean, so a pin leaves exactly along its axis,
3. alignment with the ``up`` direction (a light gravity preference: lift rather than drop),
4. the number of escaped rays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.rays import RayScene

__all__ = ["Visibility", "cast_escape_rays", "cluster_directions"]


@dataclass(frozen=True, slots=True)
class Visibility:
    """Escape statistics of one part along its candidate directions.

    Attributes
    ----------
    directions : (k, 3) float
    escaped : (k,) int
        Rays that entered no other part.
    cast : (k,) int
        Rays cast (samples whose normal faces the direction).
    occluders : frozenset of str
        Every part some ray entered (the visibility result depends on these alone).
    """

    directions: np.ndarray
    escaped: np.ndarray
    cast: np.ndarray
    occluders: frozenset

    @property
    def fraction(self) -> np.ndarray:
        return self.escaped / np.maximum(self.cast, 1)

    @property
    def visible(self) -> bool:
        return bool(np.any(self.escaped > 0))


def cast_escape_rays(scene: RayScene, part: str, points: np.ndarray, normals: np.ndarray, directions: np.ndarray,
                     *, offset: float) -> Visibility:
    """Cast rays from the samples of `part` along each direction; count those that escape.

    Parameters
    ----------
    scene : RayScene
        The parts still in place (may include `part`).
    points, normals : (n, 3) float
        Surface samples of `part` and their outward normals.
    directions : (k, 3) float
        Unit candidate directions.
    offset : float
        Origins are set this far out along the normal, so a touching neighbour occludes.

    Returns
    -------
    Visibility
    """
    k = len(directions)
    if k == 0:
        return Visibility(directions, np.zeros(0, np.int64), np.zeros(0, np.int64), frozenset())
    facing = normals @ directions.T > 1e-3  # (n, k): only rays that leave the surface
    si, di = np.nonzero(facing)
    origins = points[si] + normals[si] * offset
    hit = scene.occluders(origins, directions[di], part)
    escaped = np.bincount(di[hit < 0], minlength=k)
    cast = np.bincount(di, minlength=k)
    occluders = frozenset(scene.names[i] for i in np.unique(hit[hit >= 0]))
    return Visibility(directions, escaped, cast, occluders)


def cluster_directions(visibility: Visibility, special: np.ndarray, *, angle_deg: float = 15.0,
                       up: np.ndarray | None = None, max_clusters: int = 12) -> np.ndarray:
    """Ranked candidate removal directions: one per cluster of escaping directions.

    Parameters
    ----------
    visibility : Visibility
    special : (k,) bool
        Directions injected by the constraints (kept exactly when they seed a cluster).
    angle_deg : float
        Cluster radius around its seed.
    up : (3,) float or None
        Preferred lifting direction for ties.
    max_clusters : int

    Returns
    -------
    (c, 3) float
        Unit directions, best first: per cluster its representative (the seed when special,
        else the escape-weighted mean), then up to two more special directions of the
        cluster. Empty when no ray escapes.

    Examples
    --------
    >>> v = Visibility(np.eye(3), np.array([5, 0, 9]), np.array([10, 10, 9]), frozenset())
    >>> cluster_directions(v, np.zeros(3, bool)).round(3).tolist()
    [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]
    """
    d = visibility.directions
    escaped = visibility.escaped
    order_ok = escaped > 0
    if not order_ok.any():
        return np.zeros((0, 3))
    frac = np.round(visibility.fraction, 2)
    lift = np.zeros(len(d)) if up is None else np.round(d @ up, 2)
    # lexsort: last key first.
    order = np.lexsort((np.arange(len(d)), -escaped, -lift, ~special, -frac))
    order = order[order_ok[order]]
    cos_r = np.cos(np.radians(angle_deg))
    assigned = np.zeros(len(d), dtype=bool)
    out = []
    clusters = 0
    for seed in order:
        if assigned[seed]:
            continue
        members = (~assigned) & order_ok & (d @ d[seed] >= cos_r)
        assigned |= members
        if special[seed]:
            out.append(d[seed])
        else:
            mean = (escaped[members, None] * d[members]).sum(axis=0)
            norm = np.linalg.norm(mean)
            out.append(mean / norm if norm > 1e-9 else d[seed])
        # Exact special directions inside the cluster come next: a tilted axis a tight pin
        # must follow is lost in the mean of its neighbours.
        extra = [i for i in np.flatnonzero(members & special) if i != seed]
        extra.sort(key=lambda i: (-frac[i], -escaped[i], i))
        out.extend(d[i] for i in extra[:2])
        clusters += 1
        if clusters >= max_clusters:
            break
    return np.asarray(out)
