"""A Cranfield-benchmark-like assembly: a base plate, two uprights on dowel pins, a
separator block, a headed shaft carrying a pendulum and a spacer, and a top plate held by
square pegs (after Collins et al., 1985)."""

from __future__ import annotations

import numpy as np

from ..builder import Builder
from ..csg import Box, Cylinder, Difference, Union, rigid, rotation_to
from .pegboard import polygon_peg, side_walls
from .shaft import CLEAR

__all__ = ["cranfield"]

UP = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])
_TO_X = rotation_to(X)


def _along_x(shape, x0: float, y: float, z: float):
    """A z-axis shape turned to run along +x from x0."""
    return shape.moved(rigid(_TO_X, (x0, y, z)))


def cranfield(b: Builder, target: int) -> None:
    rng = b.rng
    dowels = 2 if target >= 14 or rng.random() < 0.5 else 1
    pegs = 2 if target >= 16 or rng.random() < 0.5 else 1
    separator = target >= 12 or rng.random() < 0.5
    gap = float(rng.uniform(50, 110))
    t_u = float(rng.uniform(14, 24))
    u_y = float(rng.uniform(70, 110))
    r_d = float(rng.uniform(2.5, 4.5))
    p_d = float(rng.uniform(8, 14))      # dowel length into each part
    half_peg = float(rng.uniform(3, 5))
    peg_depth = float(rng.uniform(8, 15))
    r_s = float(rng.uniform(4, 7))
    z_s = p_d + CLEAR + r_s + float(rng.uniform(12, 30))
    u_h = z_s + r_s + peg_depth + CLEAR + float(rng.uniform(6, 20))
    t_b = float(rng.uniform(8, 15))
    margin = float(rng.uniform(10, 30))
    span = gap + 2 * t_u
    base = b.add("base", Box((span + 2 * margin, u_y + 2 * margin, t_b), (0, 0, -t_b / 2)))
    xs = [-(gap + t_u) / 2, (gap + t_u) / 2]
    uprights = []
    dowel_names = []
    peg_names = []
    t_top = float(rng.uniform(6, 12))
    top = b.add("top_plate", Box((span + float(rng.uniform(0, 30)), u_y, t_top), (0, 0, u_h + t_top / 2)))
    for k, x in enumerate(xs):
        up = b.add(f"upright_{k}", Box((t_u, u_y, u_h), (x, 0, u_h / 2)))
        b.congruent(up, base, (x, 0, 0), UP)
        b.congruent(top, up, (x, 0, u_h), UP)
        uprights.append(up)
        for j, y in enumerate((-0.3 * u_y, 0.3 * u_y)[:dowels]):
            pin = b.add(f"dowel_{k}{j}", Cylinder(r_d, 2 * p_d, (x, y, -p_d)))
            b.cut(base, Cylinder(r_d, p_d + CLEAR + 1, (x, y, -p_d - CLEAR)))
            b.cut(up, Cylinder(r_d, p_d + CLEAR + 1, (x, y, -1)))
            b.axial(pin, base, (x, y, -p_d / 2), UP, r_d)
            b.axial(pin, up, (x, y, p_d / 2), -UP, r_d)
            dowel_names.append(pin)
        for j, y in enumerate((0.3 * u_y, -0.3 * u_y)[:pegs]):
            outline = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], dtype=float) * half_peg + (x, y)
            name = f"peg_{k}{j}"
            # the square peg stands on nothing: its hole in the upright is CLEAR deeper
            polygon_peg(b, name, top, outline, u_h - peg_depth, peg_depth + t_top, bottom=False)
            b.cut(up, Box((2 * half_peg, 2 * half_peg, peg_depth + CLEAR + 1),
                          (x, y, u_h - (peg_depth + CLEAR - 1) / 2)))
            side_walls(b, name, up, outline, u_h - 1.0)
            peg_names.append(name)
    # shaft along +x through both uprights, head outside upright_0
    y_s = 0.25 * u_y
    r_head, l_head = r_s + float(rng.uniform(3, 6)), float(rng.uniform(4, 8))
    x0 = xs[0] - t_u / 2
    x1 = xs[1] + t_u / 2 + float(rng.uniform(CLEAR + 2, 15))
    shaft = b.add("shaft", Union((_along_x(Cylinder(r_head, l_head), x0 - l_head, y_s, z_s),
                                  _along_x(Cylinder(r_s, x1 - x0), x0, y_s, z_s))))
    b.congruent(shaft, uprights[0], (x0, y_s, z_s), -X)
    for up, x in zip(uprights, xs):
        b.cut(up, _along_x(Cylinder(r_s, t_u + 2), x - t_u / 2 - 1, y_s, z_s))
        b.axial(shaft, up, (x, y_s, z_s), -X, r_s)
    t_p = float(rng.uniform(6, 12))
    p_w = float(rng.uniform(2 * r_s + 8, 0.5 * u_y - 2 * CLEAR))
    p_len = float(rng.uniform(r_s + 4, z_s - CLEAR - 1))
    p_up = min(p_w / 2, u_h - z_s - CLEAR - 1)  # the pendulum stays clear of the top plate
    inner0 = -gap / 2
    pendulum = b.add("pendulum", Difference(
        Box((t_p, p_w, p_len + p_up), (inner0 + t_p / 2, y_s, z_s + (p_up - p_len) / 2)),
        (_along_x(Cylinder(r_s, t_p + 2), inner0 - 1, y_s, z_s),)))
    b.congruent(pendulum, uprights[0], (inner0, y_s, z_s), X)
    b.axial(shaft, pendulum, (inner0 + t_p / 2, y_s, z_s), -X, r_s)
    r_sp = r_s + float(rng.uniform(CLEAR + 1, 8))
    spacer = b.add("spacer", _along_x(Difference(Cylinder(r_sp, gap - t_p), (Cylinder(r_s, gap - t_p + 2, (0, 0, -1)),)),
                                      inner0 + t_p, y_s, z_s))
    b.congruent(spacer, pendulum, (inner0 + t_p, y_s, z_s), X)
    b.congruent(spacer, uprights[1], (gap / 2, y_s, z_s), -X)
    b.axial(shaft, spacer, (0, y_s, z_s), -X, r_s)
    sep = None
    if separator:
        s_y = float(rng.uniform(15, 0.5 * u_y - 2 * CLEAR))
        s_h = float(rng.uniform(15, u_h - CLEAR - 5))
        y_c = -0.5 * u_y + float(rng.uniform(0, 0.5 * u_y - s_y - CLEAR)) + s_y / 2
        sep = b.add("separator", Box((gap, s_y, s_h), (0, y_c, s_h / 2)))
        b.congruent(sep, uprights[0], (-gap / 2, y_c, s_h / 2), X)
        b.congruent(sep, uprights[1], (gap / 2, y_c, s_h / 2), -X)
        b.congruent(sep, base, (0, y_c, 0), UP)
    for name in peg_names:
        b.step(name, UP)
    b.step(top, UP)
    b.step(shaft, -X)
    b.step(spacer, UP)
    b.step(pendulum, UP)
    if sep:
        b.step(sep, UP)
    for up in uprights:
        b.step(up, UP)
    for pin in dowel_names:
        b.step(pin, UP)
    b.step(base, -UP)
