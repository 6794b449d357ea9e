"""Independent plan validator: dense ray sweeps, not the planner's coal BVHs.

The validator replays a plan step by step. For each step it sweeps the part along its
direction against every part still in place (all parts not yet removed, including those the
plan leaves), with a method that shares nothing with the planner's collision test:

* dense samples of each part's surface -- points along every edge (set inside along the
  sum of its two face normals), triangle centres and area samples (along the face normal) --
  set ``contact + interference`` inside the part;
* rays from the moving part's samples along +d against the parts in place, and from the
  samples of those parts that lie in its shadow along -d against the moving part;
* a ray that *enters* a part (meets a front face, d·n < 0) is a collision; back faces are
  stepped over.
* Two parts that already overlap at rest (a screw modelled at nominal size in its hole)
  are found by the validator itself (samples of one inside the other), and both are shrunk
  by half the least depth that separates them (its own bisection, + 25 %) before their
  sweep: penetration up to the overlap at rest is allowed for that pair, as in planning.
  Pairs that overlap deeper than a fifth of the thinner part's thinnest extent are two parts
  modelled in one place; as in planning they are not judged against each other.

Rays are unbounded: a sample can only reach a part ahead of it, so an entering hit at any
distance is a collision of the sweep to infinity. The step's ``distance`` is checked too: at
that distance the part must be past every part whose shadow it overlaps. Edge samples catch
edge-through-face crossings to within the sample spacing (``spacing`` × part diagonal). The
method relies on outward triangle normals; the readers produce those, and it tolerates open
meshes (no inside test is needed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

from ..errors import InputError, PlanFileError
from ..model.assembly import Assembly, Part, SurfaceType
from ..model.plan import Plan
from ..tolerances import TOLERANCES, Tolerances
from .collision import entering_hits, frame, inset_vertices, shadow_overlap

__all__ = ["StepFailure", "ValidationReport", "validate"]


@dataclass(frozen=True, slots=True)
class StepFailure:
    """One reason a plan is invalid.

    Attributes
    ----------
    index : int
        Step index, or -1 for a problem of the whole plan (a part left out, a false claim).
    part : str
    reason : str
        ``collision``, ``distance``, ``direction``, ``duplicate``, ``success``.
    hit : tuple of str
        Parts the sweep entered (``collision``) or is still inside the shadow of (``distance``).
    """

    index: int
    part: str
    reason: str
    hit: tuple[str, ...] = ()

    def __str__(self) -> str:
        where = f"step {self.index}" if self.index >= 0 else "plan"
        hits = f" (hits {', '.join(self.hit)})" if self.hit else ""
        return f"{where}: {self.part}: {self.reason}{hits}"


@dataclass(frozen=True, slots=True)
class ValidationReport:
    """Outcome of :func:`validate`.

    Attributes
    ----------
    valid : bool
        No failure: every step's sweep is collision-free and, if the plan claims success,
        every part is removed.
    failures : list of StepFailure
    checked : int
        Steps swept.
    """

    valid: bool
    failures: list[StepFailure]
    checked: int = 0

    def __bool__(self) -> bool:
        return self.valid


class _Mesh:
    """Plain arrays of a triangle mesh (trimesh's tracked arrays are slow to rebuild per shrink)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        self.faces = np.ascontiguousarray(faces, dtype=np.int64)
        tri = self.vertices[self.faces]
        normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        self.face_normals = normals / np.maximum(np.linalg.norm(normals, axis=1), 1e-300)[:, None]
        self.hi = self.vertices.max(axis=0)
        self.extents = self.hi - self.vertices.min(axis=0)


class _Samples:
    """Dense inside-offset surface samples and an embree scene of one part."""

    def __init__(self, mesh: trimesh.Trimesh, inset: float, spacing: float, max_samples: int, seed: int,
                 name: str = "") -> None:
        self.name = name
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True, validate=False)
        fn = np.asarray(mesh.face_normals)
        # Edge normals: the sum of the two adjacent face normals points into the material
        # for convex, concave and flat edges alike (vertex normals do not, at concave corners).
        # Open boundary edges have one face and no inward direction to trust: their faces'
        # area samples cover them.
        edges = np.asarray(mesh.face_adjacency_edges)
        edge_normal = fn[mesh.face_adjacency[:, 0]] + fn[mesh.face_adjacency[:, 1]]
        lengths = np.linalg.norm(mesh.vertices[edges[:, 1]] - mesh.vertices[edges[:, 0]], axis=1)
        counts = np.clip(np.floor(lengths / spacing).astype(np.int64), 1, 64)
        budget = max(max_samples - 2 * len(mesh.faces), len(edges))
        if counts.sum() > budget:
            counts = np.maximum(np.floor(counts * (budget / counts.sum())).astype(np.int64), 1)
        ei = np.repeat(np.arange(len(edges)), counts)
        # Fractions k / (c + 1), k = 1..c, for each edge's c interior points.
        starts = np.repeat(np.cumsum(counts) - counts, counts)
        k = np.arange(len(ei)) - starts + 1
        f = (k / (counts[ei] + 1.0))[:, None]
        a, b = edges[ei, 0], edges[ei, 1]
        area_points, tri = trimesh.sample.sample_surface(mesh, max(len(mesh.faces), 64), seed=seed)
        # Samples as weighted vertices, so that they follow the mesh when it is shrunk.
        faces = np.asarray(mesh.faces)
        bary = trimesh.triangles.points_to_barycentric(mesh.triangles[tri], area_points)
        self.index = np.vstack([np.column_stack([a, b, a]), faces, faces[tri]])
        self.weight = np.vstack([np.column_stack([1 - f[:, 0], f[:, 0], np.zeros(len(f))]),
                                 np.full((len(faces), 3), 1.0 / 3.0), bary])
        # Offsets that move every adjacent face plane by one unit: n for faces, and
        # (n1 + n2) / (1 + n1·n2) for edges (the corner of the two offset planes).
        dots = np.einsum("ij,ij->i", fn[mesh.face_adjacency[:, 0]], fn[mesh.face_adjacency[:, 1]])
        scale = 1.0 / np.maximum(1.0 + dots, 0.25)
        offsets = np.vstack([edge_normal[ei] * scale[ei, None], fn, fn[tri]])
        self.offsets, self.inset = offsets, inset
        self._trimesh = mesh
        self.shrink = 0.0
        self._set(_Mesh(mesh.vertices, mesh.faces))

    def _set(self, mesh: _Mesh) -> None:
        on_surface = np.einsum("nk,nkj->nj", self.weight, mesh.vertices[self.index])
        self.points = on_surface - self.offsets * self.inset
        self.mesh = mesh
        self.lo = mesh.vertices.min(axis=0)
        self.scene = rtcore_scene.EmbreeScene()
        TriangleMesh(scene=self.scene, vertices=(mesh.vertices - self.lo).astype(np.float32),
                     indices=mesh.faces.astype(np.int32))

    def shrunk(self, shrink: float) -> "_Samples":
        """The same part with every face moved `shrink` further inward (samples and mesh)."""
        out = object.__new__(_Samples)
        out.name, out.index, out.weight = self.name, self.index, self.weight
        out.offsets, out.inset, out._trimesh = self.offsets, self.inset, self._trimesh
        out.shrink = self.shrink + shrink
        out._set(_Mesh(inset_vertices(self._trimesh, out.shrink), self.mesh.faces))
        return out

    def box_in(self, axes: np.ndarray) -> np.ndarray:
        """(2, 3) extent of the part as modelled (not shrunk) in the frame `axes`."""
        projected = np.asarray(self._trimesh.vertices) @ axes.T
        return np.array([projected.min(axis=0), projected.max(axis=0)])


