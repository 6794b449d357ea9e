"""Boxes: an open box with a (screwed) lid and a rack holding parts in slots cut at
arbitrary angles, or a cabinet with drawers on slide rails."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Difference, rigid, rotation_to
from ..fasteners import fasten
from .shaft import CLEAR

__all__ = ["box"]

UP = np.array([0.0, 0.0, 1.0])
FRONT = np.array([0.0, -1.0, 0.0])


def _spin(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation taking +z to `axis`, turned by `angle` about it."""
    c, s = np.cos(angle), np.sin(angle)
    return rotation_to(axis) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _lid_box(b: Builder, target: int) -> None:
    rng = b.rng
    inserts = int(np.clip(target - 3, 1, 8))
    screws = 4 if target - 3 - inserts >= 4 and rng.random() < 0.7 else 0
    inserts = int(np.clip(target - 3 - screws, 1, 8))
    wall = float(rng.uniform(9, 14)) if screws else float(rng.uniform(3, 10))
    floor = float(rng.uniform(3, 10))
    pitch = float(rng.uniform(30, 45))
    rack_x, rack_y = inserts * pitch, float(rng.uniform(40, 70))
    inner_x, inner_y = rack_x + 2 * float(rng.uniform(CLEAR + 30, 60)), rack_y + 2 * float(rng.uniform(CLEAR + 30, 60))
    rack_h = float(rng.uniform(25, 45))
    height = floor + rack_h + float(rng.uniform(CLEAR + 8, 24))
    body = b.add("body", Difference(Box((inner_x + 2 * wall, inner_y + 2 * wall, height), (0, 0, height / 2)),
                                    (Box((inner_x, inner_y, height), (0, 0, floor + height / 2)),)))
    t_lid = float(rng.uniform(3, 8))
    lid = b.add("lid", Box((inner_x + 2 * wall, inner_y + 2 * wall, t_lid), (0, 0, height + t_lid / 2)))
    b.congruent(lid, body, (0, 0, height), UP)
    rack = b.add("rack", Box((rack_x, rack_y, rack_h), (0, 0, floor + rack_h / 2)))
    b.congruent(rack, body, (0, 0, floor), UP)
    removals = []
    if screws:
        cx, cy = inner_x / 2 + wall / 2, inner_y / 2 + wall / 2
        for j, (sx, sy) in enumerate([(-1, -1), (1, -1), (1, 1), (-1, 1)]):
            joint = fasten(b, str(j), (sx * cx, sy * cy, height + t_lid), UP, [(lid, t_lid), (body, 0.0)],
                           d=int(rng.choice([3, 4, 5])), tapped=float(rng.uniform(6, 10)), washers=(False, False))
            removals.extend(joint.removals)
    slot_dirs = []
    top = floor + rack_h
    for k in range(inserts):
        tilt = np.radians(rng.uniform(5, 32))
        heading = rng.uniform(0, 2 * np.pi)
        s = np.array([np.sin(tilt) * np.cos(heading), np.sin(tilt) * np.sin(heading), np.cos(tilt)])
        a, c = float(rng.uniform(6, pitch - 20)), float(rng.uniform(6, min(rack_y - 20, 30)))
        depth = float(rng.uniform(12, rack_h - 8))
        sticks = float(rng.uniform(4, height - top - CLEAR - 2))
        x = -rack_x / 2 + pitch * (k + 0.5)
        # the slot axis meets the rack top at (x, 0, top); its bottom lies `depth` below along -s
        foot = np.array([x, 0.0, top]) - s * depth / s[2]
        length = depth / s[2] + sticks
        frame = rigid(_spin(s, float(rng.uniform(0, np.pi))), foot)
        # the tilted top corners rise above the axis: keep them CLEAR below the lid
        corners = np.array([(x_, y_, length) for x_ in (-a / 2, a / 2) for y_ in (-c / 2, c / 2)])
        rise = float((corners @ frame[:3, :3].T)[:, 2].max() + foot[2]) - (height - CLEAR - 1)
        if rise > 0:
            length -= rise / s[2]
        name = b.add(f"insert_{k}", Box((a, c, length), (0, 0, length / 2)).moved(frame))
        b.cut(rack, Box((a, c, length + 400), (0, 0, (length + 400) / 2)).moved(frame))
        rot = frame[:3, :3]
        b.congruent(name, rack, foot, s)
        for axis, half in ((0, a / 2), (1, c / 2)):
            for sign in (1.0, -1.0):
                out = sign * rot[:, axis]
                b.congruent(name, rack, foot + out * half + s * 1.0, -out)
        slot_dirs.append((name, s))
    for name, direction, twist in removals:
        b.step(name, direction, twist=twist)
    b.step(lid, UP)
    for name, s in slot_dirs:
        b.step(name, s)
    b.step(rack, UP)
    b.step(body, UP)


def _cabinet(b: Builder, target: int) -> None:
    rng = b.rng
    levels = int(np.clip(round((target - 1) / 3), 1, 4))
    wall = float(rng.uniform(4, 12))
    inner_x, inner_y = float(rng.uniform(120, 400)), float(rng.uniform(150, 400))
    level_h = float(rng.uniform(50, 120))
    rail_w, rail_h = 2 * CLEAR + float(rng.uniform(2, 8)), float(rng.uniform(6, 14))
    height = 2 * wall + levels * level_h
    body = b.add("body", Difference(
        Box((inner_x + 2 * wall, inner_y + wall, height), (0, wall / 2, height / 2)),
        (Box((inner_x, inner_y + 2, height - 2 * wall), (0, -1.0, height / 2)),)))
    half_y = inner_y / 2
    steps = []
    for k in range(levels):
        z0 = wall + k * level_h + CLEAR
        rails = []
        for side in (-1.0, 1.0):
            x_in = side * (inner_x / 2 - rail_w / 2)
            rail = b.add(f"rail_{k}{'lr'[side > 0]}", Box((rail_w, inner_y - CLEAR, rail_h),
                                                          (x_in, (CLEAR) / 2, z0 + rail_h / 2)))
            b.congruent(rail, body, (side * inner_x / 2, 0, z0 + rail_h / 2), np.array([-side, 0, 0]))
            b.congruent(rail, body, (x_in, half_y, z0 + rail_h / 2), FRONT)
            rails.append(rail)
        d_h = level_h - rail_h - 2 * CLEAR - float(rng.uniform(0, 10))
        t = float(rng.uniform(2, 5))
        d_x, d_y = inner_x - 2 * CLEAR, inner_y - CLEAR - float(rng.uniform(CLEAR, 20))
        z_d = z0 + rail_h
        drawer = b.add(f"drawer_{k}", Difference(
            Box((d_x, d_y, d_h), (0, -half_y + d_y / 2, z_d + d_h / 2)),
            (Box((d_x - 2 * t, d_y - 2 * t, d_h), (0, -half_y + d_y / 2, z_d + t + d_h / 2)),)))
        for rail in rails:
            b.congruent(drawer, rail, (0, 0, z_d), UP)
        steps.append((drawer, rails))
    for drawer, rails in steps[::-1]:
        b.step(drawer, FRONT)
        for rail in rails:
            b.step(rail, FRONT)
    b.step(body, UP)


def box(b: Builder, target: int) -> None:
    """A lidded box with parts in angled slots, or a cabinet with drawers on rails."""
    # a cabinet has 1 + 3 parts per drawer (at most 13); beyond that only the lidded box fits
    (_cabinet if target <= 13 and b.rng.random() < 0.45 else _lid_box)(b, target)
