"""Modules and gravity traps: assemblies whose order must respect gravity, groups and modules.

Every design stands on a ``base`` plate (top face at z = 0 in the design frame) and **+z is
up**: the builder turns the design about z only (:meth:`~glare.generate.builder.Builder.keep_up`),
so up stays (0, 0, 1) in the world and ``truth.json`` records ``"up": [0, 0, 1]``. A draw
builds one design, or two side by side on one base when the target part count is large:

``cartridge``: a bearing cartridge bolted into a frame
    ``frame`` (a plate on the base); ``cartridge`` (square flange with a round boss) on the
    frame, held by 2-4 screws ``bolt_c<k>`` (threaded, screwed into tapped holes of the
    frame; maybe washers ``washer_c<k>a``); a ``bearing`` ring in the boss's stepped bore,
    on its shoulder (zero-clearance fit, concentric + congruent); a ``shaft`` stub in the
    bearing (zero-clearance fit), hanging on the bearing by its collar. Module:
    ``[cartridge, bearing, shaft]``, without the screws: they join the module to the frame.
``riveted``: a riveted bracket
    A flat or L-shaped ``bracket`` riveted onto a small ``plate`` by 2-4 ``rivet_<k>`` with
    a head on either side (the lower heads sit in pockets of the base, clear of it); the
    plate lies on the base, maybe screwed to it by 1-2 ``bolt_r<k>`` (maybe washers).
    Group: ``[bracket, plate, rivet_0, ...]``: inseparable by translation, it leaves the
    base as one unit (after the screws).
``chain``: an interlinked chain on the plate
    ``link_0`` and ``link_2`` stand upright on the base; ``link_1`` lies flat through both,
    its ends resting on their lower bars (neither alone holds it) and pulled against their
    far bars. Group: ``[link_1, link_0, link_2]``. (Two links cannot both be held this
    way: a flat link through one upright link rests on one end and tips.)
``cantilever``: a part that needs its support first
    A ``beam`` lying on two ``post_<k>`` that stand on the base. The beam's centre of mass
    lies over neither post's top face, only between them: on one post it tips. The posts
    slide out sideways from under the beam, so a planner blind to gravity may take a post
    first, and its reversed order sets the beam on one post. Maybe also a ``shelf`` on the
    ledge of a stepped ``pillar``, overhanging the ledge until a ``strut`` under it is in
    place (the same trap with an asymmetric support).

Truth beyond the sequence (keys in :mod:`glare.generate.truth`):

- ``groups``: the riveted unit, the chain. Each leaves in one step that moves all of it;
  the step grasps the bracket or the flat link. ``translational`` stays true: the
  sequence takes every part out, a group as one unit (the self-check sweeps each member
  against the parts outside its group, and checks that no member leaves the others).
- ``modules``: the cartridge with its bearing and shaft.
- ``stable_before``: ``[a, b]`` for every part b that rests on an upward face of a (a
  planar contact with normal +z from a into b), that is, b stands, lies or hangs on a.
  Every support listed is needed: each part here rests on one part, or on two whose
  contact faces alone hold its centre of mass between them (beam on the posts, shelf on
  ledge and strut; the tests assert this geometrically). Left out: threaded parts (screws
  are held by their thread; their heads lie on the part they clamp, which the geometry
  already places first: a head covers it), and pairs inside one group (placed together).
  Geometry alone orders none of the pairs listed: each support a can leave straight down
  with b in place (the two alone; the tests sweep it), and the posts also sideways from
  under the beam with everything else in place.

The true sequence takes each design apart from the top (fasteners, then what rests on
what), the base last; its reverse places every support before what rests on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..builder import Builder
from ..csg import Box, Cylinder, Difference, Union
from ..fasteners import fasten, size
from .shaft import annulus

__all__ = ["gravity", "DESIGNS", "DESIGN_PARTS"]

UP = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])
#: Gap (mm) between faces that must not be related (as in the shaft family): beyond any
#: tolerance plus fit clearance the relation extractor accepts.
CLEAR = 3.0
#: Least distance (mm) of a centre of mass from the edge of a face it must not lie over.
_TIP = 3.0

#: Parts each design makes (without the base), fewest and most.
DESIGN_PARTS = {"cartridge": (6, 12), "riveted": (4, 10), "chain": (3, 3), "cantilever": (3, 6)}
DESIGNS = tuple(DESIGN_PARTS)


@dataclass(frozen=True)
class _Design:
    """One drawn design: its footprint on the base, the base depth it needs, how to build it.

    `place(b, x)` adds its parts with its footprint centred at (x, 0) and returns its
    removals ``(part, direction, twist, parts)`` in disassembly order.
    """

    name: str
    size: tuple[float, float]  # footprint (x, y), mm
    depth: float               # base material it needs below z = 0 (pockets, tapped holes), mm
    place: Callable[[Builder, float], list]


def _head_radius(sz) -> float:
    """Radius (mm) of the circle round a screw's head and washer."""
    return max(sz.washer_d2 / 2, sz.s / np.sqrt(3.0))


