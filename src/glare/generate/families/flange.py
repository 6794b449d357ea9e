"""Flange couplings: two hubs on two shafts, joined face to face by a bolt circle of
through bolts with nuts and washers, optionally centred by a spigot."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Cylinder, Difference, Union
from ..fasteners import fasten, size
from .shaft import CLEAR, bolt_circle

__all__ = ["flange"]

UP = np.array([0.0, 0.0, 1.0])


def flange(b: Builder, target: int) -> None:
    """Flange coupling: hubs with flanges, shafts against bore shoulders, bolt circle."""
    rng = b.rng
    d = int(rng.choice([4, 5, 6, 8, 10, 12]))
    sz = size(d)
    washers = (bool(rng.random() < 0.7), bool(rng.random() < 0.6))
    per = 2 + sum(washers)
    count = int(np.clip(round((target - 4) / per), 3, 12))
    r_s = float(rng.uniform(6, 30))
    r_boss = r_s + float(rng.uniform(6, 20))
    corner = sz.s / np.sqrt(3.0)  # nut across corners / 2
    r_bc = r_boss + max(corner, sz.washer_d2 / 2) + float(rng.uniform(2, 10))
    # neighbouring bolts must leave room for two washers or nuts
    r_bc = max(r_bc, (sz.washer_d2 + 3) / (2 * np.sin(np.pi / count)))
    r_f = r_bc + sz.washer_d2 / 2 + float(rng.uniform(3, 15))
    t_f = float(rng.uniform(max(8, d), 25))
    spigot = rng.random() < 0.6
    r_sp = float(rng.uniform(r_s * 0.5 + CLEAR + 2, r_boss - 1)) if spigot else 0.0
    h_sp = float(rng.uniform(2, 6)) if spigot else 0.0
    hubs, shafts = [], []
    for k, sign in enumerate((-1.0, 1.0)):
        boss = float(rng.uniform(15, 60))
        depth = float(rng.uniform(0.5 * boss, boss + 0.3 * t_f))
        if k == 1 and spigot:
            depth = min(depth, boss + t_f - h_sp - CLEAR - 2)
        outer = sign * (t_f + boss)  # the hub's far end
        shoulder = outer - sign * depth
        lo, hi = sorted((0.0, sign * t_f))
        body = Union((Cylinder(r_f, t_f, (0, 0, lo)),
                      Cylinder(r_boss, boss, (0, 0, min(sign * t_f, outer)))))
        bore_lo, bore_hi = min(outer, shoulder) - (sign < 0), max(outer, shoulder) + (sign > 0)
        tools = [Cylinder(r_s, bore_hi - bore_lo, (0, 0, bore_lo)),
                 Cylinder(r_s * 0.5, t_f + boss + 2, (0, 0, min(0, outer) - 1))]
        if spigot and k == 1:
            tools.append(Cylinder(r_sp, h_sp + CLEAR + 1, (0, 0, -1)))
        if spigot and k == 0:
            body = Union((body, Cylinder(r_sp, h_sp, (0, 0, 0))))
        hub = b.add(f"hub_{k}", Difference(body, tuple(tools)))
        length = float(rng.uniform(20, 120))
        s_lo, s_hi = sorted((shoulder, shoulder + sign * length))
        shaft = b.add(f"shaft_{k}", Cylinder(r_s, s_hi - s_lo, (0, 0, s_lo)))
        out = sign * UP
        b.axial(shaft, hub, (0, 0, shoulder + sign * depth / 2), out, r_s)
        b.congruent(shaft, hub, (0, 0, shoulder), out)
        hubs.append(hub)
        shafts.append(shaft)
    b.congruent(hubs[1], hubs[0], (0, 0, 0), UP)
    if spigot:
        b.axial(hubs[0], hubs[1], (0, 0, h_sp / 2), -UP, r_sp)
    removals = []
    for j, (x, y) in enumerate(bolt_circle(count, r_bc, float(rng.uniform(0, np.pi)))):
        joint = fasten(b, str(j), (x, y, t_f), UP, [(hubs[1], t_f), (hubs[0], t_f)], d=d, washers=washers,
                       protrusion=float(rng.uniform(1, 1.5 * d)))
        removals.extend(joint.removals)
    for name, direction, twist in removals:
        b.step(name, direction, twist=twist)
    b.step(shafts[1], UP)
    b.step(shafts[0], -UP)
    b.step(hubs[1], UP)
    b.step(hubs[0], -UP)
