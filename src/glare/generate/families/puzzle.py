"""3D sliding puzzles: a block cut into layers by tilted planes, each layer held to the one
below by a dovetail whose track runs along its own in-plane direction. Every layer leaves
along a different, non-axis direction, top layer first; a dovetail forbids lifting."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Difference, Prism, Union, rigid, rotation_to

__all__ = ["puzzle", "half_space"]

UP = np.array([0.0, 0.0, 1.0])


def half_space(point, normal, extent: float) -> Box:
    """A cube of edge `extent` standing for the half-space on the `normal` side of the plane
    through `point`, for a design smaller than `extent` / 2 around `point`.

    Kept no larger than needed: manifold3d's tolerance grows with the size of the operands.
    """
    n = np.asarray(normal, dtype=np.float64)
    return Box((extent, extent, extent)).moved(rigid(rotation_to(n), np.asarray(point) + n * extent / 2))


def _tilted(rng, max_deg: float) -> np.ndarray:
    tilt, heading = np.radians(rng.uniform(0, max_deg)), rng.uniform(0, 2 * np.pi)
    return np.array([np.sin(tilt) * np.cos(heading), np.sin(tilt) * np.sin(heading), np.cos(tilt)])


def puzzle(b: Builder, target: int) -> None:
    """A layered dovetail puzzle of `target` layers (2-8)."""
    rng = b.rng
    layers = int(np.clip(target, 2, 8))
    size_x, size_y = float(rng.uniform(60, 90)), float(rng.uniform(60, 90))
    spacing = rng.uniform(40, 55, layers - 1)
    z = np.cumsum(spacing)
    total = float(z[-1] + rng.uniform(40, 55))
    block = Box((size_x, size_y, total), (0, 0, total / 2))
    extent = 2.5 * float(np.linalg.norm([size_x, size_y, total]))
    planes = [(np.array([0.0, 0.0, zk]) + rng.uniform(-3, 3, 3) * (0, 0, 1), _tilted(rng, 10.0)) for zk in z]
    tongues, frames = [], []
    for point, normal in planes:
        heading = rng.uniform(0, 2 * np.pi)
        helper = np.array([np.cos(heading), np.sin(heading), 0.0])
        u = helper - (helper @ normal) * normal
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        depth = float(rng.uniform(6, 10))
        neck = float(rng.uniform(5, 10))
        tip = neck + float(rng.uniform(2, 5))
        offset = float(rng.uniform(-0.2, 0.2)) * min(size_x, size_y)
        origin = point + offset * v
        outline = ((-tip, -depth), (tip, -depth), (neck, 0.0), (neck, 1.0), (-neck, 1.0), (-neck, 0.0))
        frame = rigid(np.column_stack([v, normal, u]), origin)
        reach = float(np.hypot(size_x, size_y)) + 2
        prism = Prism(outline, 2 * reach, -reach).moved(frame)
        outside = Difference(Box((size_x + 4 * reach, size_y + 4 * reach, total + 4 * reach), (0, 0, total / 2)),
                             (block,))
        tongues.append(Difference(prism, (outside,)))
        frames.append((origin, u, v, normal, depth, neck, tip))
    names = []
    for k in range(layers):
        cuts = []
        if k > 0:
            cuts.append(half_space(planes[k - 1][0], -planes[k - 1][1], extent))
        if k < layers - 1:
            cuts.append(half_space(planes[k][0], planes[k][1], extent))
        body = Difference(block, tuple(cuts))
        shape = Union((body, tongues[k - 1])) if k > 0 else body
        names.append(b.add(f"layer_{k}", shape))
        if k < layers - 1:
            b.cut(names[k], tongues[k])
    for k in range(layers - 1):
        upper, lower = names[k + 1], names[k]
        origin, u, v, n, depth, neck, tip = frames[k]
        b.congruent(upper, lower, planes[k][0] + (neck + 2) * v, n)
        b.congruent(upper, lower, origin - depth * n, n)
        for side in (1.0, -1.0):
            outward = side * depth * v + (tip - neck) * n
            outward /= np.linalg.norm(outward)
            b.congruent(upper, lower, origin + side * (neck + tip) / 2 * v - depth / 2 * n, -outward)
    for k in range(layers - 1, 0, -1):
        u = frames[k - 1][1]
        b.step(names[k], u if rng.random() < 0.5 else -u)
    b.step(names[0], -UP)