def _joint(b: Builder, tag: str, point, layers, d: int, washer: bool) -> list:
    joint = fasten(b, tag, point, UP, layers, d=d, tapped=float(b.rng.uniform(1.5, 2.0) * d), washers=(washer, False))
    return [(name, direction, twist, ()) for name, direction, twist in joint.removals]


# --------------------------------------------------------------------------- cartridge


def _cartridge(rng: np.random.Generator, budget: int) -> _Design:
    washer = bool(rng.random() < 0.5)
    screws = int(np.clip(round((budget - 4) / (1 + washer)), 2, 4))
    d = int(rng.choice([4, 5, 6]))
    sz = size(d)
    r_s = float(rng.uniform(4, 10))                   # shaft
    r_b = r_s + float(rng.uniform(2 * CLEAR + 3, 12))  # bearing outside = seat bore
    r_low = float(rng.uniform(r_s + CLEAR, r_b - 2))   # bore under the shoulder, clear of the shaft
    r_collar = float(rng.uniform(r_s + 2, r_b - CLEAR))
    t_collar, stub = float(rng.uniform(3, 8)), float(rng.uniform(10, 40))
    width = float(rng.uniform(6, 16))                  # bearing
    t_flange = float(rng.uniform(5, 12))
    h_boss = max(width + 3 - t_flange, 0.0) + float(rng.uniform(2, 15))
    r_boss = r_b + float(rng.uniform(4, 10))
    head = _head_radius(sz)
    q = (r_boss + head + CLEAR) / np.sqrt(2.0) + float(rng.uniform(0, 6))  # screw corner offset
    half = max(q + head + float(rng.uniform(2, 6)), r_boss + 2)
    t_frame = 2.0 * d + 6 + float(rng.uniform(0, 10))  # tapped hole + 3 mm below the bolt + floor
    margin = rng.uniform(5, 30, 2)
    size_xy = (2 * half + 2 * margin[0], 2 * half + 2 * margin[1])
    corners = [(1, 1), (-1, -1), (1, -1), (-1, 1)][:screws]

    def place(b: Builder, cx: float) -> list:
        zf = t_frame
        frame = b.add("frame", Box((*size_xy, t_frame), (cx, 0, zf / 2)))
        b.congruent(frame, "base", (cx, 0, 0), UP)
        z_top = zf + t_flange + h_boss
        z_seat = z_top - width
        cartridge = b.add("cartridge", Difference(
            Union((Box((2 * half, 2 * half, t_flange), (cx, 0, zf + t_flange / 2)),
                   Cylinder(r_boss, h_boss, (cx, 0, zf + t_flange)))),
            (Cylinder(r_b, width + 1, (cx, 0, z_seat)), Cylinder(r_low, z_seat - zf + 2, (cx, 0, zf - 1)))))
        b.congruent(cartridge, frame, (cx, 0, zf), UP)
        bearing = b.add("bearing", annulus(r_s, r_b, z_seat, z_top, (cx, 0)))
        b.axial(bearing, cartridge, (cx, 0, z_seat + width / 2), UP, r_b)
        b.congruent(bearing, cartridge, (cx, 0, z_seat), UP)
        # the shaft reaches below the bearing, clear of the lower bore and of the frame
        z_low = z_seat - float(b.rng.uniform(0, max(z_seat - zf - CLEAR, 0.0)))
        shaft = b.add("shaft", Union((Cylinder(r_s, z_top + t_collar + stub - z_low, (cx, 0, z_low)),
                                      Cylinder(r_collar, t_collar, (cx, 0, z_top)))))
        b.axial(shaft, bearing, (cx, 0, z_seat + width / 2), UP, r_s)
        b.congruent(shaft, bearing, (cx, 0, z_top), UP)
        b.module(cartridge, bearing, shaft)
        removals = []
        for k, (sx, sy) in enumerate(corners):
            removals += _joint(b, f"c{k}", (cx + sx * q, sy * q, zf + t_flange), [(cartridge, t_flange), (frame, 0.0)],
                               d, washer)
        return removals + [(shaft, UP, False, ()), (bearing, UP, False, ()), (cartridge, UP, False, ()),
                           (frame, UP, False, ())]

    return _Design("cartridge", size_xy, 0.0, place)


