"""Shafts in a housing: bearings, spacers and retaining rings on the shaft, end caps
screwed into tapped holes of the housing, optionally a hub on the shaft end."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Cylinder, Difference
from ..fasteners import fasten, size

__all__ = ["shaft", "annulus", "bolt_circle"]

UP = np.array([0.0, 0.0, 1.0])
#: Radial or axial gap (mm) between faces that must not be related: beyond any ISO 2768
#: tolerance plus fit clearance the relation extractor accepts.
CLEAR = 3.0


def annulus(r_in: float, r_out: float, z0: float, z1: float, center=(0.0, 0.0)) -> Difference:
    """Ring between radii r_in < r_out along z from z0 to z1 (mm)."""
    x, y = center
    return Difference(Cylinder(r_out, z1 - z0, (x, y, z0)), (Cylinder(r_in, z1 - z0 + 2, (x, y, z0 - 1)),))


def bolt_circle(count: int, radius: float, phase: float) -> np.ndarray:
    """(count, 2) points evenly spaced on a circle."""
    a = phase + np.arange(count) * 2 * np.pi / count
    return radius * np.column_stack([np.cos(a), np.sin(a)])


def shaft(b: Builder, target: int) -> None:
    """Housing with a through bore, 2-3 bearings and spacers on a shaft, rings, capped ends."""
    rng = b.rng
    r_s = float(rng.uniform(5, 20))
    r_b = r_s + float(rng.uniform(2 * CLEAR + 3, 18))
    n_bear = 3 if target >= 30 and rng.random() < 0.5 else 2
    widths = rng.uniform(8, 20, n_bear)
    gaps = rng.uniform(10, 60, n_bear - 1)
    t_ring = float(rng.uniform(CLEAR, CLEAR + 2))
    # axial layout from z = 0: ring, bearing, spacer, bearing, ..., ring
    segments = [("ring_0", t_ring)]
    for i in range(n_bear):
        segments.append((f"bearing_{i}", widths[i]))
        if i < n_bear - 1:
            segments.append((f"spacer_{i}", gaps[i]))
    segments.append(("ring_1", t_ring))
    z = np.concatenate([[0.0], np.cumsum([s for _, s in segments])])
    length = float(z[-1])
    hub = target >= 20 and rng.random() < 0.5
    fixed = 2 + len(segments) + 2 + hub  # housing, shaft, rings/bearings/spacers, caps, hub
    d = int(rng.choice([4, 5, 6, 8]))
    sz = size(d)
    washer = bool(rng.random() < 0.4)
    per_cap = int(np.clip(round((target - fixed) / (2 * (1 + washer))), 3, 8))
    r_bc = r_b + sz.washer_d2 / 2 + float(rng.uniform(2, 8))
    half = r_bc + sz.washer_d2 / 2 + float(rng.uniform(3, 12))
    housing = b.add("housing", Difference(Box((2 * half, 2 * half, length), (0, 0, length / 2)),
                                          (Cylinder(r_b, length + 2, (0, 0, -1)),)))
    t_cap = float(rng.uniform(4, 10))
    caps = []
    for k, (z0, z1) in enumerate([(-t_cap, 0.0), (length, length + t_cap)]):
        caps.append(b.add(f"cap_{k}", Difference(Box((2 * half, 2 * half, t_cap), (0, 0, (z0 + z1) / 2)),
                                                 (Cylinder(r_s + CLEAR, t_cap + 2, (0, 0, z0 - 1)),))))
    b.congruent(housing, caps[0], (0, 0, 0), UP)
    b.congruent(caps[1], housing, (0, 0, length), UP)
    stick = [float(rng.uniform(CLEAR + 2, 20)), float(rng.uniform(CLEAR + 2, 40))]
    hub_t = float(rng.uniform(8, 20))
    shaft_hi = length + t_cap + stick[1] + (hub_t + CLEAR if hub else 0.0)
    shaft_name = b.add("shaft", Cylinder(r_s, shaft_hi + t_cap + stick[0], (0, 0, -t_cap - stick[0])))
    previous = None
    for (name, _), z0, z1 in zip(segments, z[:-1], z[1:]):
        outer = r_b if name.startswith("bearing") else float(rng.uniform(r_s + CLEAR + 2, r_b - CLEAR))
        b.add(name, annulus(r_s, outer, float(z0), float(z1)))
        b.axial(shaft_name, name, (0, 0, (z0 + z1) / 2), UP, r_s)
        if name.startswith("bearing"):
            b.axial(name, housing, (0, 0, (z0 + z1) / 2), UP, r_b)
        if previous is not None:
            b.congruent(name, previous, (0, 0, z0), UP)
        previous = name
    b.congruent(segments[0][0], caps[0], (0, 0, 0), UP)
    b.congruent(caps[1], segments[-1][0], (0, 0, length), UP)
    removals = {0: [], 1: []}
    phase = float(rng.uniform(0, np.pi))
    for k, (point_z, axis, cap) in enumerate([(-t_cap, -UP, caps[0]), (length + t_cap, UP, caps[1])]):
        for j, (x, y) in enumerate(bolt_circle(per_cap, r_bc, phase)):
            joint = fasten(b, f"{k}{j}", (x, y, point_z), axis, [(cap, t_cap), (housing, 0.0)], d=d,
                           tapped=float(rng.uniform(1.5, 2.2) * d), washers=(washer, False))
            removals[k].extend(joint.removals)
    order = []
    if hub:
        z0 = length + t_cap + stick[1]
        hub_name = b.add("hub", annulus(r_s, r_s + float(rng.uniform(8, 40)), z0, z0 + hub_t))
        b.axial(shaft_name, hub_name, (0, 0, z0 + hub_t / 2), -UP, r_s)
        order.append(hub_name)
    for name, direction, twist in removals[1]:
        b.step(name, direction, twist=twist)
    for name in order + [caps[1], segments[-1][0], shaft_name] + [n for n, _ in segments[-2:0:-1]] + [segments[0][0]]:
        b.step(name, UP)
    for name, direction, twist in removals[0]:
        b.step(name, direction, twist=twist)
    b.step(caps[0], -UP)
    b.step(housing, UP)
