"""How each part stands at the assembled pose, built once per assembly for the sweeps.

A :class:`Body` is a part as the sweep needs it: a coal BVH of the part shrunk by the contact
allowance, its convex hull, inset samples, silhouette edges and chord error. Pairs that
already intersect at rest (:func:`interfering_pairs`: screws at nominal size, press fits)
and pairs that touch within their tessellation error (:func:`tessellation_pairs`: a
facetted pin in a facetted bushing) get a pair-specific inset, so that only new
penetration counts. Pairs too deep for any inset are judged on exact volumes
(:func:`deep_hits`). See :mod:`glare.geometry.sweep` for why each rule is as it is.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import manifold3d
import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from ..model.assembly import Part
from .rays import mesh_scene
from .sampling import chord_error, inset_offsets, inset_samples

__all__ = ["Body", "build_body", "bvh", "interfering_pairs", "tessellation_pairs", "solid", "deep_hits"]

#: Most positions along a sweep at which a deeply overlapping pair's volumes are compared.
_DEEP_SAMPLES = 200

#: A pair's inset allowance: {part: (its inset vertices (n, 3), their BVH)} for the part(s)
#: shrunk for that pair.
Allowance = dict[str, tuple[np.ndarray, coal.BVHModelOBBRSS]]


@dataclass
class Body:
    """One part, ready for sweeps (see the module docstring)."""

    name: str
    bvh: coal.BVHModelOBBRSS
    hull: np.ndarray          # (h, 3) convex hull vertices: projections and extents
    lo: np.ndarray            # (3,) AABB
    hi: np.ndarray
    samples: np.ndarray       # (s, 3) surface samples set inside the part
    mesh: trimesh.Trimesh     # merged, unshrunk
    shrunk: np.ndarray        # (n, 3) vertices moved inward by the shrink
    face_normals: np.ndarray  # (f, 3)
    adjacency: np.ndarray     # (e, 2) faces sharing an edge
    adjacency_edges: np.ndarray  # (e, 2) the vertices of that edge
    boundary_edges: np.ndarray   # (b, 2) edges with one face (open meshes)
    offsets: np.ndarray          # (n, 3) vertex motion per unit of inset (sampling.inset_offsets)
    chord: float = 0.0           # tessellation allowance: chord error, capped by the tolerance class
    _scene: object = field(default=None, repr=False)
    _tessellation: tuple | None = field(default=None, repr=False)

    @property
    def scene(self):
        """Embree scene of this part alone (built on first use), in float32 around its AABB."""
        if self._scene is None:
            self._scene = mesh_scene(self.mesh.vertices, self.mesh.faces, self.lo)
        return self._scene

    def inset(self, depth: float) -> np.ndarray:
        """(n, 3) vertices with every face plane moved `depth` (units) into the part."""
        return self.mesh.vertices + depth * self.offsets

    def chord_inset(self, shrink: float) -> tuple[np.ndarray, coal.BVHModelOBBRSS]:
        """The part inset by its chord error on top of `shrink`, and its BVH (built once)."""
        if self._tessellation is None:
            vertices = self.inset(shrink + self.chord)
            self._tessellation = (vertices, bvh(vertices, self.mesh.faces))
        return self._tessellation


def build_body(part: Part, shrink: float, n_samples: int, seed: int, chord_cap: float) -> Body:
    """`part` as a :class:`Body`: shrunk by `shrink` (units), `n_samples` area samples inset by
    twice that, its chord error capped at `chord_cap` (units)."""
    mesh = trimesh.Trimesh(part.vertices, part.triangles, process=True, validate=False)
    offsets = inset_offsets(mesh)
    shrunk = mesh.vertices + shrink * offsets
    samples = inset_samples(mesh, n_samples, 2.0 * shrink, seed, offsets)
    try:
        hull = mesh.vertices[ConvexHull(mesh.vertices).vertices]
    except QhullError:  # flat or degenerate parts: all vertices bound as well
        hull = mesh.vertices
    unique, counts = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
    return Body(part.name, bvh(shrunk, mesh.faces), np.asarray(hull, dtype=np.float64),
                mesh.vertices.min(axis=0), mesh.vertices.max(axis=0), samples, mesh,
                shrunk, np.asarray(mesh.face_normals), np.asarray(mesh.face_adjacency),
                np.asarray(mesh.face_adjacency_edges), unique[counts == 1], offsets,
                chord=min(chord_error(mesh), chord_cap))


def bvh(vertices: np.ndarray, faces: np.ndarray) -> coal.BVHModelOBBRSS:
    """A coal BVH of the mesh `vertices` (n, 3), `faces` (m, 3)."""
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(faces), len(vertices))
    model.addVertices(np.ascontiguousarray(vertices, dtype=np.float64))
    model.addTriangles(np.ascontiguousarray(faces, dtype=np.int32))
    model.endModel()
    return model


def _overlapping_boxes(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(k, 2) index pairs i < j whose boxes `lo`, `hi` (n, 3) meet."""
    meet = np.all(lo[:, None, :] <= hi[None, :, :], axis=2) & np.all(lo[None, :, :] <= hi[:, None, :], axis=2)
    return np.argwhere(np.triu(meet, 1))