# --------------------------------------------------------------------------- riveted


def _riveted(rng: np.random.Generator, budget: int) -> _Design:
    washer = bool(rng.random() < 0.5)
    rivets = int(np.clip(budget - 2, 2, 4))
    bolts = int(np.clip(round((budget - 2 - rivets) / (1 + washer)), 0, 2))
    d = int(rng.choice([4, 5, 6]))
    sz = size(d)
    head = _head_radius(sz)
    r = float(rng.uniform(2, 3.5))
    r_head, t_head = r * float(rng.uniform(1.6, 2.0)), float(rng.uniform(1.5, 3))
    t_plate, t_flange = float(rng.uniform(4, 10)), float(rng.uniform(3, 8))
    cols = 1 if rivets <= 2 else 2
    rows = int(np.ceil(rivets / cols))
    pitch = 2 * r_head + float(rng.uniform(6, 14))
    edge = r_head + float(rng.uniform(4, 10))          # rivet centre to flange edge
    width = (rows - 1) * pitch + 2 * edge              # flange, along y
    web = rng.random() < 0.6                           # L bracket, else flat
    t_web, h_web = float(rng.uniform(3, 8)), float(rng.uniform(15, 50))
    length = (cols - 1) * pitch + 2 * edge + (t_web if web else 0.0)  # flange, along x
    plate_w = width + 2 * float(rng.uniform(0, 8))
    if bolts == 2:
        plate_w = max(plate_w, 4 * head + 8)
    # screws beside the flange on the plate's -x end, clear of it
    bolt_zone = (2 * head + CLEAR + float(rng.uniform(2, 8))) if bolts else float(rng.uniform(0, 20))
    plate_l = length + bolt_zone
    tapped_depth = 2.0 * d + 3.0
    depth = max(t_head + CLEAR, tapped_depth if bolts else 0.0) + 3.0
    xs = (np.arange(cols) - (cols - 1) / 2) * pitch
    ys = (np.arange(rows) - (rows - 1) / 2) * pitch
    holes = [(x, y) for x in xs for y in ys][:rivets]

    def place(b: Builder, cx: float) -> list:
        plate = b.add("plate", Box((plate_l, plate_w, t_plate), (cx, 0, t_plate / 2)))
        b.congruent(plate, "base", (cx, 0, 0), UP)
        x_flange = cx + plate_l / 2 - length / 2          # flange flush with the plate's +x end
        x_rivets = x_flange - (t_web / 2 if web else 0.0)  # rivet field centre, beside the web
        z_flange = t_plate + t_flange
        shape = Box((length, width, t_flange), (x_flange, 0, t_plate + t_flange / 2))
        if web:
            shape = Union((shape, Box((t_web, width, h_web), (x_flange + length / 2 - t_web / 2, 0,
                                                               z_flange + h_web / 2))))
        bracket = b.add("bracket", shape)
        b.congruent(bracket, plate, (x_flange, 0, t_plate), UP)
        names = []
        for k, (x, y) in enumerate(holes):
            x = x_rivets + x
            rivet = b.add(f"rivet_{k}", Union((
                Cylinder(r, z_flange, (x, y, 0)),
                Cylinder(r_head, t_head, (x, y, z_flange)),
                Cylinder(r_head, t_head, (x, y, -t_head)))))
            for part in (bracket, plate):
                b.cut(part, Cylinder(r, z_flange + 2, (x, y, -1)))
            b.cut("base", Cylinder(r_head + CLEAR, t_head + CLEAR + 1, (x, y, -t_head - CLEAR)))
            b.axial(rivet, bracket, (x, y, t_plate + t_flange / 2), UP, r)
            b.axial(rivet, plate, (x, y, t_plate / 2), UP, r)
            b.congruent(rivet, bracket, (x, y, z_flange), UP)
            b.congruent(rivet, plate, (x, y, 0), -UP)
            names.append(rivet)
        b.group(bracket, plate, *names)
        removals = []
        x_bolt = cx - plate_l / 2 + head + float(b.rng.uniform(1, max(bolt_zone - 2 * head - CLEAR, 1.0)))
        y_bolt = [0.0] if bolts == 1 else [-(plate_w / 2 - head - 2), plate_w / 2 - head - 2]
        for k, y in enumerate(y_bolt[:bolts]):
            removals += _joint(b, f"r{k}", (x_bolt, y, t_plate), [(plate, t_plate), ("base", 0.0)], d, washer)
        return removals + [(bracket, UP, False, (bracket, plate, *names))]

    return _Design("riveted", (plate_l, plate_w), depth, place)


