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

import itertools
import time
from dataclasses import dataclass

import coal
import manifold3d
import numpy as np

from ..model.assembly import Assembly
from ..tolerances import TOLERANCES, Tolerances, mm_per_unit
from .frames import box_in_frame, frame
from .rays import entering_hits
from .rest import Body, build_body, bvh, deep_hits, interfering_pairs, solid, tessellation_pairs

__all__ = ["Sweep", "CollisionWorld", "ConvexPiece", "convex_solid"]

#: Probe rays, spread over a part's samples, that decide whether it lies wholly inside
#: another's swept volume (odd, so that a majority exists).
_PROBES = 9
#: Pair verdicts kept (some 200 bytes each) before the cache starts over.
_PAIR_CACHE = 2_000_000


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
        started = time.perf_counter()
        self.tolerances = tolerances
        self.interference = float(interference)
        self.scale = max(assembly.diagonal, 1e-9)
        self.contact = max(tolerances.contact, 1e-7 * self.scale)
        self.shrink = 0.5 * (self.contact + self.interference)
        rng = np.random.default_rng(seed)
        mm = mm_per_unit(assembly.units)
        self.bodies: dict[str, Body] = {
            part.name: build_body(part, self.shrink, n_samples, int(rng.integers(2**31)),
                                  tolerances.linear(part.diagonal * mm) / mm)
            for part in assembly.parts}
        #: part names in assembly order, and each one's index
        self.names = list(self.bodies)
        self.index = {name: k for k, name in enumerate(self.names)}
        self._name_array = np.array(self.names)
        hulls = [self.bodies[n].hull for n in self.names]
        self._hull_points = np.vstack(hulls)
        self._hull_starts = np.cumsum([0] + [len(h) for h in hulls[:-1]]).astype(np.int64)
        self._frame_boxes: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        #: pair -> {part: (its pair-specific inset vertices, their BVH)} for the part(s)
        #: shrunk for that pair: interfering pairs and tessellation contacts
        self.allowance: dict[frozenset, dict[str, tuple[np.ndarray, coal.BVHModelOBBRSS]]]
        self._swept_cache: dict[tuple, tuple | None] = {}
        #: (part, other, direction bytes, end) -> whether that pair sweep hits; a pair's verdict
        #: never depends on the other parts in place, and a planner asks the same pairs round
        #: after round as its neighbours leave
        self._pair_cache: dict[tuple, bool] = {}
        #: (part, other, (direction, distance)) -> whether that pair overlaps after the move (nudge)
        self._nudge_cache: dict[tuple, bool] = {}
        self._nudges_sent = 0  # of _nudge_cache, by new_nudge_verdicts
        self._aabbs: np.ndarray | None = None  # (n, 2, 3) lo, hi of every part, for nudges
        self._witnesses_of: dict[str, np.ndarray] = {}
        self._solids: dict[str, manifold3d.Manifold | None] = {}
        self._hull_solids: dict[int, coal.ConvexBase] = {}
        self.interfering, self.allowance = interfering_pairs(self.bodies, self.shrink, self.contact, self.scale)
        #: pairs in contact at rest within their tessellation error (fits), judged with both
        #: parts inset by their chord error
        self.tessellation_contacts, chord = tessellation_pairs(self.bodies, self.interfering, self.shrink)
        self.allowance.update(chord)
        #: wall seconds the build took (a stage that is handed a built world still counts it)
        self.build_s = time.perf_counter() - started

    # -- start state ------------------------------------------------------------------------

    # -- start state ------------------------------------------------------------------------
    @property
    def deep(self) -> frozenset:
        """Interfering pairs too deep for an inset allowance; judged on exact volumes."""
        return frozenset(p for p in self.interfering if p not in self.allowance)

    def _deep_hits(self, part: str, other: str, d: np.ndarray, end: float) -> bool:
        """Whether moving `part` along `d` by up to `end` collides with `other`, a pair too
        deep for an inset (:func:`~glare.geometry.rest.deep_hits`); solids built once."""
        for name in (part, other):
            if name not in self._solids:
                self._solids[name] = solid(self.bodies[name])
        return deep_hits(self._solids[part], self._solids[other], self.bodies[part], self.bodies[other], d, end,
                         self.contact)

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

    # -- small moves ----------------------------------------------------------------------
    def nudge(self, part: str, direction, distance: float, obstacles) -> tuple[str, ...]:
        """The parts of `obstacles` that `part` overlaps once moved by `distance` along `direction`.

        What stops a part within that travel (a pin dropping in its bore, a box pushed into a
        wall), with the rest allowances of a sweep: contact, tessellation and inset fits. A
        static test at the end of the move: for a travel below the thickness of any part it
        could pass, that is what a sweep would find. Each pair is judged on its own, so the
        blockers among a subset of `obstacles` are those of these in it.

        Parameters
        ----------
        part : str
        direction : (3,) float
            World frame; normalised here.
        distance : float
            Travel, units.
        obstacles : iterable of str
            `part` itself is skipped (a set is used as it is).

        Returns
        -------
        tuple of str
            In name order. Pairs that overlap at rest deeper than any inset count as blocked.
        """
        d = np.asarray(direction, dtype=np.float64)
        offset = d / np.linalg.norm(d) * float(distance)
        body = self.bodies[part]
        lo, hi = np.minimum(body.lo, body.lo + offset), np.maximum(body.hi, body.hi + offset)
        move = coal.Transform3s(np.eye(3), offset)
        if self._aabbs is None:
            self._aabbs = np.array([[self.bodies[n].lo, self.bodies[n].hi] for n in self.names]).reshape(-1, 2, 3)
        near = ((self._aabbs[:, 0] <= hi + self.contact) & (self._aabbs[:, 1] >= lo - self.contact)).all(axis=1)
        # A set is used as it is (the stability check asks about every part in place, for
        # every part and gravity direction).
        wanted = obstacles if isinstance(obstacles, (set, frozenset)) else set(obstacles)
        # Rounded as the swept BVHs are (and -0.0 made 0.0): the same axis reached from two
        # up frames differs in its last bits.
        key = ((np.round(d / np.linalg.norm(d), 12) + 0.0).tobytes(), float(distance))
        if len(self._nudge_cache) > _PAIR_CACHE:
            self._nudge_cache.clear()
        out = []
        for other in sorted(self.names[k] for k in np.flatnonzero(near) if self.names[k] in wanted
                            and self.names[k] != part):
            # Each up axis the stability check tries nudges along its own gravity directions,
            # but the horizontal ones recur (+x is horizontal under +-y and +-z), and every
            # stage after the planner asks again: a pair's verdict is kept.
            hit = self._nudge_cache.get((part, other, key))
            if hit is None:
                hit = self._nudge_cache[(part, other, key)] = self._nudge_hits(part, other, move)
            if hit:
                out.append(other)
        return tuple(out)

    def new_nudge_verdicts(self) -> dict[tuple, bool]:
        """The nudge verdicts this world found since the last call (all of them the first
        time): a worker's, for the parent's copy of the world (:meth:`learn_nudge_verdicts`)."""
        cache = self._nudge_cache
        if self._nudges_sent > len(cache):  # the cache started over
            self._nudges_sent = 0
        found = dict(itertools.islice(cache.items(), self._nudges_sent, None))
        self._nudges_sent = len(cache)
        return found

    def learn_nudge_verdicts(self, verdicts: dict[tuple, bool]) -> None:
        """Keep `verdicts` another copy of this world found (:meth:`new_nudge_verdicts`): a
        pair's verdict does not depend on which process judged it."""
        if len(self._nudge_cache) + len(verdicts) > _PAIR_CACHE:
            self._nudge_cache.clear()
        self._nudge_cache.update(verdicts)

    def _nudge_hits(self, part: str, other: str, move: coal.Transform3s) -> bool:
        pair = frozenset((part, other))
        moving, fixed = self.bodies[part].bvh, self.bodies[other].bvh
        if pair in self.allowance:
            entry = self.allowance[pair]
            moving = entry[part][1] if part in entry else moving
            fixed = entry[other][1] if other in entry else fixed
        elif pair in self.interfering:
            return True
        return bool(coal.collide(moving, move, fixed, coal.Transform3s(), coal.CollisionRequest(),
                                 coal.CollisionResult()))

    # -- convex solids (a hand's pieces, swept) ---------------------------------------------
    def convex_hits(self, hulls, obstacles, *, stop_at_first: bool = False) -> list[tuple[int, str]]:
        """Which of `obstacles` each convex solid of `hulls` overlaps.

        A hand's boxes are convex, and so is a box swept along a straight line (the hull of
        its corners at both ends), so approach, closing and removal of a hand are each one
        convex solid per piece. Parts are their shrunk BVHs: a pad resting on a face, or a
        finger sliding along one, is within the contact tolerance and does not collide.

        Parameters
        ----------
        hulls : sequence of (k, 3) float or ConvexPiece
            Points whose convex hull is each solid, world frame, units (a
            :class:`ConvexPiece` keeps its coal solid for the next query).
        obstacles : iterable of str
            Parts in place (a set is used as it is).
        stop_at_first : bool
            Return at the first overlap found.

        Returns
        -------
        list of (int, str)
            ``(index into hulls, part)`` for every overlapping pair, in hull then assembly order.
        """
        if self._aabbs is None:
            self._aabbs = np.array([[self.bodies[n].lo, self.bodies[n].hi] for n in self.names]).reshape(-1, 2, 3)
        # A set, looked up only for the parts near a piece (a hand is asked about a state of a
        # thousand parts tens of thousands of times).
        wanted = obstacles if isinstance(obstacles, (set, frozenset)) else set(obstacles)
        out = []
        for k, piece in enumerate(hulls):
            piece = piece if isinstance(piece, ConvexPiece) else ConvexPiece(piece)
            # Broad phase: only parts whose boxes the solid's box meets (the pieces far from
            # everything cost one box test).
            meets = ((self._aabbs[:, 0] < piece.hi) & (self._aabbs[:, 1] > piece.lo)).all(axis=1)
            near = [j for j in np.flatnonzero(meets) if self.names[j] in wanted]
            if not near:
                continue
            # A piece meets a part or not whatever else is in place, and a hand's pieces are
            # asked again each time the parts near them change: the verdicts are kept (for
            # this world only: a subset's world insets its parts by other amounts).
            if piece.world is not self:
                piece.world, piece.verdicts = self, {}
            for j in near:
                hit = piece.verdicts.get(j)
                if hit is None:
                    hit = piece.verdicts[j] = self._convex_hit(piece, j)
                if hit:
                    out.append((k, self.names[j]))
                    if stop_at_first:
                        return out
        return out

    def _convex_hit(self, piece: ConvexPiece, j: int) -> bool:
        """Whether the convex solid `piece` overlaps part `j` (its index)."""
        identity = coal.Transform3s()
        body = self.bodies[self.names[j]]
        solid = piece.solid
        # A solid apart from the part's convex hull is apart from the part: one GJK instead
        # of a walk of the part's BVH (a hand is often far bigger than a part).
        if not coal.collide(solid, identity, self._hull_solid(j), identity, coal.CollisionRequest(),
                            coal.CollisionResult()):
            return False
        hit = coal.collide(solid, identity, body.bvh, identity, coal.CollisionRequest(), coal.CollisionResult())
        # A solid wholly inside a part crosses none of its triangles; its centre then lies
        # inside the part.
        if not hit and np.all(piece.lo > body.lo) and np.all(piece.hi < body.hi):
            hit = bool(body.mesh.contains(piece.points.mean(axis=0)[None])[0])
        return bool(hit)

    def _hull_solid(self, index: int):
        """The convex hull of part `index` as a coal solid (built on first use)."""
        if index not in self._hull_solids:
            self._hull_solids[index] = convex_solid(self.bodies[self.names[index]].hull)
        return self._hull_solids[index]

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
        key = d.tobytes()
        if len(self._pair_cache) > _PAIR_CACHE:
            self._pair_cache.clear()
        for k in order:
            name = self.names[found[k]]
            end = float(ends[k]) + self.contact
            pair = (part, name, key, end)
            hit = self._pair_cache.get(pair)
            if hit is None:
                hit = self._pair_cache[pair] = self._pair_hits(part, name, d, end)
            if hit:
                blockers.append(name)
                if stop_at_first:
                    break
        return Sweep(not blockers, tuple(sorted(blockers)), float(np.max(ends, initial=0.0)))

    def _silhouette(self, part: str, d: np.ndarray, vertices=None, tag: str = ""):
        """The silhouette edges of `part` (shrunk, or `vertices`) along `d`: ``(a, b, lo, hi)``,
        their ends (m, 3) and the bounds (m, 3) of the parallelogram each sweeps across the
        whole assembly, in the frame of `d` (rows u, v, d of :func:`frame`); None without
        any. An edge counts when its two faces do not both face the same way along d and are
        not coplanar, and it does not run along d.

        Sweeping further than needed is harmless (beyond an obstacle there is nothing of it to
        meet), so one set per part and direction serves every state; they are cached.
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
        found = None
        if len(edges):
            vertices = body.shrunk if vertices is None else vertices
            a, b = vertices[edges[:, 0]], vertices[edges[:, 1]]
            along = np.abs(np.einsum("ij,j->i", b - a, d)) / np.maximum(np.linalg.norm(b - a, axis=1), 1e-300)
            a, b = a[along < 1.0 - 1e-9], b[along < 1.0 - 1e-9]
            if len(a):
                axes = frame(d)
                fa, fb = a @ axes.T, b @ axes.T
                lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
                hi[:, 2] += length
                found = (np.ascontiguousarray(a), np.ascontiguousarray(b), lo, hi)
        self._swept_cache[key] = found
        return found

    def _swept(self, part: str, d: np.ndarray, against: np.ndarray, vertices=None,
               tag: str = "") -> coal.BVHModelOBBRSS | None:
        """BVH of the silhouette of `part` swept along `d` across the whole assembly (one
        parallelogram per edge of :meth:`_silhouette`), less the parallelograms whose bounds
        in the frame of `d` miss those of the points `against` (k, 3) (the obstacle's mesh)
        by more than twice the contact tolerance; None when none is left.

        A parallelogram that meets a triangle of the obstacle shares a point with it, which
        lies in both bounds in any frame: the parallelograms left out cannot meet it, so coal
        finds the same contacts in this smaller BVH, and a big part swept past a small one
        builds a few parallelograms instead of its whole silhouette.
        """
        found = self._silhouette(part, d, vertices, tag)
        if found is None:
            return None
        a, b, lo, hi = found
        projected = against @ frame(d).T
        margin = 2.0 * self.contact
        near = (np.all(lo <= projected.max(axis=0) + margin, axis=1)
                & np.all(hi >= projected.min(axis=0) - margin, axis=1))
        if not near.any():
            return None
        a, b = a[near], b[near]
        n = len(a)
        offset = d * (1.01 * self.scale + self.contact)
        vertices = np.vstack([a, b, a + offset, b + offset])
        i = np.arange(n)
        faces = np.vstack([np.column_stack([i, i + n, i + 3 * n]), np.column_stack([i, i + 3 * n, i + 2 * n])])
        return bvh(vertices, faces)

    def _pair_hits(self, part: str, other: str, d: np.ndarray, end: float) -> bool:
        pair = frozenset((part, other))
        # The obstacle as its BVH holds it, and its vertices (what the sweep is cut to).
        fixed, against = self.bodies[other].bvh, self.bodies[other].shrunk
        if pair in self.allowance:
            entry = self.allowance[pair]
            if other in entry:
                against, fixed = entry[other]
            if part not in entry:
                moving = self._swept(part, d, against)
            elif pair in self.tessellation_contacts:
                # Vertices set deeper than the two chord errors cannot lie in a tessellation
                # overlap, so one that enters the other part is a collision. Coal alone can miss one: a
                # silhouette sweeping exactly along a facet of a hole of the same facets (a
                # rivet pushed sideways in its hole) crosses the wall at a facet's edge.
                if (self._rays_enter(part, other, d, end, origins=self._witnesses(part))
                        or self._rays_enter(other, part, -d, end, origins=self._witnesses(other))):
                    return True
                moving = self._swept(part, d, against, entry[part][0], tag="chord")
            else:
                moving = self._swept(part, d, against, entry[part][0], tag=other)
        elif pair in self.interfering:
            return self._deep_hits(part, other, d, end)
        else:
            # A sample of either part that enters the other is a witness: blocked, no BVH needed.
            # Only a sweep no sample finds blocked goes to coal, which decides exactly.
            if self._rays_enter(part, other, d, end) or self._rays_enter(other, part, -d, end):
                return True
            moving = self._swept(part, d, against)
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

    def _witnesses(self, name: str) -> np.ndarray:
        """(n, 3) the vertices of part `name` set deeper than its chord error plus the largest
        of its tessellation partners': outside every overlap of facets it can have (built once)."""
        if name not in self._witnesses_of:
            partners = [self.bodies[b].chord for p in self.tessellation_contacts if name in p for b in p if b != name]
            body = self.bodies[name]
            self._witnesses_of[name] = body.inset(2.0 * self.shrink + body.chord + max(partners, default=0.0))
        return self._witnesses_of[name]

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


class ConvexPiece:
    """A convex solid given by points (k, 3): their bounding box now, their coal hull on first
    use, so a solid tested again and again is built once."""

    __slots__ = ("points", "lo", "hi", "_solid", "world", "verdicts")

    def __init__(self, points) -> None:
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.lo, self.hi = self.points.min(axis=0), self.points.max(axis=0)
        self._solid = None
        #: part index in `world` -> whether this solid overlaps that part (CollisionWorld.convex_hits)
        self.world = None
        self.verdicts: dict[int, bool] = {}

    def __reduce__(self):
        # Its coal solid and the verdicts of its world stay in this process.
        return ConvexPiece, (self.points,)

    @property
    def solid(self) -> coal.ConvexBase:
        if self._solid is None:
            self._solid = convex_solid(self.points)
        return self._solid


def convex_solid(points: np.ndarray) -> coal.ConvexBase:
    """The convex hull of `points` (k, 3) as a coal solid (k >= 4, not all in one plane), by
    coal's own qhull."""
    vertices = coal.StdVec_Vec3s()
    vertices.extend(np.ascontiguousarray(points, dtype=np.float64))
    return coal.Convex.convexHull(vertices, False, None)
