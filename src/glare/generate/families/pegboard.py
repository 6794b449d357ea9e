"""Peg-in-hole boards like the FMB board: round, square, hexagonal and oblong pegs in
blind holes of a board, optionally screwed onto a base plate."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Cylinder, Prism
from ..fasteners import fasten

__all__ = ["pegboard", "polygon_peg", "side_walls"]

UP = np.array([0.0, 0.0, 1.0])


def polygon_peg(b: Builder, name: str, board: str, outline: np.ndarray, z_bottom: float, length: float,
                *, bottom: bool = True) -> None:
    """Prism peg with counter-clockwise `outline` (k, 2) from z_bottom up, in a hole of the same
    outline in `board`; one congruent relation per side and, with `bottom`, one for the
    bottom of the blind hole it stands in."""
    b.add(name, Prism(tuple(map(tuple, outline)), length, z_bottom))
    b.cut(board, Prism(tuple(map(tuple, outline)), length + 50.0, z_bottom))
    if bottom:
        b.congruent(name, board, (*outline.mean(axis=0), z_bottom), UP)
    side_walls(b, name, board, outline, z_bottom + 1.0)


def side_walls(b: Builder, peg: str, holder: str, outline: np.ndarray, z: float) -> None:
    """Congruent relations between the sides of a prism peg (`outline` (k, 2), counter-clockwise)
    and the walls of its hole in `holder`; `z` is a height inside the hole."""
    for p, q in zip(outline, np.roll(outline, -1, axis=0)):
        edge = q - p
        outward = np.array([edge[1], -edge[0], 0.0]) / np.linalg.norm(edge)
        b.congruent(peg, holder, (*(p + q) / 2, z), -outward)


def pegboard(b: Builder, target: int) -> None:
    """Board with pegs of several cross-sections; optional base plate and screws."""
    rng = b.rng
    base = target >= 6 and rng.random() < 0.4
    n_screws = 4 if base else 0
    count = max(1, target - 1 - (1 + n_screws if base else 0))
    pitch = float(rng.uniform(22, 40))
    nx = max(1, int(np.ceil(np.sqrt(count * rng.uniform(1.0, 2.0)))))
    ny = max(1, int(np.ceil(count / nx)))
    margin = pitch * 0.75 + (12.0 if base else 0.0)
    length, width = (nx - 1) * pitch + 2 * margin, (ny - 1) * pitch + 2 * margin
    thick = float(rng.uniform(15, 30))
    board = b.add("board", Box((length, width, thick), (0, 0, thick / 2)))
    cells = np.array([(x, y) for x in np.linspace(-(nx - 1) * pitch / 2, (nx - 1) * pitch / 2, nx)
                      for y in np.linspace(-(ny - 1) * pitch / 2, (ny - 1) * pitch / 2, ny)])
    cells = cells[np.sort(rng.permutation(len(cells))[:count])]
    pegs = []
    for k, (x, y) in enumerate(cells):
        kind = rng.choice(["round", "square", "hex", "oblong"])
        depth = float(rng.uniform(6, thick - 4))
        z0 = thick - depth
        peg_len = depth + float(rng.uniform(8, 40))
        half = float(rng.uniform(4, pitch / 2 - 5))
        name = f"peg_{kind}_{k}"
        if kind == "round":
            b.add(name, Cylinder(half, peg_len, (x, y, z0)))
            b.cut(board, Cylinder(half, peg_len + 50, (x, y, z0)))
            b.axial(name, board, (x, y, z0 + depth / 2), UP, half)
            b.congruent(name, board, (x, y, z0), UP)
        else:
            sides = {"square": 4, "hex": 6, "oblong": 4}[kind]
            a = float(rng.uniform(0, np.pi))
            angles = a + np.arange(sides) * 2 * np.pi / sides
            outline = half * np.column_stack([np.cos(angles), np.sin(angles)])
            if kind == "oblong":
                rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
                outline = np.array([(-1, -0.45), (1, -0.45), (1, 0.45), (-1, 0.45)]) * half @ rot.T
            polygon_peg(b, name, board, outline + (x, y), z0, peg_len)
        pegs.append(name)
    for name in pegs:
        b.step(name, UP)
    if base:
        d = int(rng.choice([4, 5, 6]))
        t_base = float(rng.uniform(8, 16))
        grow = float(rng.uniform(0, 20))
        plate = b.add("base", Box((length + 2 * grow, width + 2 * grow, t_base), (0, 0, -t_base / 2)))
        b.congruent(board, plate, (0, 0, 0), UP)
        corner = np.array([length / 2 - 7.0, width / 2 - 7.0])
        removals = []
        for j, (sx, sy) in enumerate([(-1, -1), (1, -1), (1, 1), (-1, 1)]):
            joint = fasten(b, str(j), (sx * corner[0], sy * corner[1], thick), UP, [(board, thick), (plate, 0.0)],
                           d=d, tapped=float(rng.uniform(1.5, 2) * d), washers=(False, False))
            removals.extend(joint.removals)
        for name, direction, twist in removals:
            b.step(name, direction, twist=twist)
        b.step(board, UP)
        b.step(plate, UP)
    else:
        b.step(board, UP)