def _first_hits(scene, lo, origins: np.ndarray, directions: np.ndarray):
    hit = scene.run((origins - lo).astype(np.float32), np.ascontiguousarray(directions, dtype=np.float32), output=1)
    return hit["geomID"] >= 0, hit["primID"].astype(np.int64), hit["tfar"].astype(np.float64)


_DIAGONAL = np.array([0.5773502691896258, 0.5773502691896258, 0.5773502691896258])


def _inside(b: _Samples, points: np.ndarray, direction: np.ndarray = _DIAGONAL) -> np.ndarray:
    """Points whose first hit of `b` (at rest) along `direction` is a back face: inside `b`."""
    near = np.all((points >= b.lo) & (points <= b.mesh.hi), axis=1)
    out = np.zeros(len(points), dtype=bool)
    if near.any():
        ok, prim, _ = _first_hits(b.scene, b.lo, points[near], np.broadcast_to(direction, (int(near.sum()), 3)))
        out[near] = ok & (b.mesh.face_normals[prim] @ direction > 0)
    return out


def _interferes(a: _Samples, b: _Samples) -> bool:
    """Whether at least three samples of `a` (set inside it) lie inside `b`, or vice versa."""
    return int(_inside(b, a.points).sum()) >= 3 or int(_inside(a, b.points).sum()) >= 3


