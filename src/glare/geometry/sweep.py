"""Collision-checked translation: sweeps with coal BVHs (the planner's judge).

Each part gets one coal ``BVHModelOBBRSS``, built once and moved with transforms. Its mesh is
shrunk (every face plane moved inward, see :func:`~glare.geometry.sampling.inset_vertices`)
by half of ``tolerances.contact + interference``, so two parts that only touch are apart by
at least the contact tolerance (coal reports touching faces as colliding) and overlaps
shallower than the ``interference`` allowance are ignored. The broad phase projects every
part's convex hull into the direction's frame at once (:meth:`CollisionWorld.boxes_in`).

A sweep of part P along a unit direction d, until P is past every obstacle, is exact for
polyhedra and needs no time steps (coal has no continuous collision in Python, and sampled
steps jump over thin bars):

* Pairs apart at the start. The boundary of the volume P sweeps lies in P at the start, P at
  the end (past every obstacle, so empty of them) and the sweep of P's silhouette edges along
  d (edges between a face that faces d and one that does not, plus open boundary edges). So
  P hits Q iff Q's surface crosses the parallelograms those edges sweep -- one coal BVH per
  sweep, built from the shrunk mesh, so sliding along a touching face is no hit -- or Q lies
  wholly inside the swept volume, which rays from points of Q along -d decide (the majority
  of nine: one alone may start on a face P touches, or in a tessellation overlap).
* Pairs that already interpenetrate at the start (screws modelled at nominal diameter in
  smaller holes, press fits) are judged by new penetration only. The smaller part of the
  pair gets a pair-specific inset: the least depth (bisection with coal) that separates the
  two at rest, plus 10 % (when no inset of it alone does, both are inset by half). A screw
  then leaves its hole along the axis, but moved sideways it still meets the hole wall. Pairs that overlap deeper than a fifth of the smaller part's
  thinnest extent (``CollisionWorld.deep``) are no thread or press fit but two parts in one
  place, a part sunk in a pocket that was never modelled, or a tube pressed into a smaller
  hole. No inset separates them, so they are judged on exact volumes (manifold3d): at
  positions a quarter of the thinner part's mean thickness apart, the moving part may not
  enter the obstacle less the moving part at rest (the obstacle has a pocket), or the moving
  part less the obstacle may not enter the obstacle (the part was cut to fit), by more than
  a layer of the two chord errors over the smaller silhouette. Either reading clear is
  clear; pushed deeper, both collide.
* Tessellation error. Two facetted cylinders of one exact fit (a pin in its bushing, a shaft
  in a bearing) overlap or gap by up to the chord error (sagitta) of their facets, and a
  direction fitted to a mesh is off the true axis by a few 1e-5 rad, so the pin's facets
  graze the bushing's along the way. Pairs in contact at rest, within the sum of their chord
  errors (:func:`~glare.geometry.sampling.chord_error`), are therefore judged with both parts inset by their own
  chord error, capped at the ISO 2768 deviation of the tolerance class for the part's size:
  new penetration up to the tessellation error is mesh noise, deeper is a collision (a
  bushing wall is far thicker than its facets' sagitta, so a pin moved sideways still hits).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import manifold3d
import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from ..model.assembly import Assembly
from ..tolerances import TOLERANCES, Tolerances, mm_per_unit
from .frames import box_in_frame, frame
from .rays import entering_hits, mesh_scene
from .sampling import chord_error, inset_offsets, inset_samples

__all__ = ["Sweep", "CollisionWorld"]

#: Most positions along a sweep at which a deeply overlapping pair's volumes are compared.
_DEEP_SAMPLES = 200

#: Probe rays, spread over a part's samples, that decide whether it lies wholly inside
#: another's swept volume (odd, so that a majority exists).
_PROBES = 9


@dataclass(frozen=True, slots=True)
class Sweep:
    """Result of sweeping one part along one direction.

    Attributes
    ----------
    free : bool
        No obstacle was hit.
    blockers : tuple of str
        Parts hit (all of them, or the first one with ``stop_at_first``), in name order.
    distance : float
        Travel until the part is past every obstacle whose shadow it overlaps (units).
    """

    free: bool
    blockers: tuple[str, ...]
    distance: float


@dataclass
class _Body:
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


def _bvh(vertices: np.ndarray, faces: np.ndarray) -> coal.BVHModelOBBRSS:
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(faces), len(vertices))
    model.addVertices(np.ascontiguousarray(vertices, dtype=np.float64))
    model.addTriangles(np.ascontiguousarray(faces, dtype=np.int32))
    model.endModel()
    return model


def _translation(offset: np.ndarray) -> coal.Transform3s:
    tf = coal.Transform3s()
    tf.setTranslation(np.asarray(offset, dtype=np.float64))
    return tf


class CollisionWorld:
    """Every part of an assembly as a coal BVH, built once, for translation sweeps.

    Parameters
    ----------
    assembly : Assembly
    tolerances : Tolerances
        ``contact``: touching parts closer than this do not collide.
    interference : float
        Overlap depth (units) that is ignored everywhere, for modelled threads and sloppy CAD.
    n_samples : int
        Area samples per part (beside its vertices) for the new-penetration test.
    seed : int
        Seeds the area samples.
    """

    def __init__(self, assembly: Assembly, *, tolerances: Tolerances = TOLERANCES, interference: float = 0.0,
                 n_samples: int = 400, seed: int = 0) -> None:
        self.tolerances = tolerances
        self.interference = float(interference)
        self.scale = max(assembly.diagonal, 1e-9)
        self.contact = max(tolerances.contact, 1e-7 * self.scale)
        self.shrink = 0.5 * (self.contact + self.interference)
        rng = np.random.default_rng(seed)
        mm = mm_per_unit(assembly.units)
        self.bodies: dict[str, _Body] = {}
        for part in assembly.parts:
            mesh = trimesh.Trimesh(part.vertices, part.triangles, process=True, validate=False)
            offsets = inset_offsets(mesh)
            shrunk = mesh.vertices + self.shrink * offsets
            samples = inset_samples(mesh, n_samples, 2.0 * self.shrink, int(rng.integers(2**31)), offsets)
            try:
                hull = mesh.vertices[ConvexHull(mesh.vertices).vertices]
            except QhullError:  # flat or degenerate parts: all vertices bound as well
                hull = mesh.vertices
            edges = mesh.edges_sorted
            unique, counts = np.unique(edges, axis=0, return_counts=True)
            self.bodies[part.name] = _Body(
                part.name, _bvh(shrunk, mesh.faces), np.asarray(hull, dtype=np.float64),
                mesh.vertices.min(axis=0), mesh.vertices.max(axis=0), samples, mesh,
                shrunk, np.asarray(mesh.face_normals), np.asarray(mesh.face_adjacency),
                np.asarray(mesh.face_adjacency_edges), unique[counts == 1], offsets,
                chord=min(chord_error(mesh), tolerances.linear(part.diagonal * mm) / mm),
            )
        #: part names in assembly order, and each one's index
        self.names = list(self.bodies)
        self.index = {name: k for k, name in enumerate(self.names)}
        self._name_array = np.array(self.names)
        hulls = [self.bodies[n].hull for n in self.names]
        self._hull_points = np.vstack(hulls)
        self._hull_starts = np.cumsum([0] + [len(h) for h in hulls[:-1]]).astype(np.int64)
        self._frame_boxes: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        #: interfering pair -> {part: (its pair-specific inset vertices, their BVH)} for the
        #: part(s) shrunk for that pair
        self.allowance: dict[frozenset, dict[str, tuple[np.ndarray, coal.BVHModelOBBRSS]]] = {}
        self._swept_cache: dict[tuple, coal.BVHModelOBBRSS | None] = {}
        self._solids: dict[str, manifold3d.Manifold | None] = {}
        self.interfering = self._find_interfering()
        #: pairs in contact at rest within their tessellation error (fits), judged with both
        #: parts inset by their chord error
        self.tessellation_contacts = self._find_tessellation_contacts()

    # -- start state ------------------------------------------------------------------------
    def _find_interfering(self) -> frozenset:
        """Pairs whose shrunk meshes already intersect at the assembled pose.

        For each, the smaller part (by bounding box) gets a pair-specific inset: the least
        extra depth (bisection with coal) at which the two no longer intersect, plus 10 %.
        Sweeps of that pair use it, so a screw modelled at nominal size leaves its smaller
        hole along the axis but still hits the hole wall when moved sideways.
        """
        names = list(self.bodies)
        # Bounds of the shrunk meshes the BVHs hold: parts that only touch are apart there.
        lo = np.array([self.bodies[n].shrunk.min(axis=0) for n in names])
        hi = np.array([self.bodies[n].shrunk.max(axis=0) for n in names])
        overlap = np.all(lo[:, None, :] <= hi[None, :, :], axis=2) & np.all(lo[None, :, :] <= hi[:, None, :], axis=2)
        identity = coal.Transform3s()
        pairs = set()
        for i, j in zip(*np.nonzero(np.triu(overlap, 1))):
            a, b = self.bodies[names[i]], self.bodies[names[j]]
            if not coal.collide(a.bvh, identity, b.bvh, identity, coal.CollisionRequest(), coal.CollisionResult()):
                continue
            pair = frozenset((a.name, b.name))
            pairs.add(pair)
            small, big = sorted((a, b), key=lambda body: (float(np.prod(body.hi - body.lo)), body.name))
            # First the smaller part alone (a screw in its hole), else both by half (a part
            # sunk into a thin-walled one, whose walls an inset of the small one cannot clear).
            for shrunk, share in (((small,), 1.0), ((small, big), 0.5)):
                depth = self._separating_inset(shrunk, share, small, big)
                if depth is not None:
                    # New penetration up to the tessellation error is mesh noise here too.
                    depth = max(depth, (small.chord + big.chord) / share / len(shrunk))
                    entry = {}
                    for body in shrunk:
                        vertices = body.inset(self.shrink + share * depth)
                        entry[body.name] = (vertices, _bvh(vertices, body.mesh.faces))
                    self.allowance[pair] = entry
                    break
        return frozenset(pairs)

    def _separating_inset(self, shrunk, share: float, small: _Body, big: _Body) -> float | None:
        """Least extra inset (units; each of `shrunk` moves ``share`` of it) that clears the
        pair at rest; None above the cap."""
        identity = coal.Transform3s()

        def clear(depth: float) -> bool:
            models = [_bvh(b.inset(self.shrink + share * depth), b.mesh.faces) if b in shrunk else b.bvh
                      for b in (small, big)]
            return not coal.collide(models[0], identity, models[1], identity, coal.CollisionRequest(),
                                    coal.CollisionResult())

        # Deeper than a fifth of the part's thinnest extent is not a modelled thread or a press fit.
        cap = 0.2 * float(np.min(small.hi - small.lo))
        lo, hi = 0.0, max(4.0 * self.contact, 1e-4 * self.scale)
        while not clear(hi):
            if hi >= cap:
                return None
            lo, hi = hi, min(4.0 * hi, cap)
        for _ in range(4):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if clear(mid) else (mid, hi)
        return 1.1 * hi

    def _find_tessellation_contacts(self) -> frozenset:
        """Pairs apart at rest but closer than the sum of their chord errors (a facetted pin
        in a facetted bushing of the same radius); each gets an allowance entry that insets
        both parts by their own chord error."""
        names = [n for n in self.bodies if self.bodies[n].chord > 0.0]
        if len(names) < 2:
            return frozenset()
        reach = np.array([self.bodies[n].chord for n in names])
        lo = np.array([self.bodies[n].lo for n in names]) - reach[:, None]
        hi = np.array([self.bodies[n].hi for n in names]) + reach[:, None]
        overlap = np.all(lo[:, None, :] <= hi[None, :, :], axis=2) & np.all(lo[None, :, :] <= hi[:, None, :], axis=2)
        identity = coal.Transform3s()
        pairs = set()
        for i, j in zip(*np.nonzero(np.triu(overlap, 1))):
            a, b = self.bodies[names[i]], self.bodies[names[j]]
            pair = frozenset((a.name, b.name))
            if pair in self.interfering:
                continue
            # Closer than the margin is a collision for coal, cheaper to answer than a distance.
            # The shrunk meshes are 2 × shrink further apart than the parts.
            request = coal.CollisionRequest()
            request.security_margin = a.chord + b.chord + 2.0 * self.shrink
            if coal.collide(a.bvh, identity, b.bvh, identity, request, coal.CollisionResult()):
                self.allowance[pair] = {body.name: self._tessellation_inset(body) for body in (a, b)}
                pairs.add(pair)
        return frozenset(pairs)

    def _tessellation_inset(self, body: _Body) -> tuple[np.ndarray, coal.BVHModelOBBRSS]:
        """The part inset by its chord error (on top of the contact shrink), built once."""
        if body._tessellation is None:
            vertices = body.inset(self.shrink + body.chord)
            body._tessellation = (vertices, _bvh(vertices, body.mesh.faces))
        return body._tessellation

    @property
    def deep(self) -> frozenset:
        """Interfering pairs too deep for an inset allowance; judged on exact volumes."""
        return frozenset(p for p in self.interfering if p not in self.allowance)

    def _solid(self, name: str) -> manifold3d.Manifold | None:
        """Part `name` as a closed manifold (built once), or None for an open mesh."""
        if name not in self._solids:
            mesh = self.bodies[name].mesh.copy()
            trimesh.repair.fix_normals(mesh, multibody=True)
            solid = manifold3d.Manifold(manifold3d.Mesh64(
                vert_properties=np.asarray(mesh.vertices, np.float64, order="C"),
                tri_verts=np.asarray(mesh.faces, np.uint64, order="C")))
            ok = solid.status() == manifold3d.Error.NoError and solid.volume() > 0.0
            self._solids[name] = solid if ok else None
        return self._solids[name]

    def _deep_hits(self, part: str, other: str, d: np.ndarray, end: float) -> bool:
        """Whether moving `part` along `d` by up to `end` collides with `other`, a pair that
        overlaps too deeply at rest for an inset: blocked only when both readings of the
        overlap (a pocket in `other`, or `part` cut to fit) gain more than the allowance.
        Open meshes cannot be judged this way and do not block."""
        moving, fixed = self._solid(part), self._solid(other)
        if moving is None or fixed is None:
            return False
        pocket, cut = fixed - moving, moving - fixed
        bodies = (self.bodies[part], self.bodies[other])
        areas = [0.5 * float(np.abs(b.face_normals @ d) @ b.mesh.area_faces) for b in bodies]
        area = max(min(areas), 1e-12)
        allowance = (bodies[0].chord + bodies[1].chord + self.contact) * area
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

    def is_interfering(self, a: str, b: str) -> bool:
        return frozenset((a, b)) in self.interfering

    # -- geometry in a direction frame --------------------------------------------------------
    def boxes_in(self, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``lo, hi`` (n, 3) of every part (in :attr:`names` order) in the frame of the unit
        `direction` (rows u, v, d of :func:`frame`): one product over all convex hulls, kept
        for the last directions asked (a try and its step sweep the same ones)."""
        key = tuple(np.round(direction, 12))
        if key not in self._frame_boxes:
            if len(self._frame_boxes) > 256:
                self._frame_boxes.clear()
            projected = self._hull_points @ frame(direction).T
            self._frame_boxes[key] = (np.minimum.reduceat(projected, self._hull_starts, axis=0),
                                      np.maximum.reduceat(projected, self._hull_starts, axis=0))
        return self._frame_boxes[key]

    def _ahead(self, part: str, d: np.ndarray, obstacles, margin: float):
        """Indices of `obstacles` whose box shadow overlaps `part`'s and that reach further along
        `d` than `part`'s back plus `margin`, with their ``lo, hi`` boxes and `part`'s."""
        lo, hi = self.boxes_in(d)
        own = self.index[part]
        found = np.fromiter((self.index[n] for n in obstacles if n != part), dtype=np.int64)
        gap = self.contact
        keep = (np.all(lo[found, :2] < hi[own, :2] - gap, axis=1) & np.all(lo[own, :2] < hi[found, :2] - gap, axis=1)
                & (hi[found, 2] > lo[own, 2] + margin))
        return found[keep], lo, hi, own

    def clear_distance(self, part: str, direction, obstacles) -> float:
        """Travel along `direction` until `part` is past every obstacle whose shadow it overlaps."""
        d = np.asarray(direction, dtype=np.float64)
        found, lo, hi, own = self._ahead(part, d / np.linalg.norm(d), obstacles, 0.0)
        return float(max(np.max(hi[found, 2] - lo[own, 2], initial=0.0), 0.0))

    # -- sweeps ----------------------------------------------------------------------------
    def sweep(self, part: str, direction, obstacles, *, stop_at_first: bool = False) -> Sweep:
        """Sweep `part` along the unit `direction` against `obstacles` (part names).

        Parameters
        ----------
        part : str
        direction : (3,) float
            Unit vector, world frame.
        obstacles : iterable of str
            Parts in place; `part` itself is skipped.
        stop_at_first : bool
            Return at the first blocker (its name only) instead of collecting all.

        Returns
        -------
        Sweep
        """
        d = np.asarray(direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        found, lo, hi, own = self._ahead(part, d, obstacles, self.contact)
        start = lo[found, 2] - hi[own, 2]
        ends = hi[found, 2] - lo[own, 2]
        # Nearest obstacles first: blockers are usually close, so stop_at_first returns early.
        order = np.lexsort((self._name_array[found], start))
        blockers = []
        for k in order:
            name = self.names[found[k]]
            if self._pair_hits(part, name, d, float(ends[k]) + self.contact):
                blockers.append(name)
                if stop_at_first:
                    break
        return Sweep(not blockers, tuple(sorted(blockers)), float(np.max(ends, initial=0.0)))

    def _swept(self, part: str, d: np.ndarray, vertices=None, tag: str = "") -> coal.BVHModelOBBRSS | None:
        """BVH of the silhouette of `part` (shrunk) swept along `d` across the whole assembly:
        one parallelogram per edge whose two faces do not both face the same way along d and
        are not coplanar.

        Sweeping further than needed is harmless (beyond an obstacle there is nothing of it to
        meet), so one BVH per part and direction serves every state; they are cached.
        """
        key = (part, tag, tuple(np.round(d, 12)))
        if key in self._swept_cache:
            return self._swept_cache[key]
        if len(self._swept_cache) > 4096:
            self._swept_cache.clear()
        length = 1.01 * self.scale + self.contact
        body = self.bodies[part]
        s = body.face_normals @ d
        pairs = body.adjacency
        keep = s[pairs[:, 0]] * s[pairs[:, 1]] <= 1e-12
        # Edges inside a flat face (coplanar neighbours) are not silhouette: a point the face
        # sweeps over without crossing its outline's sweep lies on the face at rest.
        keep &= np.einsum("ij,ij->i", body.face_normals[pairs[:, 0]], body.face_normals[pairs[:, 1]]) < 1.0 - 1e-9
        edges = np.vstack([body.adjacency_edges[keep], body.boundary_edges])
        if len(edges) == 0:
            self._swept_cache[key] = None
            return None
        vertices = body.shrunk if vertices is None else vertices
        a, b = vertices[edges[:, 0]], vertices[edges[:, 1]]
        along = np.abs(np.einsum("ij,j->i", b - a, d)) / np.maximum(np.linalg.norm(b - a, axis=1), 1e-300)
        a, b = a[along < 1.0 - 1e-9], b[along < 1.0 - 1e-9]
        if len(a) == 0:
            self._swept_cache[key] = None
            return None
        n = len(a)
        offset = d * length
        vertices = np.vstack([a, b, a + offset, b + offset])
        i = np.arange(n)
        faces = np.vstack([np.column_stack([i, i + n, i + 3 * n]), np.column_stack([i, i + 3 * n, i + 2 * n])])
        self._swept_cache[key] = model = _bvh(vertices, faces)
        return model

    def _pair_hits(self, part: str, other: str, d: np.ndarray, end: float) -> bool:
        pair = frozenset((part, other))
        fixed = self.bodies[other].bvh
        if pair in self.allowance:
            entry = self.allowance[pair]
            if part not in entry:
                moving = self._swept(part, d)
            elif pair in self.tessellation_contacts:
                moving = self._swept(part, d, entry[part][0], tag="chord")
            else:
                moving = self._swept(part, d, entry[part][0], tag=other)
            if other in entry:
                fixed = entry[other][1]
        elif pair in self.interfering:
            return self._deep_hits(part, other, d, end)
        else:
            # A sample of either part that enters the other is a witness: blocked, no BVH needed.
            # Only a sweep no sample finds blocked goes to coal, which decides exactly.
            if self._rays_enter(part, other, d, end) or self._rays_enter(other, part, -d, end):
                return True
            moving = self._swept(part, d)
        identity = coal.Transform3s()
        if moving is not None:
            if coal.collide(moving, identity, fixed, identity, coal.CollisionRequest(), coal.CollisionResult()):
                return True
        # The other part can lie wholly inside the swept volume without touching its boundary;
        # then a ray from any of its points enters `part`, and if it lies wholly outside, none
        # does. One probe is not enough: one on a face `part` touches meets it within the
        # numerical zero, and one in a tessellation overlap enters it by mesh noise. So the
        # majority of a spread of probes decides.
        samples = self.bodies[other].samples
        probes = samples[np.linspace(0, len(samples) - 1, _PROBES).astype(np.int64)]
        return self._rays_enter(other, part, -d, end, origins=probes, count=True) > _PROBES // 2

    def _rays_enter(self, part: str, other: str, d: np.ndarray, end: float, origins=None, count: bool = False):
        """Whether a sample of `part` moved along `d` by up to `end` enters `other` (with
        `count`, how many do).

        Samples lie slightly inside `part`; hits on back faces of `other` (a sample leaving
        material it started in) are stepped over, so only new penetration counts.
        """
        body, target = self.bodies[part], self.bodies[other]
        origins = body.samples if origins is None else origins
        # Only samples whose line along d can meet the other's box matter.
        axes = frame(d)
        box = box_in_frame(target.hull, axes)
        projected = origins @ axes.T
        keep = np.all((projected[:, :2] >= box[0, :2]) & (projected[:, :2] <= box[1, :2]), axis=1)
        keep &= projected[:, 2] <= box[1, 2]
        origins = origins[keep]
        if len(origins) == 0:
            return 0 if count else False
        skip = 1e-7 * self.scale
        hits = entering_hits(target.scene, target.lo, target.mesh.face_normals, origins, d, end, skip)
        return int(hits.sum()) if count else bool(hits.any())