# --------------------------------------------------------------------------- chain


def _chain(rng: np.random.Generator, budget: int) -> _Design:
    w = float(rng.uniform(4, 8))
    a = float(rng.uniform(4 * w + CLEAR + 1, 7 * w + CLEAR))  # link length: the upright links stay apart
    c = float(rng.uniform(3.5 * w, 5.5 * w))                   # link width
    pitch = a - 2 * w
    total = 2 * pitch + a

    def place(b: Builder, cx: float) -> list:
        x0 = cx - pitch
        centres = [x0, x0 + pitch, x0 + 2 * pitch]
        names = []
        for k, x in enumerate(centres):
            if k == 1:  # lying flat, its bars through the uprights, resting on their lower bars
                outer, hole = Box((a, c, w), (x, 0, 1.5 * w)), Box((a - 2 * w, c - 2 * w, w + 2), (x, 0, 1.5 * w))
            else:       # standing upright in the xz plane
                outer, hole = Box((a, w, c), (x, 0, c / 2)), Box((a - 2 * w, w + 2, c - 2 * w), (x, 0, c / 2))
            names.append(b.add(f"link_{k}", Difference(outer, (hole,))))
        b.congruent(names[0], "base", (centres[0], 0, 0), UP)
        b.congruent(names[2], "base", (centres[2], 0, 0), UP)
        # pulled taut: each link's near bar against the inside of the previous link's far bar
        b.congruent(names[1], names[0], (centres[1] - a / 2 + w, 0, 0), -X)
        b.congruent(names[2], names[1], (centres[2] - a / 2 + w, 0, 0), -X)
        b.congruent(names[1], names[0], (centres[1] - a / 2 + w / 2, 0, w), UP)
        b.congruent(names[1], names[2], (centres[1] + a / 2 - w / 2, 0, w), UP)
        b.group(names[1], names[0], names[2])
        return [(names[1], UP, False, (names[1], names[0], names[2]))]

    return _Design("chain", (total, c), 0.0, place)


# --------------------------------------------------------------------------- cantilever