def interfering_pairs(bodies: dict[str, Body], shrink: float, contact: float,
                      scale: float) -> tuple[frozenset, dict[frozenset, Allowance]]:
    """Pairs whose shrunk meshes already intersect at the assembled pose, and their insets.

    For each, the smaller part (by bounding box) gets a pair-specific inset: the least
    extra depth (bisection with coal) at which the two no longer intersect, plus 10 %.
    Sweeps of that pair use it, so a screw modelled at nominal size leaves its smaller
    hole along the axis but still hits the hole wall when moved sideways. Pairs no inset
    separates have no allowance entry: they are judged by :func:`deep_hits`.
    """
    names = list(bodies)
    # Bounds of the shrunk meshes the BVHs hold: parts that only touch are apart there.
    lo = np.array([bodies[n].shrunk.min(axis=0) for n in names])
    hi = np.array([bodies[n].shrunk.max(axis=0) for n in names])
    identity = coal.Transform3s()
    pairs, allowance = set(), {}
    for i, j in _overlapping_boxes(lo, hi):
        a, b = bodies[names[i]], bodies[names[j]]
        if not coal.collide(a.bvh, identity, b.bvh, identity, coal.CollisionRequest(), coal.CollisionResult()):
            continue
        pair = frozenset((a.name, b.name))
        pairs.add(pair)
        small, big = sorted((a, b), key=lambda body: (float(np.prod(body.hi - body.lo)), body.name))
        # First the smaller part alone (a screw in its hole), else both by half (a part
        # sunk into a thin-walled one, whose walls an inset of the small one cannot clear).
        for shrunk, share in (((small,), 1.0), ((small, big), 0.5)):
            depth = _separating_inset(shrunk, share, small, big, shrink, contact, scale)
            if depth is not None:
                # New penetration up to the tessellation error is mesh noise here too.
                depth = max(depth, (small.chord + big.chord) / share / len(shrunk))
                entry = {}
                for body in shrunk:
                    vertices = body.inset(shrink + share * depth)
                    entry[body.name] = (vertices, bvh(vertices, body.mesh.faces))
                allowance[pair] = entry
                break
    return frozenset(pairs), allowance


def _separating_inset(shrunk, share: float, small: Body, big: Body, shrink: float, contact: float,
                      scale: float) -> float | None:
    """Least extra inset (units; each of `shrunk` moves ``share`` of it) that clears the
    pair at rest; None above the cap."""
    identity = coal.Transform3s()

    def clear(depth: float) -> bool:
        models = [bvh(b.inset(shrink + share * depth), b.mesh.faces) if b in shrunk else b.bvh for b in (small, big)]
        return not coal.collide(models[0], identity, models[1], identity, coal.CollisionRequest(),
                                coal.CollisionResult())

    # Deeper than a fifth of the part's thinnest extent is not a modelled thread or a press fit.
    cap = 0.2 * float(np.min(small.hi - small.lo))
    lo, hi = 0.0, max(4.0 * contact, 1e-4 * scale)
    while not clear(hi):
        if hi >= cap:
            return None
        lo, hi = hi, min(4.0 * hi, cap)
    for _ in range(4):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if clear(mid) else (mid, hi)
    return 1.1 * hi


