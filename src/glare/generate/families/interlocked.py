"""Assemblies no translation takes apart, for honest planner failure: riveted plates
(a rivet has a head on both sides) and chains of interlinked square links."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Cylinder, Difference, Union

__all__ = ["interlocked"]

UP = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])


def _riveted(b: Builder, target: int) -> None:
    rng = b.rng
    loose = target >= 4 and rng.random() < 0.6
    count = int(np.clip(target - 2 - loose, 1, 6))
    r = float(rng.uniform(2, 4))
    r_head, t_head = r * float(rng.uniform(1.6, 2.0)), float(rng.uniform(1.5, 3))
    pitch = 2 * r_head + float(rng.uniform(6, 20))
    length = count * pitch + float(rng.uniform(10, 40))
    width = 2 * r_head + float(rng.uniform(12, 40))
    t = rng.uniform(3, 10, 2)
    lower = b.add("plate_0", Box((length, width, t[0]), (0, 0, -t[0] / 2)))
    upper = b.add("plate_1", Box((length, width, t[1]), (0, 0, t[1] / 2)))
    b.congruent(upper, lower, (0, 0, 0), UP)
    xs = -length / 2 + (length - (count - 1) * pitch) / 2 + pitch * np.arange(count)
    ys = np.full(count, -width / 2 + r_head + 4.0) if loose else np.zeros(count)
    rivets = []
    for k, (x, y) in enumerate(zip(xs, ys)):
        rivet = b.add(f"rivet_{k}", Union((
            Cylinder(r, t[0] + t[1], (x, y, -t[0])),
            Cylinder(r_head, t_head, (x, y, t[1])),
            Cylinder(r_head, t_head, (x, y, -t[0] - t_head)))))
        for plate in (lower, upper):
            b.cut(plate, Cylinder(r, t[0] + t[1] + 2, (x, y, -t[0] - 1)))
        b.axial(rivet, upper, (x, y, t[1] / 2), UP, r)
        b.axial(rivet, lower, (x, y, -t[0] / 2), UP, r)
        b.congruent(rivet, upper, (x, y, t[1]), UP)
        b.congruent(rivet, lower, (x, y, -t[0]), -UP)
        rivets.append(rivet)
    if loose:
        # a block resting on the upper plate beside the rivet heads: the one part that can go
        depth = width / 2 - 2
        block_h = float(rng.uniform(8, 25))
        block = b.add("block", Box((length * 0.5, depth, block_h), (0, width / 2 - depth / 2, t[1] + block_h / 2)))
        b.congruent(block, upper, (0, width / 2 - depth / 2, t[1]), UP)
        b.step(block, UP)
    b.stuck(lower, upper, *rivets)


def _chain(b: Builder, target: int) -> None:
    rng = b.rng
    count = int(np.clip(target, 2, 6))
    w = float(rng.uniform(4, 10))
    a = float(rng.uniform(4 * w, 8 * w))   # link length along the chain
    c = float(rng.uniform(3.5 * w, 6 * w))  # link width
    names = []
    cx = 0.0
    for k in range(count):
        if k % 2 == 0:   # in the xz plane
            outer, hole = Box((a, w, c), (cx, 0, 0)), Box((a - 2 * w, w + 2, c - 2 * w), (cx, 0, 0))
        else:            # in the xy plane
            outer, hole = Box((a, c, w), (cx, 0, 0)), Box((a - 2 * w, c - 2 * w, w + 2), (cx, 0, 0))
        names.append(b.add(f"link_{k}", Difference(outer, (hole,))))
        if k:
            # link k's near bar rests against the inside of link k-1's far bar
            b.congruent(names[k], names[k - 1], (cx - a / 2 + w, 0, 0), -X)
        cx += a - 2 * w
    b.stuck(*names)


def interlocked(b: Builder, target: int) -> None:
    """Riveted plates (maybe with one loose block) or a chain of square links."""
    (_riveted if b.rng.random() < 0.5 else _chain)(b, target)