def _cantilever(rng: np.random.Generator, budget: int) -> _Design:
    ledge = budget >= 6 and rng.random() < 0.7
    px, py = rng.uniform(8, 20, 2)
    h = float(rng.uniform(15, 60))
    span = px + float(rng.uniform(2 * _TIP + 8, 60))  # post centre to post centre
    t_beam = float(rng.uniform(4, 12))
    w_beam = py + float(rng.uniform(0, 20))
    # centre of mass between the posts, over neither top face
    lo, hi = -span / 2 + px / 2 + _TIP, span / 2 - px / 2 - _TIP
    x_com = float(rng.uniform(lo, hi))
    reach = max(x_com + span / 2 + px / 2, span / 2 + px / 2 - x_com)  # from the centre to the far post edge
    l_beam = 2 * (reach + float(rng.uniform(0, 30)))
    posts_x = (min(-span / 2 - px / 2, x_com - l_beam / 2), max(span / 2 + px / 2, x_com + l_beam / 2))
    if ledge:
        w_col, w_ledge = float(rng.uniform(8, 20)), float(rng.uniform(8 + CLEAR, 20))
        h_ledge, h_col = float(rng.uniform(15, 50)), float(rng.uniform(10, 40))
        d_pillar = float(rng.uniform(12, 30))
        sx, sy = float(rng.uniform(6, 14)), float(rng.uniform(6, 14))
        t_shelf = float(rng.uniform(4, 10))
        w_shelf = min(d_pillar, sy) + float(rng.uniform(0, 10))
        # local x from the pillar's back face: column [0, w_col], ledge [w_col, w_col + w_ledge]
        ledge_end = w_col + w_ledge
        start = w_col + CLEAR  # the shelf's back end, clear of the column
        xs = max(start + 1.5 * sx + 2 * _TIP, ledge_end + CLEAR + sx / 2) + float(rng.uniform(5, 40))
        com_lo = max(ledge_end + _TIP, (xs + sx / 2 + start) / 2)
        com_hi = xs - sx / 2 - _TIP
        x_shelf = float(rng.uniform(com_lo, com_hi))
        l_shelf = 2 * (x_shelf - start)
        ledge_len = max(start + l_shelf, xs + sx / 2)
    else:
        ledge_len = 0.0
    gap = float(rng.uniform(10, 30))
    posts_len = posts_x[1] - posts_x[0]
    total = posts_len + (gap + ledge_len if ledge else 0.0)
    depth_y = max(w_beam, py, (max(d_pillar, w_shelf, sy) if ledge else 0.0))

    def place(b: Builder, cx: float) -> list:
        x_left = cx - total / 2
        x_mid = x_left - posts_x[0]  # posts' local 0 (midway between them)
        posts = []
        for k, x in enumerate((x_mid - span / 2, x_mid + span / 2)):
            posts.append(b.add(f"post_{k}", Box((px, py, h), (x, 0, h / 2))))
            b.congruent(posts[k], "base", (x, 0, 0), UP)
        beam = b.add("beam", Box((l_beam, w_beam, t_beam), (x_mid + x_com, 0, h + t_beam / 2)))
        for post in posts:
            b.congruent(beam, post, (x_mid, 0, h), UP)
        # the posts leave sideways, as they could with the beam still on them
        removals = [(beam, UP, False, ()), (posts[0], Y, False, ()), (posts[1], -Y, False, ())]
        if ledge:
            x0 = x_left + posts_len + gap  # the pillar's back face
            pillar = b.add("pillar", Union((
                Box((w_col, d_pillar, h_ledge + h_col), (x0 + w_col / 2, 0, (h_ledge + h_col) / 2)),
                Box((w_ledge, d_pillar, h_ledge), (x0 + w_col + w_ledge / 2, 0, h_ledge / 2)))))
            b.congruent(pillar, "base", (x0, 0, 0), UP)
            strut = b.add("strut", Box((sx, sy, h_ledge), (x0 + xs, 0, h_ledge / 2)))
            b.congruent(strut, "base", (x0 + xs, 0, 0), UP)
            shelf = b.add("shelf", Box((l_shelf, w_shelf, t_shelf), (x0 + x_shelf, 0, h_ledge + t_shelf / 2)))
            b.congruent(shelf, pillar, (x0, 0, h_ledge), UP)
            b.congruent(shelf, strut, (x0, 0, h_ledge), UP)
            removals += [(shelf, UP, False, ()), (strut, UP, False, ()), (pillar, UP, False, ())]
        return removals

    return _Design("cantilever", (total, depth_y), 0.0, place)


