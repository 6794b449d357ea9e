"""Parts as exact solids (manifold3d) plus what the broad phase needs, built once per part.

Nothing here is shared with the planner: the verifier builds its own solids, hulls and
projections from :class:`glare.model.Part` arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import manifold3d
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..model.assembly import Part

__all__ = ["Solid", "solid", "frame", "shadows_overlap"]


@dataclass(frozen=True, slots=True)
class Solid:
    """One part ready for exact booleans.

    Attributes
    ----------
    name : str
    manifold : manifold3d.Manifold or None
        None when the mesh is not a closed, oriented 2-manifold (`problem` says why).
    problem : str
        Empty when `manifold` is usable.
    repaired : str
        What was fixed on the way (``inside out: triangles flipped``), or empty.
    volume : float
        Exact volume (units³); 0 without a manifold.
    hull : (h, 3) float
        Convex hull vertices (all vertices for flat parts): projections and extents.
    lo, hi : (3,) float
        Axis-aligned bounds.
    area_normals : (m, 3) float
        Per triangle, its normal times its area.
    diagonal : float
    hull_normals : (k, 3) float
        Unit normals of the convex hull's faces (none for a flat part): separating axes.
    """

    name: str
    manifold: manifold3d.Manifold | None
    problem: str
    repaired: str
    volume: float
    hull: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    area_normals: np.ndarray
    diagonal: float
    hull_normals: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def projected_area(self, direction: np.ndarray) -> float:
        """Area of the part projected along `direction`, counted once per layer of surface
        facing it (``½ Σ |n·d| A``): the silhouette for a convex part, more for others.

        It bounds how fast the overlap volume with anything can change per unit of travel.
        """
        return 0.5 * float(np.abs(self.area_normals @ direction).sum())

    def thickness(self, direction: np.ndarray) -> float:
        """Mean thickness of the material along `direction`: volume / projected area."""
        area = self.projected_area(direction)
        return self.volume / area if area > 0 else 0.0

    def span(self, direction: np.ndarray) -> tuple[float, float]:
        """(min, max) of the part along `direction`."""
        s = self.hull @ direction
        return float(s.min()), float(s.max())


def _manifold(vertices: np.ndarray, triangles: np.ndarray) -> tuple[manifold3d.Manifold, str]:
    mesh = manifold3d.Mesh64(vert_properties=np.array(vertices, dtype=np.float64, order="C"),
                             tri_verts=np.array(triangles, dtype=np.uint64, order="C"))
    made = manifold3d.Manifold(mesh)
    if made.status() == manifold3d.Error.NoError:
        return made, ""
    # Vertices split along face seams (STEP faces meshed one by one, OBJ with per-face
    # normals): merging coincident ones may close the surface.
    if mesh.merge():
        merged = manifold3d.Manifold(mesh)
        if merged.status() == manifold3d.Error.NoError:
            return merged, ""
    return made, made.status().name


def _flipped(shell: manifold3d.Manifold) -> manifold3d.Manifold:
    mesh = shell.to_mesh64()
    vertices = np.array(mesh.vert_properties, dtype=np.float64)[:, :3].copy(order="C")
    triangles = np.array(mesh.tri_verts, dtype=np.uint64)[:, ::-1].copy(order="C")
    return manifold3d.Manifold(manifold3d.Mesh64(vert_properties=vertices, tri_verts=triangles))


def _oriented(man: manifold3d.Manifold) -> tuple[manifold3d.Manifold, str]:
    """`man` with every closed shell facing out, and what was flipped.

    A shell of negative volume is a cavity when it lies inside a shell of positive volume;
    otherwise it was written inside out (008's chassis has two side walls so), and booleans
    with it give negative volumes. Flipping such a shell is exact.
    """
    shells = man.decompose()
    if len(shells) == 1:
        if man.volume() < 0:
            return _flipped(man), "inside out: triangles flipped"
        return man, ""
    solids = [s for s in shells if s.volume() > 0]
    inverted = sorted((s for s in shells if s.volume() < 0), key=lambda s: s.volume())
    if not inverted:
        return man, ""
    cavities, flipped = [], 0
    for shell in inverted:  # largest first, so a cavity in a flipped shell is seen as one
        out = _flipped(shell)
        body = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add) if solids else None
        if body is not None and (out ^ body).volume() >= 0.99 * out.volume():
            cavities.append(out)
        else:
            solids.append(out)
            flipped += 1
    if not flipped:
        return man, ""
    fixed = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    if cavities:
        fixed = fixed - manifold3d.Manifold.batch_boolean(cavities, manifold3d.OpType.Add)
    return fixed, f"{flipped} of {len(shells)} shells inside out: flipped"


def solid(part: Part) -> Solid:
    """Build the :class:`Solid` of `part` (the caller caches it: one per part per validation)."""
    vertices = np.asarray(part.vertices, dtype=np.float64)
    triangles = np.asarray(part.triangles, dtype=np.int64)
    tri = vertices[triangles]
    area_normals = 0.5 * np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    try:
        convex = ConvexHull(vertices)
        hull = vertices[convex.vertices]
        hull_normals = np.unique(np.round(convex.equations[:, :3], 9), axis=0)
    except QhullError:  # flat or degenerate: every vertex bounds it, no face normal separates
        hull, hull_normals = vertices, np.zeros((0, 3))
    man, status = _manifold(vertices, triangles)
    problem, repaired, volume = "", "", 0.0
    if status:
        problem = f"open or non-manifold mesh (manifold3d: {status})"
        man = None
    else:
        man, repaired = _oriented(man)
        volume = man.volume()
        if man.is_empty() or not volume > 0:
            problem, man, volume = "mesh encloses no volume", None, 0.0
    return Solid(part.name, man, problem, repaired, float(volume), np.asarray(hull, dtype=np.float64),
                 vertices.min(axis=0), vertices.max(axis=0), area_normals, part.diagonal, hull_normals)


def frame(direction: np.ndarray) -> np.ndarray:
    """(2, 3) rows: two unit axes across the unit `direction`."""
    d = np.asarray(direction, dtype=np.float64)
    pick = np.zeros(3)
    pick[int(np.argmin(np.abs(d)))] = 1.0
    u = np.cross(d, pick)
    u /= np.linalg.norm(u)
    return np.array([u, np.cross(d, u)])


def _polygon(points: np.ndarray) -> np.ndarray:
    """Convex hull (k, 2) of 2-D points, counter-clockwise; the points themselves if degenerate."""
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:
        return points


def _edge_normals(poly: np.ndarray) -> np.ndarray:
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    length = np.linalg.norm(normals, axis=1)
    return normals[length > 0] / length[length > 0, None]


def shadows_overlap(a: Solid, b: Solid, axes: np.ndarray, gap: float) -> bool:
    """Whether the shadows of `a` and `b` cast along a direction (across it: the (2, 3) `axes`)
    overlap by more than `gap`; exact for their convex hulls (separating-axis test).

    Disjoint shadows mean no translation along that direction can bring the two together.
    """
    pa, pb = _polygon(a.hull @ axes.T), _polygon(b.hull @ axes.T)
    normals = np.vstack([_edge_normals(pa), _edge_normals(pb), np.eye(2)])
    sa, sb = pa @ normals.T, pb @ normals.T
    apart = (sa.max(axis=0) <= sb.min(axis=0) + gap) | (sb.max(axis=0) <= sa.min(axis=0) + gap)
    return not bool(apart.any())
