"""The put-down table: where each step's parts lie on it, turned for their grasp.

Each step's parts get a feeder pose on the table (:func:`put_down_layout`): turned so that
their grasp comes in from above (a kitting nest holds them so), laid out in shelves, the
deepest first, ``gap`` apart, their lowest point ``drop`` above the table's top (the
hand lets go just above it), or higher where the hand's pads reach below the part (a part
thinner than the pads are long rests on a nest narrower than the jaws' gap, so the pads stay
``drop`` above the table). Each slot is as wide as the part and the pads and fingers beside
it. Where the parts do not fit the table as the cell file writes it, the table grows away
from the assembly until they do, and every slot beyond the written table must have joint
solutions at its pre-grasp and grasp (else the cell file is refused, saying what to change);
the plan's warnings say how large it grew. A layout that does not fit the table is refused.

Examples
--------
>>> import numpy as np
>>> downward_rotation(None).tolist() == np.eye(3).tolist()
True
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..errors import ConfigError
from ..model.assembly import Assembly
from ..model.hand import Grasp, Hand
from ..model.plan import Step
from .layout import CellLayout, Slab

__all__ = ["SlotReach", "downward_rotation", "slot_box", "put_down_layout", "feeder_poses"]

#: Whether the arm reaches a slot on the put-down table: ``reaches(step, feeder)`` with the
#: step's parts moved by `feeder` (4, 4) from assembled onto the table (:func:`put_down_layout`).
SlotReach = Callable[[Step, np.ndarray], bool]


def downward_rotation(grasp: Grasp | None) -> np.ndarray:
    """(3, 3) float: the smallest rotation that turns the grasp's approach straight down (-z),
    so the hand picks the part from above on the table; identity without a grasp."""
    if grasp is None:
        return np.eye(3)
    a = np.asarray(grasp.approach, dtype=np.float64)
    down = np.array([0.0, 0.0, -1.0])
    axis = np.cross(a, down)
    sin, cos = np.linalg.norm(axis), float(a @ down)
    if sin < 1e-9:
        if cos > 0:
            return np.eye(3)
        axis, sin, cos = np.asarray(grasp.pose)[:3, 1], 0.0, -1.0  # from below: half a turn about the jaws
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + sin * k + (1 - cos) * (k @ k)


def slot_box(assembly: Assembly, step: Step, rotation: np.ndarray, grasp: Grasp | None,
               hand: Hand | None) -> tuple[np.ndarray, np.ndarray]:
    """(lo (3,), hi (3,)): the box a step's parts take on the table once turned by `rotation`
    (3, 3), about their assembled origin, with the hand that picks them there.

    The hand's pieces that come down beside the parts (those whose bottom lies below the
    parts' top: a parallel gripper's pads, often its fingers) widen the box, so a neighbour
    is not where a pad must go; the lowest of them deepens it, so a part thinner than the
    pads are long rests on a nest that high (the hand reaches down around it, not into the
    table).
    """
    vertices = np.vstack([assembly.part(p).vertices for p in step.parts]) @ rotation.T
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    if grasp is None or hand is None:
        return lo, hi
    pose = np.eye(4)
    pose[:3, :3] = rotation @ np.asarray(grasp.pose)[:3, :3]
    pose[:3, 3] = rotation @ np.asarray(grasp.pose)[:3, 3]
    top = hi[2]
    for b in hand.boxes(hand.open_width(grasp.width)):
        corners = b.corners(pose)
        if corners[:, 2].min() < top:
            lo, hi = np.minimum(lo, corners.min(axis=0)), np.maximum(hi, corners.max(axis=0))
    hi[2] = top
    return lo, hi


def _hand_of(hands: Sequence[Hand], grasp: Grasp | None) -> Hand | None:
    if grasp is None:
        return None
    return next((h for h in hands if h.name == grasp.tool), None)


def _pack(sizes: Sequence[tuple[str, float, float]], width: float, depth: float, gap: float,
          first_fit: bool) -> dict[str, tuple[float, float]] | str:
    """Shelf packing of boxes on a `width` x `depth` rectangle, `gap` apart and from its edges.

    `sizes` gives ``(name, along, across)`` per box, in packing order. Each shelf runs along
    the rectangle from its start corner and is as deep as its first box; the next shelf starts
    a gap beyond it. `first_fit`: a box goes into the first shelf with room left along it (the
    boxes come deepest first, so any earlier shelf is deep enough); else into the last shelf
    only (a new one where it has no room).

    Returns
    -------
    dict of str to (float, float), or str
        Each box's offset (along, across) from the start corner; or the name of the first box
        that has no room.
    """
    shelves: list[list[float]] = []  # [start across, depth, next free along]
    out = {}
    for name, along, across in sizes:
        shelf = next((s for s in (shelves if first_fit else shelves[-1:]) if s[2] + along <= width - gap), None)
        if shelf is None:
            start = gap if not shelves else shelves[-1][0] + shelves[-1][1] + gap
            if gap + along > width - gap or start + across > depth - gap:
                return name
            shelf = [start, across, gap]
            shelves.append(shelf)
        out[name] = (shelf[2], shelf[0])
        shelf[2] += along + gap
    return out


#: Each step a table that does not hold the parts grows by, as a share of its written size
#: along the axis it grows on.
_TABLE_GROWTH = 0.1
#: Growth steps tried at most before a table that still does not hold the parts is refused.
_TABLE_GROWTH_STEPS = 200


def put_down_layout(assembly: Assembly, steps: Sequence[Step], layout: CellLayout, drop: float,
                    hands: Sequence[Hand] = (), reaches: SlotReach | None = None
                    ) -> tuple[dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], Slab]:
    """Where each step's parts lie on the put-down table, and the table that holds them.

    The parts are turned so that the step's grasp comes in from above (:func:`downward_rotation`);
    each takes a slot as wide as its box on the table, with the step's hand's pieces that come
    down beside it (when the hand is among `hands`, :func:`slot_box`), `gap` apart, its
    lowest point (or its hand's) `drop` above the table's top. The slots are shelves
    (:func:`_pack`), the deepest parts first:

    1. in rows along x from the table's -x, -y corner, each row begun where the next part
       would pass the +x edge (what fits this way lies so, as it always has);
    2. else every part in the first row with room left, the rows along the table's longer
       side from its corner towards the assembly (the arm stands beside the assembly, so
       that corner is nearest it), the largest parts there;
    3. else, with `reaches`, the table grows away from the assembly (its edges towards the
       assembly stay where the cell file puts them, clear of the assembly and of the links
       that reach low there), a tenth of its written size at a time, along whichever axis
       leaves its farthest corner nearer the arm's base, until the parts fit as in 2. Every
       slot that lies beyond the written table must then be in the arm's reach
       (`reaches(step, feeder pose)`): a slot the arm cannot reach holds nothing.

    Parameters
    ----------
    assembly : Assembly
    steps : sequence of Step
        One slot per step (its parts together), with its grasp.
    layout : CellLayout
        Placed in the assembly's frame (:meth:`~glare.cell.layout.CellLayout.placed`).
    drop : float
        Height above the table's top at which parts are let go, assembly units.
    hands : sequence of Hand
    reaches : callable or None
        ``reaches(step, feeder)`` (feeder (4, 4): the parts' motion from assembled to the
        table): whether the arm has joint solutions there (the builder's IK at the slot's
        pre-grasp and grasp). None: the table never grows.

    Returns
    -------
    (dict, Slab)
        ``{part: (feeder pose (4, 4), slot lo (3,), slot hi (3,))}`` (the slot: the box the
        parts and the hand's low pieces take, world frame), and the table (the written one,
        or grown).

    Raises
    ------
    ConfigError
        When the parts do not fit the table (and it may not grow), or a slot of the grown
        table lies out of the arm's reach; the message says what to change in the cell file.
    """
    table, gap = layout.putdown, layout.gap
    turned = {}
    for step in steps:
        rotation = downward_rotation(step.grasp)
        turned[step.part] = (rotation, *slot_box(assembly, step, rotation, step.grasp, _hand_of(hands, step.grasp)))
    by_step = {s.part: s for s in steps}
    deepest = sorted(steps, key=lambda s: -(turned[s.part][2][1] - turned[s.part][1][1]))
    where = layout.source or "cell"

    def slots(slab: Slab, corner: np.ndarray, signs: np.ndarray, axis: int, first_fit: bool):
        """The slots on `slab` packed from `corner` (2,) inwards (`signs` (2,): which way
        along x and y), rows along `axis`; or the first part with no room."""
        across = 1 - axis
        size = lambda name: turned[name][2] - turned[name][1]  # noqa: E731
        order = [s.part for s in deepest] if not first_fit else [s.part for s in sorted(
            steps, key=lambda s: (-size(s.part)[across], -size(s.part)[axis], s.part))]
        packed = _pack([(p, size(p)[axis], size(p)[across]) for p in order], slab.size[axis], slab.size[across],
                       gap, first_fit)
        if isinstance(packed, str):
            return packed
        out = {}
        for part, (u, v) in packed.items():
            rotation, bmin, bmax = turned[part]
            extent = bmax - bmin
            low = np.zeros(2)
            for k, offset in ((axis, u), (across, v)):
                low[k] = corner[k] + offset if signs[k] > 0 else corner[k] - offset - extent[k]
            pose = np.eye(4)
            pose[:3, :3] = rotation
            pose[:3, 3] = [low[0] - bmin[0], low[1] - bmin[1], slab.position[2] + drop - bmin[2]]
            out[part] = (pose, bmin + pose[:3, 3], bmax + pose[:3, 3])
        return out

    def box(slab: Slab) -> tuple[np.ndarray, np.ndarray]:
        half = np.asarray(slab.size[:2]) / 2
        return np.asarray(slab.position[:2]) - half, np.asarray(slab.position[:2]) + half

    lo, hi = box(table)
    found = slots(table, lo, np.array([1.0, 1.0]), 0, first_fit=False)
    if not isinstance(found, str):
        return found, table
    centre = (np.asarray(assembly.bounds[0][:2]) + np.asarray(assembly.bounds[1][:2])) / 2
    away = np.where(np.asarray(table.position[:2]) >= centre, 1.0, -1.0)  # the table's sides away from the assembly
    rows = int(table.size[1] > table.size[0])

    def packed_on(slab: Slab):
        s_lo, s_hi = box(slab)
        return slots(slab, np.where(away > 0, s_lo, s_hi), away, rows, first_fit=True)

    found = packed_on(table)
    if not isinstance(found, str) or reaches is None:
        if isinstance(found, str):
            size = turned[found][2] - turned[found][1]
            raise ConfigError(
                f"{where}: the parts do not fit the put-down table ({table.size[0]:g} x {table.size[1]:g} "
                f"{layout.units}); {found} ({size[0]:.0f} x {size[1]:.0f}) has no room left: enlarge [putdown] size")
        return found, table
    base = np.asarray(layout.arm.base[:2])
    grown = table
    for _ in range(_TABLE_GROWTH_STEPS):
        options = []
        for k in (0, 1):
            size = list(grown.size)
            position = list(grown.position)
            delta = max(_TABLE_GROWTH * table.size[k], gap)
            size[k] += delta
            position[k] += away[k] * delta / 2
            option = Slab(tuple(position), tuple(size))
            o_lo, o_hi = box(option)
            far = max(np.linalg.norm(np.array([x, y]) - base) for x in (o_lo[0], o_hi[0]) for y in (o_lo[1], o_hi[1]))
            options.append((far, k, option))
        grown = min(options, key=lambda o: o[:2])[2]
        found = packed_on(grown)
        if not isinstance(found, str):
            break
    else:
        raise ConfigError(f"{where}: the parts do not fit the put-down table even grown to {grown.size[0]:.0f} x "
                          f"{grown.size[1]:.0f} {layout.units}: enlarge [putdown] size or lower [putdown] gap")
    for part, (pose, s_lo, s_hi) in found.items():
        inside = np.all(s_lo[:2] >= lo - 1e-9) and np.all(s_hi[:2] <= hi + 1e-9)
        if not inside and not reaches(by_step[part], pose):
            centre_at = (s_lo + s_hi) / 2
            raise ConfigError(
                f"{where}: the parts do not fit the put-down table ({table.size[0]:g} x {table.size[1]:g} "
                f"{layout.units}), and on the table grown away from the assembly to hold them "
                f"({grown.size[0]:.0f} x {grown.size[1]:.0f}) the arm does not reach {part}'s place (at "
                f"{centre_at[0]:.0f}, {centre_at[1]:.0f}): move [putdown] position nearer the arm's base, or lower "
                f"[putdown] gap")
    return found, grown


def feeder_poses(assembly: Assembly, steps: Sequence[Step], layout: CellLayout, drop: float,
                 hands: Sequence[Hand] = (), reaches: SlotReach | None = None) -> dict[str, np.ndarray]:
    """Each step's feeder pose (4, 4): where its parts lie on the table, as a rigid motion from
    their assembled pose (:func:`put_down_layout`, which also gives the slots and the table).

    Raises
    ------
    ConfigError
        When the parts do not fit the table (:func:`put_down_layout`).
    """
    return {part: pose for part, (pose, _, _) in put_down_layout(assembly, steps, layout, drop, hands,
                                                                 reaches)[0].items()}