_DRAW = {"cartridge": _cartridge, "riveted": _riveted, "chain": _chain, "cantilever": _cantilever}


def _choose(rng: np.random.Generator, budget: int) -> list[tuple[str, int]]:
    """Designs and the part budget of each: one design, or two when one cannot reach `budget`
    (or, now and then, when two can)."""
    fits = [n for n, (lo, hi) in DESIGN_PARTS.items() if lo <= budget <= hi]
    pairs = [(m, n) for i, m in enumerate(DESIGNS) for n in DESIGNS[i + 1:]
             if DESIGN_PARTS[m][0] + DESIGN_PARTS[n][0] <= budget <= DESIGN_PARTS[m][1] + DESIGN_PARTS[n][1]]
    if pairs and (not fits or rng.random() < 0.4):
        first, second = pairs[int(rng.integers(len(pairs)))]
        (lo1, hi1), (lo2, hi2) = DESIGN_PARTS[first], DESIGN_PARTS[second]
        share = int(rng.integers(max(lo1, budget - hi2), min(hi1, budget - lo2) + 1))
        return [(first, share), (second, budget - share)]
    if not fits:  # below every design's range: the smallest one
        fits = [min(DESIGNS, key=lambda n: DESIGN_PARTS[n][0])]
    return [(fits[int(rng.integers(len(fits)))], budget)]


def gravity(b: Builder, target: int, *, designs=None) -> None:
    """One or two gravity designs on a base plate, +z kept up (see the module docstring).

    Parameters
    ----------
    b : Builder
    target : int
        Part count to aim for, the base included.
    designs : sequence of str, optional
        Build these designs (names from :data:`DESIGNS`, each at most once) instead of
        drawing them; each gets an equal share of `target`.

    Raises
    ------
    ValueError
        For an unknown or repeated design.
    """
    rng = b.rng
    budget = max(int(target) - 1, 1)
    if designs is None:
        chosen = _choose(rng, budget)
    else:
        designs = list(designs)
        unknown = [n for n in designs if n not in _DRAW]
        if unknown or len(set(designs)) != len(designs) or not designs:
            raise ValueError(f"designs must be distinct names from {', '.join(DESIGNS)}, got {designs}")
        chosen = [(n, max(budget // len(designs), 1)) for n in designs]
    drawn = [_DRAW[name](rng, share) for name, share in chosen]
    gaps = rng.uniform(15, 40, len(drawn) + 1)
    length = float(sum(d.size[0] for d in drawn) + gaps.sum())
    width = float(max(d.size[1] for d in drawn) + 2 * rng.uniform(8, 25))
    thickness = max(max(d.depth for d in drawn), 4.0) + float(rng.uniform(4, 10))
    b.keep_up()
    base = b.add("base", Box((length, width, thickness), (0, 0, -thickness / 2)))
    x = -length / 2
    removals = []
    for design, gap in zip(drawn, gaps):
        x += gap + design.size[0] / 2
        removals += design.place(b, x)
        x += design.size[0] / 2
    for name, direction, twist, parts in removals:
        b.step(name, direction, twist=twist, parts=parts)
    b.step(base, UP)
    grouped = {p: k for k, g in enumerate(b.groups) for p in g}
    threaded = b.threaded
    for support, part in b.resting():
        if part in threaded or (part in grouped and grouped.get(support) == grouped[part]):
            continue
        b.before(support, part)
