"""Bolted plates and covers: plate stacks with through bolts, nuts and washers, or a cover
screwed onto a pocketed housing into tapped holes, located by dowel pins."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Cylinder, Difference
from ..fasteners import fasten, size

__all__ = ["bolted", "bolt_grid"]

UP = np.array([0.0, 0.0, 1.0])


def bolt_grid(rng, count: int, length: float, width: float, margin: float, pitch: float):
    """About `count` bolt positions (k, 2) on a grid inside a length x width plate (mm).

    Returns the positions and the plate size, grown where the grid needs the room.
    """
    nx = max(1, int(round(np.sqrt(count * length / max(width, 1e-9)))))
    ny = max(1, int(np.ceil(count / nx)))
    length = max(length, (nx - 1) * pitch + 2 * margin)
    width = max(width, (ny - 1) * pitch + 2 * margin)
    xs = np.linspace(-length / 2 + margin, length / 2 - margin, nx) if nx > 1 else np.zeros(1)
    ys = np.linspace(-width / 2 + margin, width / 2 - margin, ny) if ny > 1 else np.zeros(1)
    grid = np.array([(x, y) for x in xs for y in ys])
    keep = np.sort(rng.permutation(len(grid))[:count])
    return grid[keep], length, width


def _stack(b: Builder, target: int) -> None:
    rng = b.rng
    d = int(rng.choice([4, 5, 6, 8, 10]))
    sz = size(d)
    plates = int(rng.integers(2, 4)) if target >= 8 else 2
    washers = (bool(rng.random() < 0.8), bool(rng.random() < 0.7))
    per = 2 + sum(washers)
    count = max(1, int(round((target - plates) / per)))
    margin = sz.washer_d2 / 2 + rng.uniform(3, 8)
    pitch = sz.washer_d2 + rng.uniform(6, 30)
    xy, length, width = bolt_grid(rng, count, rng.uniform(50, 220), rng.uniform(40, 160), margin, pitch)
    thickness = rng.uniform(3, 14, plates)
    z = np.concatenate([[0.0], np.cumsum(thickness)])  # plate i spans z[i]..z[i+1], plate 0 at the bottom
    names = []
    for i in range(plates):
        grow = 0.0 if i == plates - 1 else rng.uniform(0, 25) * (rng.random() < 0.6)
        size_xy = (length + 2 * grow, width + 2 * grow)
        names.append(b.add(f"plate_{i}", Box((*size_xy, thickness[i]), (0, 0, (z[i] + z[i + 1]) / 2))))
        if i:
            b.congruent(names[i], names[i - 1], (0, 0, z[i]), UP)
    layers = [(n, t) for n, t in zip(names[::-1], thickness[::-1])]
    removals = []
    for k, (x, y) in enumerate(xy):
        joint = fasten(b, str(k), (x, y, z[-1]), UP, layers, d=d, washers=washers,
                       protrusion=float(rng.uniform(1, 2 * d)))
        removals.extend(joint.removals)
    for name, direction, twist in removals:
        b.step(name, direction, twist=twist)
    for name in names[::-1]:
        b.step(name, UP)


def _cover(b: Builder, target: int) -> None:
    rng = b.rng
    d = int(rng.choice([3, 4, 5, 6, 8]))
    sz = size(d)
    washer = bool(rng.random() < 0.5)
    pins = int(rng.integers(0, 3)) if target >= 6 else 0
    count = max(1, int(round((target - 2 - pins) / (2 if washer else 1))))
    wall = sz.hole + rng.uniform(6, 14)
    length, width = rng.uniform(50, 200), rng.uniform(40, 150)
    # screws on the wall's centre line, spread round the rim
    per_side = max(2, int(np.ceil(count / 4)) + 1)
    length = max(length, per_side * (sz.washer_d2 + 8) + 2 * wall)
    width = max(width, per_side * (sz.washer_d2 + 8) + 2 * wall)
    a, c = length / 2 - wall / 2, width / 2 - wall / 2
    rim = np.concatenate([
        np.column_stack([np.linspace(-a, a, per_side), np.full(per_side, -c)]),
        np.column_stack([np.full(per_side, a), np.linspace(-c, c, per_side)])[1:-1],
        np.column_stack([np.linspace(a, -a, per_side), np.full(per_side, c)]),
        np.column_stack([np.full(per_side, -a), np.linspace(c, -c, per_side)])[1:-1],
    ])
    pick = np.sort(np.linspace(0, len(rim), count, endpoint=False).astype(int))
    height = rng.uniform(2.5 * d + 12, 2.5 * d + 60)
    floor = rng.uniform(4, 12)
    housing = b.add("housing", Difference(Box((length, width, height), (0, 0, -height / 2)), (
        Box((length - 2 * wall, width - 2 * wall, height), (0, 0, floor - height / 2)),)))
    t_cover = rng.uniform(3, 10)
    cover = b.add("cover", Box((length, width, t_cover), (0, 0, t_cover / 2)))
    b.congruent(cover, housing, (0, 0, 0), UP)
    removals = []
    for k, (x, y) in enumerate(rim[pick]):
        joint = fasten(b, str(k), (x, y, t_cover), UP, [(cover, t_cover), (housing, 0.0)], d=d,
                       tapped=float(rng.uniform(1.5, 2.5) * d), washers=(washer, False))
        removals.extend(joint.removals)
    pin_names = []
    free = [i for i in range(len(rim)) if i not in set(pick.tolist())]
    for k, i in enumerate(rng.permutation(free)[:pins]):
        x, y = rim[i]
        r = float(rng.choice([2.0, 2.5, 3.0, 4.0]))
        if r > wall / 2 - 2:
            continue
        depth = float(rng.uniform(2 * r, 4 * r))
        pin = b.add(f"pin_{k}", Cylinder(r, t_cover + depth, (x, y, -depth)))
        b.cut(cover, Cylinder(r, t_cover + 2, (x, y, -1)))
        b.cut(housing, Cylinder(r, depth + 4, (x, y, -depth - 3)))
        b.axial(pin, cover, (x, y, t_cover / 2), -UP, r)
        b.axial(pin, housing, (x, y, -depth / 2), UP, r)
        pin_names.append(pin)
    for name, direction, twist in removals:
        b.step(name, direction, twist=twist)
    b.step(cover, UP)
    for pin in pin_names:
        b.step(pin, UP)
    b.step(housing, UP)


def bolted(b: Builder, target: int) -> None:
    """Bolted plates (through bolts, nuts, washers) or a cover screwed onto a housing."""
    (_stack if b.rng.random() < 0.55 else _cover)(b, target)
