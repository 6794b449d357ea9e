"""Ray casting through layers of surface: which part does a ray enter first?

A ray from a sample of one part meets that part's own faces, back faces of parts it starts
inside (a screw modelled at nominal size in its hole) and faces it only grazes. None of
those is occlusion, so :func:`first_entries` steps over them, layer by layer, until the ray
enters a part through a front face, leaves the scene or runs past its end. Visibility
(escape rays) and the sweep's sample witnesses both walk this way.

Scenes are embree (embreex) scenes in float32, stored relative to an offset near the
geometry so that float32 keeps its precision far from the origin.
"""

from __future__ import annotations

import numpy as np
from embreex import rtcore, rtcore_scene
from embreex.mesh_construction import TriangleMesh

from ..model.assembly import Assembly

__all__ = ["GRAZING", "RayScene", "mesh_scene", "first_entries", "entering_hits"]

#: |cos| between a ray and a face normal below which the ray grazes the face: long slivers
#: on a shaft parallel to a sweep gave such hits, which are no entry.
GRAZING = 1e-6


_DEVICE = None


def _device():
    """The one embree device every scene shares. A scene made without one makes its own, with
    its own threads, and a thousand of them (one per part of a big assembly) crash the process."""
    global _DEVICE
    if _DEVICE is None:
        _DEVICE = rtcore.EmbreeDevice()
    return _DEVICE


def mesh_scene(vertices: np.ndarray, faces: np.ndarray, offset: np.ndarray):
    """Embree scene of one mesh, stored relative to `offset` (3,) (float32)."""
    scene = rtcore_scene.EmbreeScene(_device())
    TriangleMesh(scene=scene, vertices=(np.asarray(vertices) - offset).astype(np.float32),
                 indices=np.asarray(faces, dtype=np.int32))
    return scene


class RayScene:
    """One embree scene holding a set of parts, one geometry per part.

    Parameters
    ----------
    assembly : Assembly
    names : iterable of str
        Parts to include (the parts still in place).
    """

    def __init__(self, assembly: Assembly, names) -> None:
        wanted = set(names)
        self.names = [n for n in assembly.names if n in wanted]
        # Near the parts it holds, not the whole assembly's corner: float32 keeps its precision,
        # and a scene of a few parts of a big assembly costs no pass over all of them.
        self.offset = (np.min([assembly.part(n).bounds[0] for n in self.names], axis=0) if self.names
                       else assembly.bounds[0])
        self.scene = rtcore_scene.EmbreeScene(_device())
        normals = []
        starts = [0]
        for name in self.names:
            mesh = assembly.part(name).mesh
            TriangleMesh(scene=self.scene, vertices=(mesh.vertices - self.offset).astype(np.float32),
                         indices=np.asarray(mesh.faces, dtype=np.int32))
            normals.append(np.asarray(mesh.face_normals, dtype=np.float64))
            starts.append(starts[-1] + len(mesh.faces))
        self.face_normals = np.vstack(normals) if normals else np.zeros((0, 3))
        self.starts = np.asarray(starts[:-1], dtype=np.int64)
        self.index = {name: i for i, name in enumerate(self.names)}

    def occluders(self, origins: np.ndarray, directions: np.ndarray, own: str, max_layers: int = 12) -> np.ndarray:
        """For each ray, the index (into ``names``) of the first part it enters, or -1.

        Parameters
        ----------
        origins, directions : (n, 3) float
            World frame; directions unit.
        own : str
            The part the rays start from; its hits are stepped over.

        Returns
        -------
        (n,) int
        """
        origins = np.asarray(origins, dtype=np.float64)
        step = 1e-6 * float(np.ptp(origins - self.offset, axis=0).max() + 1.0) if len(origins) else 0.0
        return first_entries(self.scene, self.offset, self.face_normals, origins, directions, step=step,
                             starts=self.starts, ignore=self.index.get(own, -2), skip=-np.inf, grazing=0.0,
                             max_layers=max_layers)