class _Pair:
    """Two parts that overlap at rest, both shrunk just enough to stop overlapping.

    The validator finds the depth itself (bisection on its own inside test, then + 25 %),
    so the plan is judged with the same allowance semantics as the planner's -- penetration
    up to the overlap at rest is allowed for this pair -- but with its own measurements.
    """

    def __init__(self, a: _Samples, b: _Samples, make, cap: float, contact: float) -> None:
        lo, hi = 0.0, 4.0 * contact
        self.parts = None
        while True:
            shrunk = (make(a, hi), make(b, hi))
            if not _interferes(*shrunk):
                break
            lo, hi = hi, 2.0 * hi
            if hi > cap:
                return
        for _ in range(6):
            mid = 0.5 * (lo + hi)
            if _interferes(make(a, mid), make(b, mid)):
                lo = mid
            else:
                hi = mid
        self.parts = (make(a, 1.25 * hi), make(b, 1.25 * hi))


def chord_error(part: Part) -> float:
    """How far the part's triangles fall short of its curved B-rep faces (units).

    A tessellated hole's flat facets stand inside the true bore by their sagitta, so a shaft
    that fits exactly pokes into them; the validator removes that much material from every
    obstacle so an exact fit slides. Estimated on the cylindrical faces, from the edge
    midpoints of their triangles: ``max(radius - distance to the axis)``, capped at a tenth
    of the radius. 0 for parts without B-rep faces.
    """
    worst = 0.0
    for face in part.faces:
        if face.surface is not SurfaceType.CYLINDER or not np.isfinite(face.radius) or face.radius <= 0:
            continue
        tri = part.triangles[face.triangles[0]:face.triangles[1]]
        if len(tri) == 0:
            continue
        v = part.vertices
        mid = 0.5 * (v[tri] + v[np.roll(tri, -1, axis=1)]).reshape(-1, 3) - face.origin
        radial = np.linalg.norm(mid - np.outer(mid @ face.direction, face.direction), axis=1)
        worst = max(worst, min(float(np.max(face.radius - radial)), 0.1 * face.radius))
    return worst


