"""Points on and just inside a part's surface, and how far its facets are from the smooth surface.

Every test of contact or escape needs points on the surface (:func:`surface_samples`) or
moved slightly into the material (:func:`inset_vertices`, :func:`inset_samples`), so that
two parts that only touch are apart. :func:`chord_error` is how far a tessellation can be
off the exact surface it samples; collisions closer than that are mesh noise.
"""

from __future__ import annotations

import numpy as np
import trimesh

__all__ = ["surface_samples", "inset_offsets", "inset_vertices", "inset_samples", "chord_error"]


def surface_samples(mesh: trimesh.Trimesh, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted surface points of `mesh` and their face normals.

    Returns
    -------
    points : (n, 3) float
    normals : (n, 3) float
        Unit outward normals (as wound in the mesh).
    """
    points, tri = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(points, dtype=np.float64), np.asarray(mesh.face_normals[tri], dtype=np.float64)


def inset_samples(mesh: trimesh.Trimesh, n: int, depth: float, seed: int, offsets: np.ndarray | None = None) -> np.ndarray:
    """(v + n, 3) float: the vertices inset by `depth` (:func:`inset_vertices`) and `n` area
    samples moved `depth` inward along their face normal; every point lies inside the part.
    `offsets` are the mesh's :func:`inset_offsets`, when already known."""
    points, normals = surface_samples(mesh, n, seed)
    offsets = inset_offsets(mesh) if offsets is None else offsets
    return np.vstack([np.asarray(mesh.vertices) + depth * offsets, points - normals * depth])


def inset_vertices(mesh: trimesh.Trimesh, distance: float) -> np.ndarray:
    """Vertices moved so that every incident face plane moves `distance` into the part.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Merged vertices, outward normals.
    distance : float
        Inset in units; negative grows the part.

    Returns
    -------
    (n, 3) float
        ``mesh.vertices + distance * inset_offsets(mesh)``.
    """
    return np.asarray(mesh.vertices).view(np.ndarray) + distance * inset_offsets(mesh)


def inset_offsets(mesh: trimesh.Trimesh) -> np.ndarray:
    """(n, 3) float: how each vertex moves per unit of inset (an inset is linear in its depth,
    so one solve serves every depth).

    Area-weighted vertex normals do not do that: at a box corner whose normal is dominated by
    one big face, the other faces would not move at all, and a touching neighbour would still
    touch. Per vertex we solve ``n_f · δ = −1`` for all incident face normals in the
    least-squares sense (exact when the faces meet in a corner), ignoring directions the
    normals barely constrain (curved surfaces), and cap ``|δ|`` at 4.
    """
    normals = np.asarray(mesh.face_normals, dtype=np.float64)
    faces = np.asarray(mesh.faces).reshape(-1)
    n = len(mesh.vertices)
    corner = np.repeat(normals, 3, axis=0)  # one row per triangle corner, aligned with `faces`
    outer = (corner[:, :, None] * corner[:, None, :]).reshape(-1, 9)
    m = np.column_stack([np.bincount(faces, outer[:, k], n) for k in range(9)]).reshape(n, 3, 3)
    b = np.column_stack([np.bincount(faces, corner[:, k], n) for k in range(3)])
    w, v = np.linalg.eigh(m)
    keep = w > 1e-2 * np.maximum(w[:, -1:], 1e-300)
    inv_w = np.where(keep, 1.0 / np.where(keep, w, 1.0), 0.0)
    coeff = np.einsum("nji,nj->ni", v, b) * inv_w
    delta = -np.einsum("nij,nj->ni", v, coeff)
    length = np.linalg.norm(delta, axis=1)
    return delta * np.minimum(1.0, 4.0 / np.maximum(length, 1e-300))[:, None]


#: Dihedral angle (rad) between neighbouring facets below which their edge is taken for
#: tessellation of a smooth surface rather than a modelled edge: 40° admits cylinders of 9
#: or more segments, and keeps the 90° edges of prisms out.
_SMOOTH_ANGLE = np.radians(40.0)


def chord_error(mesh: trimesh.Trimesh) -> float:
    """Largest chord error (sagitta) of a mesh's facets against the smooth surface they sample.

    A facet of width ``w`` across an edge whose neighbours turn by ``θ`` samples an arc of
    angle ``θ`` whose sagitta is ``w/2 · tan(θ/4)`` (exact for a regular polygon). Edges that
    turn by more than 40° are modelled edges, not tessellation; flat neighbours give 0.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Merged vertices (shared edges), any units.

    Returns
    -------
    float
        In the mesh's units; 0.0 for a mesh of flat faces.
    """
    angles = np.asarray(mesh.face_adjacency_angles)
    smooth = (angles > 1e-6) & (angles < _SMOOTH_ANGLE)
    if not smooth.any():
        return 0.0
    pairs = np.asarray(mesh.face_adjacency)[smooth]
    edges = np.asarray(mesh.face_adjacency_edges)[smooth]
    vertices = np.asarray(mesh.vertices)
    length = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    # Facet width across the edge: the triangle's height over it (the narrower neighbour).
    width = (2.0 * np.asarray(mesh.area_faces)[pairs] / np.maximum(length, 1e-300)[:, None]).min(axis=1)
    return float(np.max(0.5 * width * np.tan(angles[smooth] / 4.0)))
