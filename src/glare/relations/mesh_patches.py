"""Planar and cylindrical patches on a bare triangle mesh, as Face records.

Meshes without a B-rep (ASAP data, OBJ/STL folders) get faces here, so that relation
matching treats them like B-rep faces. Region growing in three steps:

1. *Flat groups*: triangles joined across edges whose normals differ by less than
   `flat_angle_deg`; a group whose vertices stray from its least-squares plane by more
   than the residual bound falls apart into single triangles (a finely tessellated curve).
2. *Smooth components*: flat groups joined across edges whose normals differ by less
   than `smooth_angle_deg` (the steps of a tessellated cylinder).
3. Each smooth component is tested as a cylinder: the axis is the direction most
   perpendicular to all its normals (smallest eigenvector of the area-weighted normal
   scatter), and its vertices must lie on a least-squares circle round that axis. A
   component that fails is split: if most of its groups are perpendicular to a clearly
   dominant axis (a bore ending in a dome), into those and the rest; else it sheds its
   clearly dominant flat groups as planes (faces tangent to fillets). The pieces are
   tested again; what never fits (cones, spheres, free-form) becomes one ``OTHER`` face.

Everything is vectorised over triangles; only the (few) smooth components are looped.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..model.assembly import Face, Part, SurfaceType
from .brep import plane_frame

__all__ = ["segment_patches"]


def _merged_triangles(part: Part) -> np.ndarray:
    """Triangles over welded vertices, so that faces split at seams still share edges."""
    scale = max(part.diagonal, 1e-12) * 1e-7
    keys = np.round(part.vertices / scale).astype(np.int64)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    return inverse.reshape(-1)[part.triangles]


def _edge_adjacency(triangles: np.ndarray) -> np.ndarray:
    """(e, 2) int: pairs of triangles sharing an undirected edge (manifold edges only)."""
    edges = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    owner = np.repeat(np.arange(len(triangles)), 3)
    order = np.lexsort((edges[:, 1], edges[:, 0]))
    edges, owner = edges[order], owner[order]
    same = np.all(edges[1:] == edges[:-1], axis=1)
    # Keep edges shared by exactly two triangles: a third sheet (non-manifold) is ambiguous.
    start = np.flatnonzero(np.r_[True, ~same])
    counts = np.diff(np.r_[start, len(edges)])
    pairs = start[counts == 2]
    return np.stack([owner[pairs], owner[pairs + 1]], axis=1)


def _components(n: int, pairs: np.ndarray) -> np.ndarray:
    """(n,) int: connected-component label of each node under undirected `pairs` (e, 2)."""
    if n <= 256:
        # Small graphs (the pieces of one surface): union-find beats scipy's setup cost.
        parent = list(range(n))

        def root(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for i, j in pairs.tolist():
            ri, rj = root(i), root(j)
            if ri != rj:
                parent[max(ri, rj)] = min(ri, rj)
        return _relabel(np.array([root(i) for i in range(n)], dtype=np.int64))
    graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _relabel(labels: np.ndarray) -> np.ndarray:
    return np.unique(labels, return_inverse=True)[1].reshape(-1)


def _fit_circle(corners: np.ndarray, normals: np.ndarray, areas: np.ndarray, axis: np.ndarray,
                rel_residual: float, abs_residual: float):
    """Cylinder round `axis` through the triangles' corners, or None.

    Parameters
    ----------
    corners : (k, 3, 3) float
    normals : (k, 3) float
        Unit triangle normals, oriented outward.
    areas : (k,) float
    axis : (3,) float
        Unit axis, already checked perpendicular to the normals.

    Returns
    -------
    (origin (3,), axis (3,), radius, is_hole) or None
        None when the corners do not lie on one circle round the axis.
    """
    u, v = plane_frame(axis)
    points = corners.reshape(-1, 3)
    xy = np.stack([points @ u, points @ v], axis=1)
    shift = xy.mean(axis=0)
    xy = xy - shift
    design = np.column_stack([2.0 * xy, np.ones(len(xy))])
    (cx, cy, c), *_ = np.linalg.lstsq(design, (xy ** 2).sum(axis=1), rcond=None)
    radius2 = c + cx * cx + cy * cy
    if not np.isfinite(radius2) or radius2 <= 0:
        return None
    radius = float(np.sqrt(radius2))
    residual = np.abs(np.linalg.norm(xy - (cx, cy), axis=1) - radius)
    if residual.max() > rel_residual * radius + abs_residual:
        return None
    centre = (cx + shift[0]) * u + (cy + shift[1]) * v
    origin = centre + axis * float(np.mean(points @ axis))
    if axis[np.argmax(np.abs(axis))] < 0:  # a canonical sign keeps output deterministic
        axis = -axis
    rel = corners.mean(axis=1) - origin
    radial = rel - np.outer(rel @ axis, axis)
    outward = float(np.sum(areas * np.einsum("ij,ij->i", normals, radial)))
    return origin, axis, radius, outward < 0


def _axis(normals: np.ndarray, weights: np.ndarray):
    """Eigenvalues (3,) and unit axis (3,) most perpendicular to the weighted `normals` (k, 3)."""
    values, vectors = np.linalg.eigh((normals * weights[:, None]).T @ normals)
    return values, vectors[:, 0]


def segment_patches(part: Part, *, flat_angle_deg: float = 1.0, smooth_angle_deg: float = 40.0,
                    axis_angle_deg: float = 3.0, rel_residual: float = 0.02,
                    plane_residual: float | None = None, dominance: float = 4.0) -> Part:
    """Segment a part's triangles into planar and cylindrical patches.

    Parameters
    ----------
    part : Part
        Any triangle mesh; existing faces are ignored and replaced.
    flat_angle_deg : float
        Adjacent triangles closer than this in normal are one flat group. Tessellated
        planes are exactly flat; 1° absorbs float noise in exported meshes.
    smooth_angle_deg : float
        Largest normal step between two strips of one tessellated cylinder. Exported
        CAD meshes use 5–30° steps; 40° leaves right-angled edges and 45°+ chamfers apart.
    axis_angle_deg : float
        A cylinder's triangle normals lie this close to perpendicular to its axis.
    rel_residual : float
        Vertices lie within this fraction of the radius of the fitted circle (plus a
        scale-relative floor of 1e-6 times the part diagonal).
    plane_residual : float or None
        Largest vertex distance from a flat group's plane; default 1e-4 of the diagonal.
    dominance : float
        A failed component sheds as planes its largest flat groups (those of at least
        half the largest's area) that have at least this many times its median group area.

    Returns
    -------
    Part
        Same vertices; triangles reordered so that each face is a contiguous range
        ``[start, stop)``; ``face_ids`` and ``faces`` filled. Faces are numbered in the
        order of their first triangle in the input.

    Examples
    --------
    >>> import trimesh
    >>> mesh = trimesh.creation.cylinder(radius=2.0, height=5.0, sections=32)
    >>> patched = segment_patches(Part("pin", mesh.vertices, mesh.faces))
    >>> sorted(f.surface.value for f in patched.faces)
    ['cylinder', 'plane', 'plane']
    """
    tris = part.triangles
    corners = part.vertices[tris]  # (m, 3, 3)
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    doubled = np.linalg.norm(cross, axis=1)
    areas = doubled / 2.0
    valid = doubled > 1e-12 * max(part.diagonal, 1e-12) ** 2
    normals = np.zeros_like(cross)
    normals[valid] = cross[valid] / doubled[valid, None]
    m = len(tris)
    diag = max(part.diagonal, 1e-12)
    plane_residual = 1e-4 * diag if plane_residual is None else plane_residual

    pairs = _edge_adjacency(_merged_triangles(part))
    pairs = pairs[valid[pairs[:, 0]] & valid[pairs[:, 1]]]
    dots = np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]])

    # 1. flat groups, with the residual test
    group = _components(m, pairs[dots >= np.cos(np.radians(flat_angle_deg))])
    group = _plane_checked(group, corners, normals, areas, plane_residual)

    # 2. smooth components over groups
    smooth = pairs[(dots >= np.cos(np.radians(smooth_angle_deg))) & (group[pairs[:, 0]] != group[pairs[:, 1]])]
    kind = np.full(m, -1, np.int64)  # -1 plane (per flat group), -2 other, >= 0 cylinder id
    label = group.copy()  # final patch label per triangle (made unique below)
    cylinders: dict[int, tuple] = {}
    n_groups = int(group.max()) + 1
    links = np.unique(np.sort(group[smooth], axis=1), axis=0).reshape(-1, 2)  # group-level edges
    comp = _components(n_groups, links)
    members = np.bincount(comp)
    group_area = np.bincount(group, weights=areas, minlength=n_groups)
    group_normal = np.zeros((n_groups, 3))
    np.add.at(group_normal, group, normals * areas[:, None])
    group_normal /= np.maximum(np.linalg.norm(group_normal, axis=1, keepdims=True), 1e-300)
    by_group = np.argsort(group, kind="stable")
    offsets = np.r_[0, np.cumsum(np.bincount(group, minlength=n_groups))]
    link_comp = comp[links[:, 0]]
    angle_sin = np.sin(np.radians(axis_angle_deg))
    next_label = n_groups
    for c in np.flatnonzero(members >= 2):
        # Pieces still to resolve: (sorted group ids, group-level edges among them).
        stack = [(np.flatnonzero(comp == c), links[link_comp == c])]
        while stack:
            groups, edges = stack.pop()
            if len(groups) < 3:
                continue  # fewer than three strips cannot show a circle: they stay planes
            counts = offsets[groups + 1] - offsets[groups]
            idx = by_group[np.repeat(offsets[groups] - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())]
            # The axis from the groups' normals (each flat to 1°): all of them
            # perpendicular to it and turning round it, and the corners on a circle.
            gn, ga = group_normal[groups], group_area[groups]
            values, axis = _axis(gn, ga)
            perpendicular = np.abs(gn @ axis) <= angle_sin
            fit = None
            if perpendicular.all() and np.max(1.0 - np.abs(gn @ gn[np.argmax(ga)])) > 1e-6:
                fit = _fit_circle(corners[idx], normals[idx], areas[idx], axis, rel_residual, 1e-6 * diag)
            if fit is not None:
                label[idx] = next_label
                kind[idx] = next_label
                cylinders[next_label] = fit
                next_label += 1
                continue
            # Not one cylinder. If most of it is (a bore ending in a dome), keep the groups
            # perpendicular to a clearly dominant axis (eigenvalue at most half the next;
            # a sphere or free-form has none) apart from the rest, when they hold 30-100 %.
            share = ga[perpendicular].sum() / max(ga.sum(), 1e-300)
            if values[0] <= 0.5 * values[1] and not perpendicular.all() and share >= 0.3:
                for mask in (perpendicular, ~perpendicular):
                    stack.extend(_split(groups[mask], edges))
                continue
            # Else shed the clearly dominant flat groups as planes (faces tangent to fillets).
            # (The largest and those near its size at once: one at a time costs a split each.)
            dominant = (ga >= dominance * np.median(ga)) & (ga >= 0.5 * ga.max())
            if not dominant.any():
                label[idx], kind[idx] = next_label, -2
                next_label += 1
                continue
            stack.extend(_split(groups[~dominant], edges))
    kind[~valid & (kind == -1)] = -2
    label[~valid] = next_label  # degenerate triangles: one OTHER face
    return _build(part, _relabel(label), kind, cylinders, normals, areas, corners)


def _split(groups: np.ndarray, edges: np.ndarray) -> list:
    """Connected pieces of the sorted `groups` under group-level `edges` (others dropped)."""
    if len(groups) == 0:
        return []
    edges = edges[np.isin(edges, groups).all(axis=1)]
    local = np.searchsorted(groups, edges).reshape(-1, 2)
    pieces = _components(len(groups), local)
    return [(groups[pieces == k], edges[pieces[local[:, 0]] == k]) for k in range(int(pieces.max()) + 1)]


def _plane_checked(group, corners, normals, areas, bound) -> np.ndarray:
    """Split flat groups whose vertices leave their area-weighted plane by more than `bound`."""
    n = int(group.max()) + 1
    weighted = normals * areas[:, None]
    normal = np.zeros((n, 3))
    np.add.at(normal, group, weighted)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    centroid = np.zeros((n, 3))
    np.add.at(centroid, group, corners.mean(axis=1) * areas[:, None])
    centroid /= np.maximum(np.bincount(group, weights=areas, minlength=n), 1e-300)[:, None]
    dist = np.abs(np.einsum("kij,kj->ki", corners - centroid[group][:, None], normal[group])).max(axis=1)
    worst = np.zeros(n)
    np.maximum.at(worst, group, dist)
    bad = worst[group] > bound
    if not bad.any():
        return group
    split = group.copy()
    split[bad] = n + np.flatnonzero(bad)  # each triangle of a curved group on its own
    return _relabel(split)


def _build(part, label, kind, cylinders, normals, areas, corners) -> Part:
    """Reorder triangles by patch and make one Face per patch."""
    # Number patches by their first triangle in the input, so ids follow the source order.
    first = np.full(int(label.max()) + 1, len(label))
    np.minimum.at(first, label, np.arange(len(label)))
    rank = np.empty_like(first)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    face_id = rank[label]
    order = np.argsort(face_id, kind="stable")
    face_id, normals, areas, corners, kind = face_id[order], normals[order], areas[order], corners[order], kind[order]
    starts = np.flatnonzero(np.r_[True, face_id[1:] != face_id[:-1]])
    stops = np.r_[starts[1:], len(face_id)]
    faces = []
    for fid, (start, stop) in enumerate(zip(starts, stops)):
        area = float(areas[start:stop].sum())
        k = int(kind[start])
        if k >= 0:
            origin, axis, radius, hole = cylinders[k]
            faces.append(Face(fid, SurfaceType.CYLINDER, area, (start, stop), origin, axis, radius, bool(hole)))
        elif k == -1:
            w = areas[start:stop, None]
            normal = (normals[start:stop] * w).sum(axis=0)
            normal /= max(np.linalg.norm(normal), 1e-300)
            centre = (corners[start:stop].mean(axis=1) * w).sum(axis=0) / max(area, 1e-300)
            faces.append(Face(fid, SurfaceType.PLANE, area, (start, stop), centre, normal))
        else:
            centre = corners[start:stop].reshape(-1, 3).mean(axis=0)
            faces.append(Face(fid, SurfaceType.OTHER, area, (start, stop), centre, np.zeros(3)))
    return Part(name=part.name, vertices=part.vertices, triangles=part.triangles[order],
                face_ids=face_id, faces=tuple(faces), source=part.source)
