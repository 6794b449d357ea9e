"""The ray sweep: the verdict on pairs with an open mesh, and a cross-check of the others.

Surface samples of the moving part, set inside it along their face normals by the depth the
boolean sweep allows (its ISO 2768 layer, at least ``contact``), are cast along the direction
against the part in place, and samples of that part in the moving part's shadow are cast
back against the moving part. A ray that meets a front face (one whose outward normal
opposes the ray) beyond a numerical zero and within the travel enters material: a
collision, unless it leaves that material again before it is that depth under the face it
entered (measured across the face: a facet sliver of a tessellated fit, a face almost along
the ray). Rays that start inside the other part (they overlap there at rest, a screw in a
hole modelled smaller) are not counted; such overlap is the boolean sweep's to judge. The
inset absorbs the facet mismatch of tessellated fits.

On a closed target, the faces a ray meets tell inside from outside exactly. On an open one
they do not: a ray slipping out through a crack or a missing face meets no face to leave by,
and counts as deep in the material however little it crossed. There, each entry is confirmed
by the target's generalised winding number (:mod:`.winding`) at the point that depth past the
face, and "inside at rest" is the winding number at the ray's start: a box with one face
missing reads as the box, a crack as no opening. A verdict of collision needs
:data:`MIN_ENTERING` entering rays: one ray is no evidence of penetration over an area.

It sees only what its samples cross: an edge slipping through a face between samples is
missed. Written for the verifier alone, with trimesh's embree ray queries.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np
import trimesh
from trimesh.ray.ray_pyembree import RayMeshIntersector

from .winding import signed_volume, winding_numbers

__all__ = ["RaySweep", "RayHits", "MIN_ENTERING"]

#: |cos| between a ray and a face normal under which the ray runs along the face (grazes it).
_GRAZING = 1e-6

#: Entering rays a collision needs: penetration beyond the allowance at one sample is a ray
#: through a crack or along an edge as often as a collision.
MIN_ENTERING = 2

#: Candidate rays confirmed by winding number per batch; confirming stops once a batch brings
#: the count to MIN_ENTERING (each query costs one pass over the target's triangles).
_BATCH = 32


@dataclass(frozen=True, slots=True)
class RayHits:
    """What the rays of one pair found, forward and back together.

    Attributes
    ----------
    entering : int
        Rays that enter the other part deeper than the inset (confirmed by winding number
        where the other part is open).
    candidates : int
        Rays whose faces say they enter: as many as `entering` on closed targets.
    checked : int
        Candidates tested by winding number (open targets; testing stops once
        :data:`MIN_ENTERING` are confirmed).
    """

    entering: int = 0
    candidates: int = 0
    checked: int = 0

    @property
    def collision(self) -> bool:
        return self.entering >= MIN_ENTERING

    def __add__(self, other: "RayHits") -> "RayHits":
        return RayHits(self.entering + other.entering, self.candidates + other.candidates,
                       self.checked + other.checked)

    def describe(self) -> str:
        """The finding in words: ``none enter``, ``3 enter``, ``0 of 1 that meet a face enter
        by winding number``, with ``under the 2 a collision needs`` after a single one."""
        if not self.candidates:
            return "none enter"
        if not self.checked:
            text = "1 enters" if self.entering == 1 else f"{self.entering} enter"
        else:
            text = f"{self.entering} of {self.checked} that meet a face enter by winding number"
            if self.checked < self.candidates:
                text += f" ({self.candidates - self.checked} more not checked)"
        if 0 < self.entering < MIN_ENTERING:
            text += f", under the {MIN_ENTERING} a collision needs"
        return text


class _Target:
    def __init__(self, vertices: np.ndarray, triangles: np.ndarray, closed: bool, n_samples: int, inset: float,
                 seed: int) -> None:
        self.inset = inset
        self.closed = closed
        self.mesh = trimesh.Trimesh(vertices, triangles, process=True, validate=False)
        if not closed:
            # Winding numbers and insets need outward faces: one orientation over each
            # connected sheet, outward by the volume the surface (nearly) encloses.
            trimesh.repair.fix_winding(self.mesh)
            if signed_volume(self.mesh.vertices, self.mesh.faces) < 0:
                self.mesh.invert()
        self.normals = np.asarray(self.mesh.face_normals)
        self.rays = RayMeshIntersector(self.mesh)
        points, faces = trimesh.sample.sample_surface(self.mesh, n_samples, seed=seed)
        centres = np.asarray(self.mesh.triangles_center)
        every = np.arange(len(self.mesh.faces))
        self.samples = np.vstack([points, centres]) - self.normals[np.concatenate([faces, every])] * inset

    def inside(self, points: np.ndarray) -> np.ndarray:
        """(k,) bool: generalised winding number above ½ (open targets only)."""
        return winding_numbers(self.mesh.vertices, self.mesh.faces, points) > 0.5


class RaySweep:
    """Ray sweeps between parts of one assembly; one embree scene and sample set per part.

    Parameters
    ----------
    meshes : callable
        ``meshes(name) -> (vertices (n, 3) float, triangles (m, 3) int, diagonal float,
        closed bool)``: the part's surface, outward (the repaired solid's where there is one),
        and whether it is a closed 2-manifold.
    inset : callable
        ``inset(diagonal) -> float``: samples of a part of that size sit this far inside it,
        so a touching or tolerance-deep neighbour is not entered.
    contact : float
        Numerical zero for hit distances.
    n_samples : int
        Area samples per part (besides one per triangle centre).
    seed : int
    """

    def __init__(self, meshes, inset, contact: float, n_samples: int = 4000, seed: int = 0) -> None:
        self._meshes = meshes
        self._inset = inset
        self.contact = contact
        self.n_samples = n_samples
        self.seed = int(seed)
        self._targets: dict[str, _Target] = {}
        self.pairs = 0
        self.rays = 0
        self.winding_queries = 0

    def _target(self, name: str) -> _Target:
        if name not in self._targets:
            vertices, triangles, diagonal, closed = self._meshes(name)
            self._targets[name] = _Target(vertices, triangles, closed, self.n_samples,
                                          max(self._inset(diagonal), self.contact), self._seed(name))
        return self._targets[name]

    def _seed(self, name: str) -> int:
        """The samples' seed of part `name`: of its name, not of the order the parts are met,
        so a step is judged alike whichever steps were judged before (in any process)."""
        return int(np.random.default_rng([self.seed, zlib.crc32(name.encode())]).integers(2**31))

    def _entering(self, origins: np.ndarray, target: _Target, d: np.ndarray, travel: float, needed: int) -> RayHits:
        """Which of `origins` moved along `d` by up to `travel` enter `target`; on an open
        target, confirming stops once `needed` have."""
        if len(origins) == 0:
            return RayHits()
        self.rays += len(origins)
        dirs = np.broadcast_to(d, origins.shape)
        tri, ray, where = target.rays.intersects_id(origins, dirs, multiple_hits=True, return_locations=True)
        if len(tri) == 0:
            return RayHits()
        along = np.einsum("ij,j->i", where - origins[ray], d)
        keep = np.abs(target.normals[tri] @ d) > _GRAZING
        tri, ray, along = tri[keep], ray[keep], along[keep]
        if len(tri) == 0:
            return RayHits()
        order = np.lexsort((along, ray))
        tri, ray, along = tri[order], ray[order], along[order]
        facing = target.normals[tri] @ d
        front = facing < 0
        first = np.r_[True, ray[1:] != ray[:-1]]
        # How deep the ray gets into the material it enters, across the face it entered by: its
        # run to the next face on the same ray times the cosine of its angle to that face's normal.
        last = np.r_[ray[1:] != ray[:-1], True]
        inside = np.where(last, np.inf, np.r_[along[1:], np.inf] - along)
        entry = (front & (along > 1e-3 * self.contact) & (along <= travel + self.contact)
                 & (inside * -facing > target.inset))
        if target.closed:
            # A ray whose first face is a back face starts inside the other part: the two
            # overlap there at rest.
            starts_inside = np.zeros(len(origins), dtype=bool)
            starts_inside[ray[first]] = ~front[first]
            n = int(len(np.unique(ray[entry & ~starts_inside[ray]])))
            return RayHits(n, n, 0)
        return self._confirmed(origins, target, d, ray[entry], along[entry], -facing[entry], needed)

    def _confirmed(self, origins: np.ndarray, target: _Target, d: np.ndarray, ray: np.ndarray, along: np.ndarray,
                   cos: np.ndarray, needed: int) -> RayHits:
        """Of the candidate entries (`ray`, `along`, `cos` of the face entered), the rays that
        start outside the open `target` and are inside it one inset past a face they enter."""
        candidates = np.unique(ray)
        # The point one inset across the face past the entry lies in the run the faces give
        # (inside * cos > inset); past a missed exit face it lies outside.
        depth = along + target.inset / cos
        entering = checked = 0
        for start in range(0, len(candidates), _BATCH):
            batch = candidates[start:start + _BATCH]
            pick = np.isin(ray, batch)
            points = np.vstack([origins[batch], origins[ray[pick]] + depth[pick, None] * d])
            self.winding_queries += len(points)
            inside = target.inside(points)
            at_rest = dict(zip(batch.tolist(), inside[:len(batch)]))
            deep = {r for r, hit in zip(ray[pick].tolist(), inside[len(batch):]) if hit and not at_rest[r]}
            entering += len(deep)
            checked += len(batch)
            if entering >= needed:
                break
        return RayHits(entering, len(candidates), checked)

    def hits(self, moving: str, other: str, d: np.ndarray, axes: np.ndarray, travel: float) -> RayHits:
        """Rays (forward and back) that enter material when `moving` travels `travel` along `d`.

        `axes` are the (2, 3) unit axes across `d`; only samples in the other part's shadow
        (its box in that frame) are cast.
        """
        self.pairs += 1
        a, b = self._target(moving), self._target(other)

        def in_shadow(points: np.ndarray, of: _Target) -> np.ndarray:
            flat = of.mesh.vertices @ axes.T
            lo, hi = flat.min(axis=0) - self.contact, flat.max(axis=0) + self.contact
            p = points @ axes.T
            return np.all((p >= lo) & (p <= hi), axis=1)

        forward = self._entering(a.samples[in_shadow(a.samples, b)], b, d, travel, MIN_ENTERING)
        needed = max(MIN_ENTERING - forward.entering, 0)
        if needed == 0:
            return forward
        return forward + self._entering(b.samples[in_shadow(b.samples, a)], a, -d, travel, needed)