def _in_shadow(points: np.ndarray, axes: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Points whose projection across the direction frame `axes` falls inside `box`'s shadow."""
    projected = points @ axes[:2].T
    return np.all((projected >= box[0, :2]) & (projected <= box[1, :2]), axis=1)


def validate(
    assembly: Assembly,
    plan: Plan,
    *,
    tolerances: Tolerances = TOLERANCES,
    interference: float = 0.0,
    spacing: float = 0.02,
    max_samples: int = 20000,
    seed: int = 0,
) -> ValidationReport:
    """Replay `plan` on `assembly` and check every removal with dense ray sweeps.

    Parameters
    ----------
    assembly : Assembly
    plan : Plan
    tolerances : Tolerances
        ``contact``: samples sit this far inside their part, so touching is not colliding.
    interference : float
        Extra inset (units): overlaps shallower than this are ignored, as in planning.
    spacing : float
        Edge sample spacing as a fraction of each part's diagonal.
    max_samples : int
        Cap on samples per part.
    seed : int

    Returns
    -------
    ValidationReport

    Raises
    ------
    PlanFileError
        If the plan names a part the assembly does not have.
    """
    if not np.isfinite(interference) or interference < 0:
        raise InputError(f"interference must be a finite length >= 0, got {interference}")
    known = set(assembly.names)
    for s in plan.steps:
        if s.part not in known:
            raise PlanFileError(f"the plan removes {s.part!r}, which the assembly {assembly.name!r} does not have")
    scale = max(assembly.diagonal, 1e-9)
    contact = max(tolerances.contact, 1e-7 * scale)
    inset = contact + interference
    skip = 1e-7 * scale
    cache: dict[str, _Samples] = {}
    rng = np.random.default_rng(seed)
    seeds = {name: int(rng.integers(2**31)) for name in assembly.names}

    def samples(name: str) -> _Samples:
        if name not in cache:
            part = assembly.part(name)
            made = _Samples(part.mesh, inset, spacing * max(part.diagonal, 1e-9), max_samples, seeds[name], name)
            chord = chord_error(part)
            cache[name] = made.shrunk(chord) if chord > contact else made
        return cache[name]

    failures: list[StepFailure] = []
    overlaps: dict[frozenset, _Pair | None] = {}
    remaining = list(assembly.names)
    seen: set[str] = set()
    checked = 0
    for step in plan.steps:
        if step.part in seen:
            failures.append(StepFailure(step.index, step.part, "duplicate"))
            continue
        seen.add(step.part)
        d = np.asarray(step.direction, dtype=np.float64)
        if not np.isfinite(d).all() or abs(np.linalg.norm(d) - 1.0) > 1e-6:
            failures.append(StepFailure(step.index, step.part, "direction"))
            remaining.remove(step.part)
            continue
        checked += 1
        axes = frame(d)
        moving = samples(step.part)
        own = moving.box_in(axes)
        hits, short = [], []
        for name in remaining:
            if name == step.part:
                continue
            other = samples(name)
            box = other.box_in(axes)
            if not shadow_overlap(own, box, contact) or box[1, 2] <= own[0, 2] + contact:
                continue
            end = np.inf
            key = frozenset((step.part, name))
            if key not in overlaps:
                overlaps[key] = None
                if _interferes(moving, other):
                    cap = 0.2 * float(min(moving.mesh.extents.min(), other.mesh.extents.min()))
                    overlaps[key] = _Pair(moving, other, lambda x, depth: x.shrunk(0.5 * depth), cap, contact)
            pair = overlaps[key]
            mover, obstacle = moving, other
            if pair is not None and pair.parts is None:
                continue  # overlapping deeper than any fit: two parts in one place, not judged
            if pair is not None:
                mover, obstacle = pair.parts if pair.parts[0].name == step.part else pair.parts[::-1]
            mine, theirs = mover.points, obstacle.points
            forward = mine[_in_shadow(mine, axes, box)]
            backward = theirs[_in_shadow(theirs, axes, own)]
            hit = (len(forward) and entering_hits(obstacle.scene, obstacle.lo, obstacle.mesh.face_normals, forward, d,
                                                  end, skip).any()) or (
                len(backward) and entering_hits(mover.scene, mover.lo, mover.mesh.face_normals, backward, -d,
                                                end, skip).any())
            if hit:
                hits.append(name)
            elif own[0, 2] + step.distance < box[1, 2] - max(10 * contact, 1e-6 * scale):
                short.append(name)
        if hits:
            failures.append(StepFailure(step.index, step.part, "collision", tuple(sorted(hits))))
        if short:
            failures.append(StepFailure(step.index, step.part, "distance", tuple(sorted(short))))
        remaining.remove(step.part)
    if plan.success and remaining:
        failures.append(StepFailure(-1, ", ".join(remaining), "success", ()))
    return ValidationReport(valid=not failures, failures=failures, checked=checked)