def tessellation_pairs(bodies: dict[str, Body], interfering: frozenset,
                       shrink: float) -> tuple[frozenset, dict[frozenset, Allowance]]:
    """Pairs apart at rest but closer than the sum of their chord errors (a facetted pin in
    a facetted bushing of the same radius), each with an allowance that insets both parts by
    their own chord error."""
    names = [n for n in bodies if bodies[n].chord > 0.0]
    if len(names) < 2:
        return frozenset(), {}
    reach = np.array([bodies[n].chord for n in names])
    lo = np.array([bodies[n].lo for n in names]) - reach[:, None]
    hi = np.array([bodies[n].hi for n in names]) + reach[:, None]
    identity = coal.Transform3s()
    pairs, allowance = set(), {}
    for i, j in _overlapping_boxes(lo, hi):
        a, b = bodies[names[i]], bodies[names[j]]
        pair = frozenset((a.name, b.name))
        if pair in interfering:
            continue
        # Closer than the margin is a collision for coal, cheaper to answer than a distance.
        # The shrunk meshes are 2 × shrink further apart than the parts.
        request = coal.CollisionRequest()
        request.security_margin = a.chord + b.chord + 2.0 * shrink
        if coal.collide(a.bvh, identity, b.bvh, identity, request, coal.CollisionResult()):
            allowance[pair] = {body.name: body.chord_inset(shrink) for body in (a, b)}
            pairs.add(pair)
    return frozenset(pairs), allowance


def solid(body: Body) -> manifold3d.Manifold | None:
    """The part as a closed manifold, or None for an open mesh."""
    mesh = body.mesh.copy()
    trimesh.repair.fix_normals(mesh, multibody=True)
    made = manifold3d.Manifold(manifold3d.Mesh64(
        vert_properties=np.asarray(mesh.vertices, np.float64, order="C"),
        tri_verts=np.asarray(mesh.faces, np.uint64, order="C")))
    return made if made.status() == manifold3d.Error.NoError and made.volume() > 0.0 else None


def deep_hits(moving: manifold3d.Manifold | None, fixed: manifold3d.Manifold | None, part: Body, other: Body,
              d: np.ndarray, end: float, contact: float) -> bool:
    """Whether moving `part` (solid `moving`) along the unit `d` by up to `end` collides with
    `other` (solid `fixed`), a pair that overlaps too deeply at rest for an inset: blocked
    only when both readings of the overlap (a pocket in `other`, or `part` cut to fit) gain
    more than a layer of the two chord errors and `contact` over the smaller silhouette.
    Open meshes (no solid) cannot be judged this way and do not block."""
    if moving is None or fixed is None:
        return False
    pocket, cut = fixed - moving, moving - fixed
    areas = [0.5 * float(np.abs(b.face_normals @ d) @ b.mesh.area_faces) for b in (part, other)]
    area = max(min(areas), 1e-12)
    allowance = (part.chord + other.chord + contact) * area
    thickness = min(moving.volume() / max(areas[0], 1e-12), fixed.volume() / max(areas[1], 1e-12))
    count = int(min(max(np.ceil(end / max(0.25 * thickness, 1e-9)), 1), _DEEP_SAMPLES))
    pocket_clear = cut_clear = True
    for t in np.linspace(end / count, end, count):
        shift = (d * t).tolist()
        pocket_clear = pocket_clear and (moving.translate(shift) ^ pocket).volume() <= allowance
        cut_clear = cut_clear and (cut.translate(shift) ^ fixed).volume() <= allowance
        if not (pocket_clear or cut_clear):
            return True
    return False
