"""Large assemblies: one base plate carrying a grid of modules (screwed covers, plate
stacks, peg clusters, pillow blocks with a shaft and rings), 50 to 1000 parts."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Cylinder, Difference, rigid, rotation_to
from ..fasteners import fasten, size
from .pegboard import polygon_peg
from .shaft import CLEAR, annulus

__all__ = ["scale"]

UP = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])
CELL = 110.0  # module pitch on the base (mm)


def _screws(b, tag, xy, top, layers, d, rng, washer=False):
    """Tapped screws at points `xy` (k, 2) through `layers` into the base; returns removals."""
    removals = []
    for j, (x, y) in enumerate(xy):
        joint = fasten(b, f"{tag}_{j}", (x, y, top), UP, layers, d=d, tapped=float(rng.uniform(1.5, 2.0) * d),
                       washers=(washer, False))
        removals.extend(joint.removals)
    return removals


def _corners(cx, cy, half_x, half_y, inset, count):
    pts = np.array([(-1, -1), (1, 1), (1, -1), (-1, 1), (0, -1), (0, 1)], dtype=float)[:count]
    return pts * (half_x - inset, half_y - inset) + (cx, cy)


def _cover(b, k, cx, cy, base, budget, rng):
    d = int(rng.choice([4, 5, 6]))
    washer = budget >= 9 and rng.random() < 0.5
    count = int(np.clip((budget - 1) // (2 if washer else 1), 2, 6))
    hx, hy = rng.uniform(30, CELL / 2 - 6, 2)
    t = float(rng.uniform(4, 10))
    cover = b.add(f"cover_{k}", Box((2 * hx, 2 * hy, t), (cx, cy, t / 2)))
    b.congruent(cover, base, (cx, cy, 0), UP)
    removals = _screws(b, f"c{k}", _corners(cx, cy, hx, hy, size(d).washer_d2 / 2 + 3, count), t,
                       [(cover, t), (base, 0.0)], d, rng, washer)
    return removals + [(cover, UP, False)]


def _stack(b, k, cx, cy, base, budget, rng):
    d = int(rng.choice([4, 5, 6]))
    count = int(np.clip(budget - 2, 2, 6))
    hx, hy = rng.uniform(32, CELL / 2 - 6, 2)
    t = rng.uniform(4, 10, 2)
    lower = b.add(f"plate_{k}a", Box((2 * hx, 2 * hy, t[0]), (cx, cy, t[0] / 2)))
    sx, sy = hx - float(rng.uniform(0, 8)), hy - float(rng.uniform(0, 8))
    upper = b.add(f"plate_{k}b", Box((2 * sx, 2 * sy, t[1]), (cx, cy, t[0] + t[1] / 2)))
    b.congruent(lower, base, (cx, cy, 0), UP)
    b.congruent(upper, lower, (cx, cy, t[0]), UP)
    removals = _screws(b, f"s{k}", _corners(cx, cy, sx, sy, size(d).s / 2 + 4, count), t[0] + t[1],
                       [(upper, t[1]), (lower, t[0]), (base, 0.0)], d, rng)
    return removals + [(upper, UP, False), (lower, UP, False)]


def _pegs(b, k, cx, cy, base, budget, rng, depth_limit):
    count = int(np.clip(budget, 1, 4))
    removals = []
    for j, (ox, oy) in enumerate([(-1, -1), (1, 1), (1, -1), (-1, 1)][:count]):
        x, y = cx + ox * CELL / 4, cy + oy * CELL / 4
        half = float(rng.uniform(4, 10))
        depth = float(rng.uniform(6, depth_limit))
        length = depth + float(rng.uniform(10, 40))
        name = f"peg_{k}_{j}"
        if rng.random() < 0.5:
            b.add(name, Cylinder(half, length, (x, y, -depth)))
            b.cut(base, Cylinder(half, length + 20, (x, y, -depth)))
            b.axial(name, base, (x, y, -depth / 2), UP, half)
            b.congruent(name, base, (x, y, -depth), UP)
        else:
            a = float(rng.uniform(0, np.pi / 2))
            outline = half * np.array([(np.cos(a + i * np.pi / 2), np.sin(a + i * np.pi / 2)) for i in range(4)])
            polygon_peg(b, name, base, outline + (x, y), -depth, length)
        removals.append((name, UP, False))
    return removals


def _pillow(b, k, cx, cy, base, budget, rng):
    d = int(rng.choice([5, 6]))
    r_s = float(rng.uniform(5, 10))
    height = r_s + float(rng.uniform(15, 25))       # axis height above the base
    r_ring = r_s + float(rng.uniform(CLEAR + 1, min(10, height - r_s - CLEAR - 1)))
    half_y = float(rng.uniform(30, CELL / 2 - 8))
    width = float(rng.uniform(14, 24))
    block = b.add(f"block_{k}", Difference(Box((width, 2 * half_y, height + r_s + 10), (cx, cy, (height + r_s + 10) / 2)),
                                             (Cylinder(r_s, width + 2).moved(rigid(rotation_to(X), (cx - width / 2 - 1, cy, height))),)))
    b.congruent(block, base, (cx, cy, 0), UP)
    t_ring = float(rng.uniform(CLEAR, CLEAR + 3))
    lo, hi = cx - width / 2, cx + width / 2
    shaft_lo, shaft_hi = lo - t_ring - float(rng.uniform(CLEAR + 2, 20)), hi + t_ring + float(rng.uniform(CLEAR + 2, 20))
    to_x = rotation_to(X)
    shaft = b.add(f"shaft_{k}", Cylinder(r_s, shaft_hi - shaft_lo).moved(rigid(to_x, (shaft_lo, cy, height))))
    b.axial(shaft, block, (cx, cy, height), X, r_s)
    rings = []
    for j, (x0, x1, toward) in enumerate([(hi, hi + t_ring, X), (lo - t_ring, lo, -X)]):
        ring = b.add(f"ring_{k}_{j}", annulus(r_s, r_ring, 0.0, x1 - x0).moved(rigid(to_x, (x0, cy, height))))
        b.axial(shaft, ring, ((x0 + x1) / 2, cy, height), X, r_s)
        b.congruent(ring, block, (hi if j == 0 else lo, cy, height), toward)
        rings.append(ring)
    # the shaft slides out +x through both rings (modules further along +x are gone by then),
    # then the rings, free on the block's faces, are lifted off
    removals = [(shaft, X, False), (rings[0], UP, False), (rings[1], UP, False)]
    screws = int(np.clip(budget - 4, 0, 2))
    if screws:
        xy = np.array([(cx, cy - half_y + 8.0), (cx, cy + half_y - 8.0)])[:screws]
        removals += _screws(b, f"p{k}", xy, height + r_s + 10, [(block, height + r_s + 10), (base, 0.0)], d, rng)
    return removals + [(block, UP, False)]


def scale(b: Builder, target: int) -> None:
    """A base plate with a grid of modules, filled until the part count reaches `target`."""
    rng = b.rng
    # room for modules of 3.5 parts on average; cells left over stay bare base plate
    cells_needed = int(np.ceil((target - 1) / 3.5))
    nx = int(np.ceil(np.sqrt(cells_needed * 1.5)))
    ny = int(np.ceil(cells_needed / nx))
    thick = float(rng.uniform(20, 30))
    base = b.add("base", Box((nx * CELL, ny * CELL, thick), (0, 0, -thick / 2)))
    cells = [((i - (nx - 1) / 2) * CELL, (j - (ny - 1) / 2) * CELL) for i in range(nx) for j in range(ny)]
    per_module = []
    for k, (cx, cy) in enumerate(cells):
        left = target - b.part_count
        if left <= 0:
            break
        budget = min(left, int(rng.integers(4, 15)))
        kind = rng.choice(["cover", "stack", "pegs", "pillow"])
        if kind == "pegs" or budget < 4:
            removals = _pegs(b, k, cx, cy, base, budget, rng, thick - 5)
        elif kind == "cover":
            removals = _cover(b, k, cx, cy, base, budget, rng)
        elif kind == "stack":
            removals = _stack(b, k, cx, cy, base, budget, rng)
        else:
            removals = _pillow(b, k, cx, cy, base, budget, rng)
        per_module.append((cx, removals))
    # modules leave from the +x end, so a pillow block's shaft finds its way along +x clear
    for _, removals in sorted(per_module, key=lambda item: -item[0]):
        for name, direction, twist in removals:
            b.step(name, direction, twist=twist)
    b.step(base, -UP)