def first_entries(scene, offset: np.ndarray, face_normals: np.ndarray, origins: np.ndarray, directions: np.ndarray,
                  *, step: float, starts: np.ndarray | None = None, ignore: int = -2, skip: float = 0.0,
                  end: float = np.inf, grazing: float = GRAZING, exempt=None, max_layers: int = 16) -> np.ndarray:
    """The geometry each ray enters first through a front face, stepping over everything else.

    Parameters
    ----------
    scene : embreex EmbreeScene
        Stored relative to `offset` (3,).
    face_normals : (f, 3) float
        Outward unit normals of all the scene's triangles, geometry after geometry.
    origins : (n, 3) float
        World frame.
    directions : (3,) or (n, 3) float
        Unit; one shared direction or one per ray.
    step : float
        How far past a stepped-over hit the ray restarts (units; numerical zero).
    starts : (g,) int or None
        Index of each geometry's first triangle in `face_normals` (None: one geometry).
    ignore : int
        A geometry whose faces never count (the part the rays start from).
    skip, end : float
        Entries nearer than `skip` or beyond `end` (from the ray's origin) do not count; a
        ray stops at `end`.
    grazing : float
        |cos| between ray and face normal at or below which a face is grazed, not entered.
    exempt : callable or None
        ``exempt(points (m, 3) world) -> (m,) bool``: entry points that do not count.
    max_layers : int
        Faces a ray may step over before it is taken as escaped.

    Returns
    -------
    (n,) int
        Geometry index of the first entry, -1 where the ray enters nothing.
    """
    origins = np.asarray(origins, dtype=np.float64) - offset
    n = len(origins)
    result = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return result
    directions = np.asarray(directions, dtype=np.float64)
    per_ray = directions.ndim == 2
    dirs32 = np.ascontiguousarray(np.broadcast_to(directions, (n, 3)), dtype=np.float32)
    live = np.arange(n)
    travelled = np.zeros(n)
    for _ in range(max_layers):
        if len(live) == 0:
            break
        hit = scene.run(origins[live].astype(np.float32), np.ascontiguousarray(dirs32[live]), output=1)
        geom = hit["geomID"].astype(np.int64)
        ok = geom >= 0
        t = travelled[live] + np.where(ok, hit["tfar"], np.inf)
        ok &= t <= end
        ray_dirs = directions[live] if per_ray else directions
        tri = hit["primID"].astype(np.int64) + (starts[np.maximum(geom, 0)] if starts is not None else 0)
        front = np.zeros(len(live), dtype=bool)
        facing = face_normals[tri[ok]] * (ray_dirs[ok] if per_ray else ray_dirs)
        front[ok] = facing.sum(axis=1) < -grazing
        counted = ok & front & (geom != ignore) & (t > skip)
        if exempt is not None and counted.any():
            where = np.flatnonzero(counted)
            step_dirs = ray_dirs[where] if per_ray else ray_dirs
            points = origins[live[where]] + offset + step_dirs * hit["tfar"][where, None]
            counted[where[exempt(points)]] = False
        result[live[counted]] = geom[counted]
        again = ok & ~counted
        advance = hit["tfar"][again] + step
        origins[live[again]] += (ray_dirs[again] if per_ray else ray_dirs) * advance[:, None]
        travelled[live[again]] += advance
        live = live[again]
    return result


def entering_hits(scene, offset: np.ndarray, face_normals: np.ndarray, origins: np.ndarray, direction: np.ndarray,
                  end: float, skip: float, max_layers: int = 16, exempt=None) -> np.ndarray:
    """Which rays along one shared `direction` (3,) enter the one mesh of `scene` (hit a front
    face) at a distance in ``(skip, end]``; see :func:`first_entries`.

    Returns
    -------
    (n,) bool
    """
    return first_entries(scene, offset, face_normals, origins, direction, step=max(1e-3 * skip, 1e-9), skip=skip,
                         end=end, exempt=exempt, max_layers=max_layers) >= 0
