"""From a plan to a robot program: reachability per step, motions in time, ``glare.task/1``.

:func:`build_task` takes a plan whose steps carry grasps (:mod:`glare.cell.grasps`), the
cell's layout (:mod:`glare.cell.layout`) and its robot file (tool times, tool changes, the
approach standoff), and gives a :class:`~glare.model.task.Task` the cell can run, written by
:mod:`glare.io.task_json`.

Reachability
------------
For each step, with the parts still in place at that point of the disassembly order, the arm
must reach, by inverse kinematics within the joint limits (:meth:`glare.cell.arm.Arm.ik`):

- the pre-grasp (the grasp moved back by the standoff along its approach) and the straight
  approach from there onto the grasp;
- every point of the removal: the hand rides with the part along the step's direction until
  the part and the hand are a standoff from every part in place, the fixture and the table
  for the rest of the way (:meth:`_Builder.until_clear`, exact distances, not the planner's distance,
  which clears the whole assembly's extent so that any order may run it); the transfer
  takes over there, and the insertion of an assembly task starts there. A removal that
  drives the part into the fixture or the table before it is clear is refused as such:
  no grasp or order changes it, a turn of the parts in place may (re-fixturing, below);
- the same approach onto the part's feeder pose on the put-down table.

Along these Cartesian paths IK is seeded with the previous point, so the joints move
continuously (a jump of more than ``max_joint_step_rad`` between points spaced ``path_step``
apart is a flip of the arm's configuration, and refused), and at every point the arm's links
must clear the parts in place, the fixture and the put-down table, and the hand the fixture
and the table (the hand against the parts is grasp planning's check). A step that fails with
its grasp is tried with the other grasps of ``grasps(step)`` (the grasp planner's feasible
grasps, up to ``_MAX_OTHER_GRASPS``, with fewer IK restarts each), those whose approach
points away from the arm's shoulder first; a step whose transfers fail with the grasp reach
chose tries a few more of them (``_TRANSFER_RETRIES``). A step no grasp works for is then
tried in another order, where the precedences allow it: after the step whose part got in
the arm's way, or after (or with before it) the later steps whose parts lie nearest, where
the grasp planner may find a grasp clear of fewer parts (:func:`_reordered`). When neither
works, it is ``unreachable`` with the first grasp's reason, the task and the plan are not
executable, and the rest of the task goes on without it.

Motions in time
---------------
Transfers between the assembly, the put-down table and home are planned with OMPL in joint
space (:func:`glare.cell.motion.plan_transfer`), the arm's links, the hand and the part it
carries clear of the parts in place, the fixture and the table. Every segment is timed by
TOPP-RA under the arm's limits (:func:`glare.cell.motion.time_path`); closing and opening the
hand take the cell file's ``grasp_s`` and ``release_s``; a twisted fastener's removal or
insertion lasts at least ``turns * twist.s_per_turn`` (the screwdriver's spindle turns it,
the arm follows its axis). Robot time is the sum of the segments plus the cell file's
``tool_change_s`` for each change of tool; the arm changes tools at home (its ready pose),
so a change adds a transfer home with the old hand and one out with the new; it starts
there with the robot file's ``initial_tool`` (a first step with another tool is a change).

The put-down table
------------------
Each step's parts get a feeder pose on the table (:mod:`glare.cell.putdown`). A step that
takes another grasp has its parts turned for that grasp in the same place, where they fit it
(a gap's width more at most); where the only grasps the arm reaches turn a part out of its
place, the table is laid out again for the grasps that work, and kept where fewer steps stay
unreachable. Parts already on the table are not obstacles for the arm (they lie apart by the
gap, beyond the pads' room).

The fixture
-----------
The plan's fixture part (``Plan.fixture``) stays clamped: its step has no motion and is
marked reachable, "held by the fixture". With the layout's ``fixture_footprint`` the fixture
stands under the points on the assembly's lowest plane of the parts that stay or are lifted
off it (a part that slides off along the plane would still touch it at its removal's end),
or under the whole bounds where there are none (:meth:`_Builder._stands_on`). A removal that
drives a part into it (or into the table) is refused as such: planned with the cell
(:func:`glare.run`), the planner takes such a direction only where no other part or
direction can go first.

Re-fixturing
------------
A step whose removal can only leave into the fixture or the table (a screw driven in from
underneath) is tried with the parts still in place turned as one rigid body (:class:`_Turns`):
an axis-aligned orientation in which its direction points up (or level), set back with its
lowest point on the fixture's top, centred on it. The orientation is one the parts in place
are stable in by the planner's rule (:mod:`glare.planning.stability`, from the part the
fixture clamps: a part that would fall out as they turn refuses it, with the reason), and
of those the one in which most remaining steps leave clear of the cell, the step itself
reached. The task gains a ``refixture`` step there (the arm goes home first, out of the way;
the turn takes the robot file's ``[fixture] refixture_s``), and every later step is checked,
planned and timed in the turned pose; a later step that leaves into the cell there may turn
them again. An assembly task runs the turns backwards: it starts in the last pose, inserts
the parts there and turns the parts back, ending as assembled. A feeder pose stays the motion
from a part's assembled pose to the table, so the table's layout does not change.
"""

from __future__ import annotations

import copy
import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigError, InputError
from ..model.assembly import Assembly
from ..model.hand import Grasp, Hand
from ..model.plan import Plan, PrimitiveType, Step
from ..model.task import Gripper, Segment, SegmentKind, StepKind, Task, TaskOrder, TaskStep
from ..optimization.cost import sequence_cost
from ..optimization.robot import Robot
from ..tolerances import mm_per_unit
from .arm import Arm, Obstacle, flange_pose
from .layout import CellLayout, Slab, footprint
from .motion import Trajectory, dwell, plan_transfer, time_path
from .putdown import downward_rotation, put_down_layout, slot_box

__all__ = ["TaskOptions", "GraspSource", "build_task"]

#: Solutions at a Cartesian path's start tried before the path is given up.
_PATH_STARTS = 4
#: Other feasible grasps tried for a step the arm cannot do with its own, at most (in the
#: order of :func:`_alternatives`; each that fails costs a few IK solves from random seeds).
_MAX_OTHER_GRASPS = 24
#: Other grasps tried for a step whose transfers fail with the one reach chose (each costs
#: up to two OMPL searches).
_TRANSFER_RETRIES = 4
#: Later steps, nearest first, that an unreachable step is tried after (and before), besides
#: the one whose part is in the arm's way (see :func:`_reorders`); each try checks the reach
#: of the steps between again.
_REORDER_NEIGHBOURS = 2
#: Orders checked at most while reordering (each a reach of the steps it moves).
_REORDER_TRIES = 24

#: A hook for the grasp planner: ``source(step, in_place)`` gives the grasps that hold the
#: step's parts with the hand clear of the parts `in_place` (names), best first; the task
#: tries them in turn when the step's own grasp is out of the arm's reach. None: each step's
#: own grasp only. A source with an ``in_turn(grasps)`` attribute (the grasp planner's
#: :meth:`glare.cell.grasps.Holder._in_turn`) splits grasps into the regular hands' and the
#: last-resort hands', tried after them; without one, every hand is regular. One with a
#: ``why(step, in_place)`` attribute says why a step it gives no grasp has none.
GraspSource = Callable[[Step, Sequence[str]], Sequence[Grasp]]

@dataclass(frozen=True, slots=True)
class TaskOptions:
    """How finely a task is checked and planned.

    Attributes
    ----------
    path_step_mm : float
        Spacing of the IK points along Cartesian paths (mm).
    max_joint_step_rad : float
        Largest joint change between two neighbouring IK points; more is a configuration flip.
    allowance_mm : float
        The hand's boxes shrink by this much in collision checks, so a pad resting on the
        table or the fixture is not a collision (mm).
    drop_mm : float
        Height above the table at which a part is let go (mm).
    clear_tol_mm : float
        How finely the end of a removal is found (:meth:`_Builder.until_clear`): it lies at
        most this much past the exact point (mm).
    transfer_checks : int
        Collision checks OMPL may spend per transfer search (a budget of work, not seconds,
        so a task does not depend on the machine's load; see
        :func:`glare.cell.motion.plan_transfer`).
    seed : int
        Seeds IK's random restarts and OMPL.
    """

    path_step_mm: float = 5.0
    max_joint_step_rad: float = 0.25
    allowance_mm: float = 0.5
    drop_mm: float = 1.0
    clear_tol_mm: float = 0.05
    transfer_checks: int = 20_000
    seed: int = 0


@dataclass(frozen=True)
class _Paths:
    """The Cartesian joint paths of one step with one grasp (disassembly direction)."""

    grasp: Grasp
    hand: Hand
    approach: np.ndarray   # (k, n): pre-grasp -> grasp
    removal: np.ndarray    # (k, n): grasp -> out, where the parts are clear (:meth:`_Builder.until_clear`)
    feeder: np.ndarray     # (k, n): feeder pre-grasp -> feeder grasp
    out_offset: np.ndarray  # (3,): the parts' offset at the end of `removal`
    flange_at_grasp: np.ndarray
    feeder_pose: np.ndarray  # (4, 4): the parts' motion from assembled to the table
    #: the pose of the parts in place the paths were planned in (None: as assembled, the root builder)
    builder: "_Builder | None" = None
    #: reached with a last-resort hand, though a regular hand's grasp the arm reaches at the
    #: assembly does not fit the slot laid out for the step's own: a table laid out for it
    #: spares the last resort (and its tool changes)
    unfitted: Grasp | None = None


@dataclass(frozen=True, slots=True)
class _Failure:
    """Why a step's paths failed, and the part in place that was in the way (or None)."""

    reason: str
    blocker: str | None = None
    #: a grasp the arm reaches at the assembly whose part, turned for it, does not fit the
    #: slot laid out for the step's own grasp: it may work once the table is laid out for it
    unfitted: Grasp | None = None
    #: the arm reached the path's start and lost it further on, where another solution at
    #: the start (another elbow or wrist configuration) may follow it through
    along: bool = False
    #: the cell itself is in the way (the removal drives the parts into the fixture or the
    #: table): no grasp and no order changes that, a refixture may
    cell: bool = False
    #: the pose of the parts in place the step was tried in (None: as assembled)
    builder: "_Builder | None" = None


def _twist_s(step: Step, robot: Robot) -> float:
    turns = 0.0
    for p in step.primitives:
        if p.type is PrimitiveType.TWIST:
            turns += p.turns if p.turns is not None else robot.default_turns
    return turns * robot.twist_s_per_turn


class _Builder:
    def __init__(self, plan: Plan, assembly: Assembly, layout: CellLayout, robot: Robot, options: TaskOptions):
        self.plan, self.assembly, self.robot, self.options = plan, assembly, robot, options
        mm = 1.0 / mm_per_unit(assembly.units)
        self.step_len = options.path_step_mm * mm
        self.allowance = options.allowance_mm * mm
        self.standoff = robot.approach_distance * mm_per_unit(robot.units) * mm
        self.layout = layout.placed(assembly.bounds, assembly.units, self._stands_on())
        self.arm = Arm(self.layout.arm, assembly.units)
        self.parts = {p.name: self.arm.obstacle_mesh(p.name, p.vertices, p.triangles) for p in assembly.parts}
        self.drop = options.drop_mm * mm
        # A removal ends as far from what is in place as a hand's pre-grasp starts: the robot
        # file's approach standoff. Less leaves OMPL a narrow passage (a plate lifted 5 mm off
        # a base as large tilts into it at 7 degrees), and the transfers fail.
        self.clear = self.standoff
        self.clear_tol = options.clear_tol_mm * mm
        self._sunk, self._slab_corners = {}, {}
        self.fixture = self._slab("fixture", self.layout.fixture)
        #: what the plan's warnings should say about the cell (a grown table)
        self.notes: list[str] = []
        written = self.layout.putdown
        # The table as the first layout needs it (grown where the parts do not fit it); a
        # later layout (for other grasps) keeps that table.
        slots, table = put_down_layout(assembly, [s for s in plan.steps if s.part != plan.fixture], self.layout,
                                       self.drop, plan.hands, self._reaches_slot)
        if table != written:
            self.layout = replace(self.layout, putdown=table)
            units = assembly.units or "units"
            self.notes.append(f"cell: the put-down table grows from {written.size[0]:g} x {written.size[1]:g} to "
                              f"{table.size[0]:.0f} x {table.size[1]:.0f} {units}, away from the assembly, to hold "
                              f"the {len(slots)} steps' parts")
        self.table = self._slab("put-down table", table)
        self._clearances: dict[tuple, float | _Failure] = {}
        # The parts in place stand at `work` (4, 4) from their assembled pose; a refixture
        # (:meth:`turned`) gives a builder of the same cell with another. Steps and grasps
        # come in the assembled frame and are turned here; the table's slots are the root's.
        self.work, self.root, self.original, self.why = np.eye(4), self, assembly, ""
        self._keep(slots)

    def _slab(self, name: str, slab: Slab):
        """The obstacle of `slab`, and its copy shrunk by the allowance and its corners for
        :meth:`until_clear`."""
        size = np.asarray(slab.size, dtype=np.float64)
        # Shrunk by the allowance, as for the hand: a part resting on the fixture slides along it.
        self._sunk[name] = self.arm.obstacle_box(name, slab.center, np.maximum(size - 2 * self.allowance, 0.0))
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
        self._slab_corners[name] = slab.center + signs * size / 2
        return self.arm.obstacle_box(name, slab.center, slab.size)

    def _reaches_slot(self, step: Step, feeder: np.ndarray) -> bool:
        """Whether the arm has joint solutions at the step's grasp turned onto the table by
        `feeder` (4, 4), and at its pre-grasp above it (IK alone: the put-down path's own check
        follows with the links); a step without a grasp or hand is not judged here (True)."""
        if step.grasp is None:
            return True
        try:
            hand = self.plan.hand(step.grasp.tool)
        except KeyError:
            return True
        tcp = feeder @ np.asarray(step.grasp.pose)
        pre = tcp.copy()
        pre[:3, 3] -= tcp[:3, 2] * self.standoff
        q = None
        for target in (pre, tcp):
            result = self.arm.ik(flange_pose(target, hand), [] if q is None else [q], n_random=8,
                                 seed=self.options.seed, measure=False)
            if not result.ok:
                return False
            q = result.q
        return True

    def turned(self, work: np.ndarray, in_place: Sequence[str], why: str) -> _Builder:
        """This cell with the parts `in_place` standing at `work` (4, 4, a rigid motion from their
        assembled pose, assembly units) on the fixture; `why` says what the turn is for.

        Shares the arm, the slabs and the table's layout; only the parts in place become
        obstacles (a part already gone is never in the way again)."""
        import coal

        out = copy.copy(self.root)
        out.work, out.why = np.asarray(work, dtype=np.float64), why
        out.assembly = self.original.transformed(out.work)
        # The root's meshes, placed by the turn: no new bounding-volume trees.
        placed = coal.Transform3s(out.work[:3, :3], out.work[:3, 3] * self.arm.scale)
        out.parts = {}
        for name in in_place:
            v = out.assembly.part(name).vertices * self.arm.scale
            out.parts[name] = Obstacle(name, self.root.parts[name].geometry, placed,
                                       np.array([v.min(axis=0), v.max(axis=0)]))
        out._clearances = {}
        return out

    def here(self, grasp: Grasp) -> Grasp:
        """`grasp` (assembled frame) where the parts stand in this builder's pose."""
        if self.work is self.root.work:
            return grasp
        r, t = self.work[:3, :3], self.work[:3, 3]
        return replace(grasp, contacts=grasp.contacts @ r.T + t, approach=r @ grasp.approach,
                       pose=self.work @ grasp.pose)

    def direction(self, step: Step) -> np.ndarray:
        """(3,) unit: the step's removal direction in this builder's pose."""
        d = self.work[:3, :3] @ np.asarray(step.direction, dtype=np.float64)
        return d / np.linalg.norm(d)

    def _stands_on(self) -> np.ndarray | None:
        """(2, 2) float or None: the xy box the fixture holds up (:func:`glare.cell.layout.footprint`):
        the points on the assembly's lowest plane (within the allowance) of the parts that
        stay or are lifted off it. A part that slides off along the plane leaves out of
        it: under its removal's end the fixture would still touch it. None: none of them."""
        lifted = [p for s in self.plan.steps for p in s.parts
                  if s.part == self.plan.fixture
                  or (s.distance + self.standoff) * float(np.asarray(s.direction)[2]) > self.allowance]
        lifted += [u.part for u in self.plan.unremoved]
        if not lifted:
            return None
        vertices = np.vstack([self.assembly.part(p).vertices for p in lifted])
        return footprint(vertices, float(self.assembly.bounds[0, 2]), self.allowance)

    def lay_out(self, steps: Sequence[Step]) -> None:
        """Feeder poses and slots on the table for `steps` and their grasps
        (:func:`put_down_layout`), on the table as it is (grown by the first layout, not again).

        Raises
        ------
        ConfigError
            When they do not fit the table.
        """
        self._keep(put_down_layout(self.assembly, steps, self.layout, self.drop, self.plan.hands)[0])

    def _keep(self, slots: dict) -> None:
        self.feeders = {p: pose for p, (pose, _, _) in slots.items()}
        self.slots = {p: (lo, hi) for p, (_, lo, hi) in slots.items()}

    def last_resort(self, grasp: Grasp) -> bool:
        """Whether `grasp`'s hand is a last resort (``last_resort`` in the robot file)."""
        try:
            return bool(getattr(self.plan.hand(grasp.tool), "last_resort", False))
        except KeyError:
            return False

    # ---- how far a removal goes ----

    def until_clear(self, step: Step, in_place: Sequence[str], grasp: Grasp | None = None,
                    hand: Hand | None = None) -> float | _Failure:
        """How far the step's parts (and `hand` closed on them with `grasp`) travel along its
        direction until they stay at least ``clear`` (the approach standoff) from every part
        of `in_place`, the
        fixture and the table for the rest of the way, assembly units; or why the removal
        cannot end clear of the cell.

        The planner's distance clears the whole assembly's extent (so that any order may run
        it); the arm need only carry the parts out of what is in place now, and from there the
        transfer (OMPL, every part in place an obstacle) takes over. The distance from the
        moved parts to an obstacle changes by at most the travel, so a distance ``g`` above
        ``clear`` at travel ``t`` keeps the parts clear over ``[t - (g - clear), t]``: walking
        back from a travel where every obstacle near their path lies behind them by ``clear``
        (past which it only grows), each exact distance query (coal) clears such a stretch,
        down to where they are closer; the result is at most ``clear_tol`` past the exact
        point. Obstacles whose shadow across the direction lies ``clear`` or more beside the
        parts' are never closer and need no query.

        The hand's boxes count shrunk by the allowance, as the transfer checks them: a pad
        that reaches below a thin plate is clear of what the plate rested on only when the
        transfer can start in any direction.

        A removal whose parts would enter the fixture or the table (each shrunk by the
        allowance, as a part resting on the fixture slides along its top) before they clear
        the parts in place is a :class:`_Failure` that names it: the planner chose the
        direction without the cell.
        """
        d = self.direction(step)
        grasp = None if grasp is None else self.here(grasp)
        others = tuple(sorted(p for p in in_place if p not in step.parts))
        held = None if grasp is None or hand is None else (hand.name, np.asarray(grasp.pose).tobytes(), grasp.width)
        key = (step.parts, tuple(np.round(d, 12)), others, held)
        if key not in self._clearances:
            pieces = [] if held is None else self.arm.hand_obstacles(hand, grasp.width, grasp.pose, self.allowance)
            self._clearances[key] = self._until_clear(step, d, others, pieces)
        return self._clearances[key]

    def _until_clear(self, step: Step, d: np.ndarray, others: tuple[str, ...], pieces) -> float | _Failure:
        from ..geometry.frames import frame

        axes = frame(d)
        signs = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])
        boxes = [np.where(signs, o.bounds[1], o.bounds[0]) / self.arm.scale for o in pieces]  # (8, 3) corners each
        vertices = np.vstack([self.assembly.part(p).vertices for p in step.parts] + boxes) @ axes.T
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        parts = [self.parts[p] for p in step.parts]
        moving = parts + list(pieces)

        def near(points: dict[str, np.ndarray]) -> tuple[list[str], float]:
            """The obstacles whose shadow comes within `clear` of the parts', and the travel
            past which all of them lie `clear` behind the parts."""
            names, farthest = [], -np.inf
            for name, pts in points.items():
                p = pts @ axes.T
                o_lo, o_hi = p.min(axis=0), p.max(axis=0)
                if np.linalg.norm(np.maximum(0.0, np.maximum(o_lo[:2] - hi[:2], lo[:2] - o_hi[:2]))) >= self.clear:
                    continue
                names.append(name)
                farthest = max(farthest, o_hi[2] - lo[2])
            return names, max(farthest + self.clear, 0.0) if names else 0.0

        moving_bounds = np.array([m.bounds for m in moving])  # (m, 2, 3), metres

        def gap(obstacles, t: float) -> float:
            # Exact pairs nearest first by their boxes' gap, a lower bound of theirs: once the
            # bound of the next pair reaches the least distance found, no pair left is nearer.
            # (Distances at or under 0 all mean "not clear", whichever is returned.)
            shifted = moving_bounds + d * t * self.arm.scale
            others = np.array([o.bounds for o in obstacles])  # (o, 2, 3)
            apart = np.maximum(0.0, np.maximum(others[None, :, 0] - shifted[:, None, 1],
                                               shifted[:, None, 0] - others[None, :, 1]))
            bound = np.linalg.norm(apart, axis=2) / self.arm.scale  # (m, o), assembly units
            best = np.inf
            for flat in np.argsort(bound, axis=None, kind="stable"):
                i, j = divmod(int(flat), len(obstacles))
                if bound[i, j] >= best:
                    break
                best = min(best, self.arm.distance(moving[i], d * t, obstacles[j]))
            return best

        def walk_back(obstacles, start: float) -> float:
            """The least travel from which the parts stay `clear` of `obstacles` up to `start`
            (where they are: every obstacle lies `clear` behind them)."""
            if not obstacles:
                return 0.0
            t, g = start, gap(obstacles, start)
            while t > 0.0:
                if g - self.clear >= self.clear_tol:
                    t = max(t - (g - self.clear), 0.0)  # clear all the way back to there
                    g = gap(obstacles, t)
                    continue
                back = max(t - self.clear_tol, 0.0)
                g_back = gap(obstacles, back)
                if g_back < self.clear:
                    return t
                t, g = back, g_back
            return 0.0

        def enters(end: float) -> tuple[str, float] | None:
            """The first slab (shrunk) the parts enter over travel ``[0, end]``, and where."""
            for name, slab in self._sunk.items():
                t = 0.0
                while True:
                    g = min(self.arm.distance(m, d * t, slab) for m in parts)
                    if g <= 0.0:
                        return name, t
                    if t >= end:
                        break
                    t = min(t + max(g, self.clear_tol), end)
            return None

        names, start = near({p: self.assembly.part(p).vertices for p in others})
        out_of_parts = walk_back([self.parts[p] for p in names], start)
        travel, hit = out_of_parts, enters(out_of_parts)
        if hit is None:
            slabs, slab_start = near(self._slab_corners)
            obstacles = [self.parts[p] for p in names] + [o for o in (self.fixture, self.table) if o.name in slabs]
            travel = walk_back(obstacles, max(start, slab_start))
            hit = enters(travel)
        if hit is None:
            return travel
        units = self.assembly.units or "units"
        slab, at = hit
        shown = np.round(d, 3) + 0.0
        why = f"removal: {step.part} goes into the {slab} after {at:.1f} {units} along ({shown[0]:g}, {shown[1]:g}, {shown[2]:g})"
        if at < out_of_parts:
            why += f", before it is {self.clear:g} {units} clear of the parts in place ({out_of_parts:.1f} {units} out)"
        return _Failure(why, cell=True)

    # ---- Cartesian paths ----

    def _line(self, start: np.ndarray, offset: np.ndarray) -> list[np.ndarray]:
        """TCP poses from `start` (4, 4) along `offset` (3,), spaced at most a path step."""
        count = max(1, int(np.ceil(np.linalg.norm(offset) / self.step_len)))
        poses = []
        for k in range(count + 1):
            pose = start.copy()
            pose[:3, 3] += offset * k / count
            poses.append(pose)
        return poses

    def _follow(self, legs, hand: Hand, seeds, measure: bool = True) -> list[np.ndarray] | _Failure:
        """Joint paths through consecutive legs of TCP poses, one continuous chain, or why not.

        Each leg is ``(tcps, link obstacles, hand obstacles, jaw width, what)``; a leg starts
        where the one before ended.
        """
        first = None
        # A path that an arm configuration cannot follow (a joint limit, a flip) may work from
        # another solution at its start: try a few, the given seeds first.
        for attempt in range(_PATH_STARTS):
            result = self._chain(legs, hand, seeds if attempt == 0 else (), self.options.seed + attempt, measure)
            if not isinstance(result, _Failure):
                return result
            first = first or result
            if result.blocker is not None or " out of reach " in result.reason:
                break  # a part in the way or a target out of reach: another start does not help
            if not measure and "no joint solution" in result.reason and not result.along:
                break  # an alternative grasp the arm does not reach at all: not worth more starts
        return first

    def _chain(self, legs, hand, seeds, seed, measure) -> list[np.ndarray] | _Failure:
        out, q = [], None
        for tcps, obstacles, hand_obstacles, width, what in legs:
            attached = self.arm.attached_hand(hand, width, self.allowance)
            path = [] if q is None else [q]
            for tcp in tcps[0 if q is None else 1:]:
                flange = flange_pose(tcp, hand)
                result = self.arm.ik(flange, seeds if q is None else [q], n_random=16 if q is None else 0, seed=seed,
                                     measure=measure)
                if q is not None and not result.ok:  # lost the path: try every seed, then judge the jump
                    result = self.arm.ik(flange, [q], seed=seed, measure=measure)
                if not result.ok:
                    return _Failure(f"{what}: {result.reason(self.assembly.units)}", along=q is not None)
                if q is not None and np.abs(result.q - q).max() > self.options.max_joint_step_rad:
                    travelled = np.linalg.norm(tcp[:3, 3] - tcps[0][:3, 3])
                    return _Failure(f"{what}: the arm would flip its configuration {travelled:.0f} "
                                    f"{self.assembly.units} along")
                q = result.q
                hits = self.arm.collisions(q, obstacles, skip_root=("fixture", "put-down table"))
                if not hits and hand_obstacles:
                    hits = self.arm.collisions(q, hand_obstacles, attached=attached,
                                               skip_root=("fixture", "put-down table"))
                    hits = [h for h in hits if h[0].startswith("hand ")]
                if hits:
                    blocker = hits[0][1] if hits[0][1] in self.parts else None
                    return _Failure(f"{what}: {hits[0][0]} hits {hits[0][1]}", blocker)
                path.append(q)
            out.append(np.array(path))
        return out

    def _feeder(self, step: Step, grasp: Grasp) -> np.ndarray | _Failure:
        """The step's feeder pose for `grasp` (from the assembled pose, both in the assembled
        frame): its slot's, or turned in the slot for another grasp."""
        planned = self.root.feeders[step.part]
        rotation = downward_rotation(grasp)
        if np.allclose(rotation, planned[:3, :3]) and grasp == step.grasp:
            return planned
        lo, hi = self.root.slots[step.part]
        try:
            hand = self.plan.hand(grasp.tool)
        except KeyError:
            hand = None
        t_lo, t_hi = slot_box(self.original, step, rotation, grasp, hand)
        if np.any((t_hi - t_lo)[:2] > (hi - lo)[:2] + self.layout.gap):
            return _Failure("put-down: turned for this grasp, the part does not fit its place on the table")
        pose = np.eye(4)
        pose[:3, :3] = rotation
        center = (t_lo + t_hi) / 2
        pose[:3, 3] = [(lo[0] + hi[0]) / 2 - center[0], (lo[1] + hi[1]) / 2 - center[1], lo[2] - t_lo[2]]
        return pose

    def paths(self, step: Step, grasp: Grasp, in_place: Sequence[str], q_seed: np.ndarray, *,
              measure: bool = True) -> _Paths | _Failure:
        """The step's Cartesian joint paths with `grasp`, or the reason it is unreachable
        (`measure`: with how far out of reach, see :meth:`glare.cell.arm.Arm.ik`)."""
        try:
            hand = self.plan.hand(grasp.tool)
        except KeyError as exc:
            return _Failure(f"grasp names no hand of the plan ({exc.args[0]})")
        others = [self.parts[p] for p in in_place if p not in step.parts]
        # The table too: the links reach over it at the assembly, and the transfers check it.
        links_at_assembly = others + [self.fixture, self.table]
        at = self.here(grasp)
        approach = np.asarray(at.approach)
        pose = np.asarray(at.pose)
        pre = pose.copy()
        pre[:3, 3] -= approach * self.standoff
        open_width = hand.open_width(grasp.width)
        travel = self.until_clear(step, in_place, grasp, hand)
        if isinstance(travel, _Failure):
            return travel
        out = self.direction(step) * travel
        legs = self._follow([
            (self._line(pre, approach * self.standoff), links_at_assembly, [self.fixture, self.table], open_width,
             "pre-grasp"),
            (self._line(pose, out), links_at_assembly, [self.fixture, self.table], grasp.width, "removal"),
        ], hand, [q_seed], measure)
        if isinstance(legs, _Failure):
            return self._from_below(legs, pre, hand)
        feeder = self._feeder(step, grasp)
        if isinstance(feeder, _Failure):
            return replace(feeder, unfitted=grasp)
        feeder_pose = feeder @ np.linalg.inv(self.work) @ pose
        down = feeder_pose[:3, 2]  # the approach, turned on the table
        feeder_pre = feeder_pose.copy()
        feeder_pre[:3, 3] -= down * self.standoff
        at_table = others + [self.fixture, self.table]
        feeder_path = self._follow([(self._line(feeder_pre, down * self.standoff), at_table,
                                     [self.fixture, self.table], grasp.width, "put-down")], hand, [legs[1][-1], q_seed],
                                   measure)
        if isinstance(feeder_path, _Failure):
            return feeder_path
        return _Paths(grasp, hand, legs[0], legs[1], feeder_path[0], out, flange_pose(pose, hand), feeder, builder=self)

    def _from_below(self, failure: _Failure, pre: np.ndarray, hand: Hand) -> _Failure:
        """`failure`, saying so where `hand` at the grasp's pre-grasp `pre` (4, 4) comes from
        below: its TCP under the top of the fixture the assembly stands on, or its flange under
        the floor the arm stands on (a screw driven in from underneath)."""
        units = self.assembly.units or "units"
        under_fixture = float(self.layout.fixture.position[2] - pre[2, 3])
        under_floor = float(self.layout.arm.base[2] - flange_pose(pre, hand)[2, 3])
        if under_fixture > self.allowance:
            why = f"its pre-grasp lies {under_fixture:.0f} {units} under the top of the fixture the assembly stands on"
        elif under_floor > self.allowance:
            why = f"its flange at the pre-grasp would be {under_floor:.0f} {units} under the floor the arm stands on"
        else:
            return failure
        return replace(failure, reason=f"{failure.reason} (taken from below: {why})")

    # ---- transfers ----

    def transfer(self, start, goal, in_place: Sequence[str], hand: Hand | None, width: float,
                 carried: tuple[Step, _Paths, np.ndarray] | None) -> np.ndarray | str:
        """A collision-free joint path, or why none was found."""
        obstacles = [self.parts[p] for p in in_place] + [self.fixture, self.table]
        attached = [] if hand is None else self.arm.attached_hand(hand, width, self.allowance)
        if carried is not None:
            step, paths, offset = carried
            obstacles = [o for o in obstacles if o.name not in step.parts]
            for name in step.parts:
                part = self.assembly.part(name)
                attached.append(self.arm.attached_mesh(name, part.vertices + offset, part.triangles,
                                                       _moved(paths.flange_at_grasp, offset)))

        def valid(q) -> bool:
            return not self.arm.collisions(q, obstacles, attached=attached, skip_root=("fixture", "put-down table"))

        for label, q in (("start", start), ("goal", goal)):
            hits = self.arm.collisions(q, obstacles, attached=attached, skip_root=("fixture", "put-down table"))
            if hits:
                return f"transfer {label}: {hits[0][0]} hits {hits[0][1]}"
        path = plan_transfer(start, goal, self.arm.lower, self.arm.upper, valid,
                             checks=self.options.transfer_checks, seed=self.options.seed)
        if path is None:
            return f"no collision-free transfer found in {self.options.transfer_checks:,} collision checks"
        return path


def _moved(pose: np.ndarray, offset: np.ndarray) -> np.ndarray:
    out = np.array(pose, dtype=np.float64)
    out[:3, 3] += offset
    return out


def _segment(kind: SegmentKind, trajectory: Trajectory, tool: str, gripper: Gripper, width: float) -> Segment:
    return Segment(kind, trajectory.t, trajectory.q, tool, gripper, width)


def _slowed(trajectory: Trajectory, seconds: float) -> Trajectory:
    """`trajectory` stretched to last at least `seconds` (speeds and accelerations only drop)."""
    if trajectory.duration >= seconds or trajectory.duration == 0:
        return trajectory
    k = seconds / trajectory.duration
    return Trajectory(trajectory.t * k, trajectory.q, trajectory.qd / k, trajectory.qdd / k ** 2)


def build_task(plan: Plan, assembly: Assembly, layout: CellLayout, robot: Robot, *,
               order: TaskOrder | str = TaskOrder.ASSEMBLY, grasps: GraspSource | None = None,
               options: TaskOptions = TaskOptions(), timings: dict | None = None,
               stability=None) -> tuple[Task, Plan]:
    """The robot program of `plan` in the cell, and the plan with the grasps it uses.

    Parameters
    ----------
    plan : Plan
        Steps with grasps (``Step.grasp``) and the hands they name (``Plan.hands``), in
        disassembly order.
    assembly : Assembly
    layout : CellLayout
        As read from the cell file (:func:`glare.cell.layout.load_layout`).
    robot : Robot
        The same file's tool times, tool-change time and approach standoff.
    order : TaskOrder
        ``assembly`` (default: the cell builds the assembly) or ``disassembly``.
    grasps : GraspSource or None
        Feasible grasps per step and state, best first, tried when a step's own grasp is
        unreachable (:data:`GraspSource`).
    options : TaskOptions
    timings : dict or None
        Filled with ``reach_s``, ``transfer_s`` and ``timing_s`` (wall seconds per stage).
    stability : StabilityChecker or None
        The planner's stability rule on `assembly` (:mod:`glare.planning.stability`), whose
        fastenings decide whether the parts in place stay together when a refixture turns
        them (:class:`_Turns`); None: only press fits fasten.

    Returns
    -------
    (Task, Plan)
        The task (with the optimiser's table estimate of its order beside the trajectories'
        time), and `plan` in the task's order (a step may be postponed, see the module),
        with each step's grasp replaced by the one the task uses and ``executable`` False
        when some step is unreachable (one warning per such step).

    Raises
    ------
    InputError
        If the plan leaves parts in place (a cell cannot run it), or its steps carry no grasps.
    MissingDependencyError
        Without the ``[robot]`` extra.
    """
    order = TaskOrder(order)
    if not plan.success:
        raise InputError(f"the plan of {plan.assembly_name} leaves {len(plan.unremoved)} parts in place; "
                         "a cell needs a complete plan")
    if plan.executable is None:
        raise InputError("the plan has no grasps, and a task needs one per step: plan with grasps (not --no-grasps)")
    timings = {} if timings is None else timings
    for key in ("reach_s", "transfer_s", "timing_s"):
        timings[key] = 0.0
    builder = _Builder(plan, assembly, layout, robot, options)
    turns = _Turns(builder, plan, stability, grasps)
    arm = builder.arm

    # Reachability, in disassembly order (the parts in place are those of this step and later).
    t0 = time.perf_counter()
    cache: dict = {}

    def reach(steps: Sequence[Step]) -> dict[str, _Paths | _Failure | str]:
        removed: set[str] = set()
        out: dict[str, _Paths | _Failure | str] = {}
        q_seed, current = arm.home, builder
        for pos, step in enumerate(steps):
            in_place = [p for p in assembly.names if p not in removed]
            key = (step.part, frozenset(removed), current.work.tobytes())
            if key not in cache:
                result = _reach_step(current, step, in_place, q_seed, grasps)
                cache[key] = replace(result, builder=current) if isinstance(result, _Failure) else result
            result = cache[key]
            if isinstance(result, _Failure) and result.cell:
                # Only the cell is in the way: the parts in place turned over, this step and the
                # later ones in the new pose (every part still in place turns with them).
                turn_key = ("turn", step.part, frozenset(removed), current.work.tobytes())
                if turn_key not in cache:
                    cache[turn_key] = turns.find(current, step, steps[pos:], in_place, q_seed)
                turn = cache[turn_key]
                if isinstance(turn, str):
                    result = replace(result, reason=f"{result.reason}; no refixture helps ({turn})")
                else:
                    current, result = turn
                    q_seed = arm.home  # the arm waits at home while the parts are turned
            out[step.part] = result
            if isinstance(out[step.part], _Paths):
                q_seed = out[step.part].approach[-1]
            if step.part != plan.fixture:  # the fixture's part stays clamped
                removed.update(step.parts)
        return out

    def last_resorts(result: dict) -> int:
        return sum(isinstance(r, _Paths) and builder.last_resort(r.grasp) for r in result.values())

    def settled(steps: Sequence[Step], baseline: int | None = None) -> dict[str, _Paths | _Failure | str]:
        """`reach` of `steps`; where a step is reached only with a grasp that turns its part
        out of its slot, or only with a last-resort hand where a regular hand's grasp does
        that, the table laid out again for those grasps (and the ones that work), kept where
        fewer steps than `baseline` fail (default: where fewer steps fail than with the layout
        as it is, or as many and fewer take a last-resort hand)."""
        chosen = reach(steps)
        score = (_count_unreachable(chosen), last_resorts(chosen))

        def better(result: dict) -> bool:
            if baseline is not None:
                return _count_unreachable(result) < baseline
            return (_count_unreachable(result), last_resorts(result)) < score

        unfitted = {p: r.unfitted for p, r in chosen.items() if isinstance(r, (_Failure, _Paths)) and r.unfitted is not None}
        if not unfitted:
            return chosen
        laid = [replace(s, grasp=unfitted.get(s.part, chosen[s.part].grasp if isinstance(chosen[s.part], _Paths)
                                               else s.grasp)) for s in steps if s.part != plan.fixture]
        kept = (builder.feeders, builder.slots, dict(cache))
        try:
            builder.lay_out(laid)
        except ConfigError:
            return chosen  # the grasps that work do not fit the table: keep the layout
        cache.clear()
        again = reach(steps)
        if better(again):
            return again
        builder.feeders, builder.slots = kept[0], kept[1]
        cache.clear()
        cache.update(kept[2])
        return chosen

    steps = list(plan.steps)
    chosen = settled(steps)
    steps, chosen = _reordered(plan, assembly, steps, chosen, settled, grasps is not None)
    timings["reach_s"] = time.perf_counter() - t0
    if [s.part for s in steps] != [s.part for s in plan.steps]:
        plan = plan.reordered([s.part for s in steps])

    sequence = list(plan.steps) if order is TaskOrder.DISASSEMBLY else list(reversed(plan.steps))
    # What is really in place as the task runs: a step the arm cannot do leaves its parts where
    # they were (on the table in an assembly, in place in a disassembly).
    if order is TaskOrder.ASSEMBLY:
        present = {p for s in plan.steps if s.part == plan.fixture for p in s.parts}
    else:
        present = set(assembly.names)

    def pose_of(step: Step) -> _Builder | None:
        result = chosen[step.part]
        return result.builder if isinstance(result, (_Paths, _Failure)) else None

    # A disassembly starts as assembled; an assembly starts in the pose of its first step that
    # has one (the last refixture's: the turns run backwards) and is turned back at the end.
    current = builder
    if order is TaskOrder.ASSEMBLY:
        current = next((b for b in map(pose_of, sequence) if b is not None), builder)
    # The arm starts at home with the robot file's initial tool (None: the first step's).
    task_steps, q_cur, tool_cur, changes, jaws = [], arm.home, robot.initial_tool, 0, None
    warnings = list(plan.warnings) + builder.notes

    def refixture(pose: _Builder) -> None:
        """Append the turn of the parts in place from `current`'s pose into `pose`'s: the arm
        goes home first, out of the way."""
        nonlocal current, q_cur, jaws
        now = [p for p in assembly.names if p in present]
        reason = "" if np.allclose(q_cur, arm.home) else _home(current, task_steps, q_cur, now,
                                                                plan.hand(tool_cur), jaws, timings)
        why = pose.why if order is TaskOrder.DISASSEMBLY else f"turned back, undoing: {current.why}"
        if reason:
            warnings.append(f"the arm does not go home before the parts are turned: {reason}")
            why = f"no way home before the turn ({reason})"
        clamped = plan.fixture if plan.fixture in now else now[0]
        task_steps.append(TaskStep(len(task_steps), clamped, tuple(now), not reason, why,
                                   kind=StepKind.REFIXTURE, motion=pose.work @ np.linalg.inv(current.work),
                                   seconds=robot.refixture_s))
        current, q_cur, jaws = pose, arm.home, None

    for step in sequence:
        pose = pose_of(step)
        if pose is not None and pose is not current:
            if np.array_equal(pose.work, current.work):
                current = pose  # the same pose: fewer parts left to stand in the arm's way
            else:
                refixture(pose)
        index = len(task_steps)
        paths = chosen[step.part]
        feeder = paths.feeder_pose if isinstance(paths, _Paths) else builder.feeders.get(step.part, np.eye(4))
        if isinstance(paths, str):  # held by the fixture
            task_steps.append(TaskStep(index, step.part, step.parts, True, paths, feeder))
            continue
        if isinstance(paths, _Failure):
            warnings.append(f"step {step.index} ({step.part}) unreachable: {paths.reason}")
            task_steps.append(TaskStep(index, step.part, step.parts, False, paths.reason, feeder))
            continue
        tool = paths.grasp.tool
        if tool_cur is not None and tool != tool_cur:
            # Tools are changed at home: back there with the one mounted, then out with the next.
            now = [p for p in assembly.names if p in present]
            at_home = np.allclose(q_cur, arm.home)
            reason = "" if at_home else _home(current, task_steps, q_cur, now, plan.hand(tool_cur), jaws, timings)
            if reason:
                warnings.append(f"step {step.index} ({step.part}) unreachable: no way home to change the tool "
                                f"({reason})")
                task_steps.append(TaskStep(index, step.part, step.parts, False, f"tool change: {reason}", feeder))
                continue
            changes += 1
            q_cur, jaws = arm.home, None
        tool_cur = tool
        in_place = [p for p in assembly.names if p in present and p not in step.parts]
        segments, reason = _step_segments(current, step, paths, order, q_cur, in_place, feeder, timings, jaws)
        if reason and grasps is not None:
            # No transfer with this grasp: the step's other grasps of the same tool that the
            # arm reaches, in the order reach tried them, each with its own transfers.
            t0 = time.perf_counter()
            others = [g for g in _alternatives(current, step, grasps, in_place + list(step.parts))
                      if g.tool == tool and g is not paths.grasp and g != paths.grasp][:_TRANSFER_RETRIES]
            timings["reach_s"] += time.perf_counter() - t0
            for grasp in others:
                t0 = time.perf_counter()
                other = current.paths(step, grasp, in_place + list(step.parts), q_cur, measure=False)
                timings["reach_s"] += time.perf_counter() - t0
                if not isinstance(other, _Paths):
                    continue
                tried, why = _step_segments(current, step, other, order, q_cur, in_place, other.feeder_pose,
                                            timings, jaws)
                if not why:
                    segments, reason, paths, feeder = tried, "", other, other.feeder_pose
                    chosen[step.part] = other
                    break
        if reason:
            warnings.append(f"step {step.index} ({step.part}) unreachable: {reason}")
            task_steps.append(TaskStep(index, step.part, step.parts, False, reason, feeder))
            continue
        task_steps.append(TaskStep(index, step.part, step.parts, True, "", feeder, paths.grasp.width, segments))
        q_cur, jaws = segments[-1].q[-1], segments[-1].width
        present = present | set(step.parts) if order is TaskOrder.ASSEMBLY else present - set(step.parts)
    # Back home at the end, clear of what is left in place; an assembly turned back as assembled.
    left = [p for p in assembly.names if p in present]
    if order is TaskOrder.ASSEMBLY and not np.array_equal(current.work, builder.work):
        refixture(builder)
    elif not np.allclose(q_cur, arm.home):
        reason = _home(current, task_steps, q_cur, left, plan.hand(tool_cur), jaws, timings)
        if reason:
            warnings.append(f"the arm does not go back home: {reason}")
    tool_change_s = changes * robot.tool_change_s
    robot_time = sum(s.duration for s in task_steps) + tool_change_s
    task = Task(arm=layout.arm.model, joint_names=arm.joint_names, base=_base(builder), order=order,
                steps=tuple(task_steps), robot_time_s=robot_time, tool_change_s=tool_change_s,
                assembly=assembly.name, units=assembly.units, hands=plan.hands)
    used = {step.part: chosen[step.part].grasp for step in plan.steps if isinstance(chosen[step.part], _Paths)}
    task = replace(task, table_estimate_s=sequence_cost(plan, None, assembly, robot=robot).total_s)
    steps = tuple(replace(s, grasp=used.get(s.part, s.grasp)) for s in plan.steps)
    return task, replace(plan, steps=steps, executable=bool(plan.executable) and task.executable,
                         warnings=tuple(warnings))


def _home(builder: _Builder, task_steps: list[TaskStep], q_cur, in_place, hand: Hand, jaws: float, timings) -> str:
    """Append a transfer from `q_cur` home (the jaws opened to `jaws`) to the last step that
    moved; why not, or ""."""
    moved = [k for k, s in enumerate(task_steps) if s.segments]
    if not moved:
        return ""
    t0 = time.perf_counter()
    path = builder.transfer(q_cur, builder.arm.home, in_place, hand, jaws, None)
    timings["transfer_s"] += time.perf_counter() - t0
    if isinstance(path, str):
        return path
    t0 = time.perf_counter()
    trajectory = time_path(path, builder.arm.max_velocity, builder.arm.max_acceleration)
    timings["timing_s"] += time.perf_counter() - t0
    last = task_steps[moved[-1]]
    task_steps[moved[-1]] = replace(last, segments=last.segments + (
        _segment(SegmentKind.TRANSFER, trajectory, hand.name, Gripper.OPEN, jaws),))
    return ""


def _reach_step(builder: _Builder, step: Step, in_place: list[str], q_seed, grasps) -> _Paths | _Failure | str:
    """The step's paths with the first of its grasps that works, or the first grasp's failure:
    the step's own grasp first, then every other feasible grasp, those facing away from the
    arm first (:func:`_facing`)."""
    if step.part == builder.plan.fixture:
        return "held by the fixture"
    travel = builder.until_clear(step, in_place)
    if isinstance(travel, _Failure):
        return travel
    candidates = _alternatives(builder, step, grasps, in_place)
    if not candidates:
        why = getattr(grasps, "why", None)
        reason = (why(step, in_place) if why is not None else "") or step.grasp_reason or "none planned"
        return _Failure(reason if reason.startswith("no grasp") else f"no grasp ({reason})")
    failures = []
    # Only the first grasp's failure is reported: the others skip measuring how far out of reach.
    for grasp in candidates[:1 + _MAX_OTHER_GRASPS]:
        result = builder.paths(step, grasp, in_place, q_seed, measure=not failures)
        if isinstance(result, _Paths):
            if builder.last_resort(grasp):
                regular = next((f.unfitted for f in failures
                                if f.unfitted is not None and not builder.last_resort(f.unfitted)), None)
                result = replace(result, unfitted=regular)
            return result
        failures.append(result)
    unfitted = next((f.unfitted for f in failures if f.unfitted is not None), None)
    return replace(failures[0], unfitted=unfitted)


def _alternatives(builder: _Builder, step: Step, grasps, in_place: Sequence[str]) -> list[Grasp]:
    """The grasps to try for `step`: the regular hands' before the last-resort hands' (as the
    grasp source splits them, :meth:`glare.cell.grasps.Holder._in_turn`), in each its own
    first, then every other of `grasps` (a :data:`GraspSource` or None), those facing away
    from the arm first (:func:`_facing`).

    The step's own grasp was chosen in the planner's order; in this state (after the
    optimiser or a reorder moved the step) a regular hand may hold the part where the
    planner needed a last-resort one, and then it goes first: it needs no tool changes."""
    own = [step.grasp] if step.grasp is not None else []
    others = []
    if grasps is not None:
        others = [g for g in grasps(step, in_place) if not any(g is c or g == c for c in own)]
    split = getattr(grasps, "in_turn", None)
    groups = split(own + others) if split is not None else (own + others, [])
    candidates = []
    for group in groups:
        mine = [g for g in group if any(g is c for c in own)]
        candidates += mine + sorted((g for g in group if not any(g is c for c in own)),
                                    key=lambda g: -_facing(builder.arm.shoulder, builder.here(g)))
    # A hand that meets the fixture or the table on its way in or at the grasp meets it in any
    # arm configuration (a pad under a wheel resting on the fixture): such grasps spend none of
    # the tries. Where every grasp does, they stay, and the first says why the step fails.
    clear = [g for g in candidates if _clear_of_slabs(builder, builder.here(g))]
    return clear or candidates


def _clear_of_slabs(builder: _Builder, grasp: Grasp) -> bool:
    """Whether the hand of `grasp` stays clear of the fixture and the put-down table (each
    shrunk by the allowance) with its jaws open along the approach from the pre-grasp, and
    closed at the grasp: exact box-against-box tests at a few poses of that line."""
    try:
        hand = builder.plan.hand(grasp.tool)
    except KeyError:
        return True
    pose = np.asarray(grasp.pose)
    approach = np.asarray(grasp.approach)
    slabs = []
    for slab in (builder.layout.fixture, builder.layout.putdown):
        half = np.maximum(np.asarray(slab.size, dtype=np.float64) / 2 - builder.allowance, 0.0)
        slabs.append((slab.center - half, slab.center + half))
    open_boxes, closed_boxes = hand.boxes(hand.open_width(grasp.width)), hand.boxes(grasp.width)
    for share, boxes in ((1.0, open_boxes), (0.5, open_boxes), (0.0, open_boxes), (0.0, closed_boxes)):
        at = pose.copy()
        at[:3, 3] -= approach * builder.standoff * share
        for box in boxes:
            corners = box.corners(at)
            if any(_boxes_overlap(corners, at[:3, :3], lo, hi) for lo, hi in slabs):
                return False
    return True


def _boxes_overlap(corners: np.ndarray, axes: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the box of `corners` (8, 3), its edges along the columns of `axes` (3, 3), and
    the axis-aligned box ``lo``-``hi`` (3,) overlap: no separating axis among the two boxes'
    face normals and the cross products of their edges."""
    slab = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    tests = [np.eye(3)[k] for k in range(3)] + [axes[:, k] for k in range(3)]
    tests += [np.cross(np.eye(3)[i], axes[:, j]) for i in range(3) for j in range(3)]
    for axis in tests:
        if float(axis @ axis) < 1e-18:
            continue
        a, b = corners @ axis, slab @ axis
        if a.max() < b.min() or b.max() < a.min():
            return False
    return True


def _facing(shoulder: np.ndarray, grasp: Grasp) -> float:
    """How well `grasp`'s approach points away from the arm's shoulder (cosine, -1 to 1): a hand
    that comes in along the line from the shoulder is the easiest for the arm to reach, one
    that points back at the arm or in from the far side the hardest, so such grasps are tried last."""
    out = np.asarray(grasp.pose)[:3, 3] - shoulder
    return float(np.asarray(grasp.approach) @ out / max(np.linalg.norm(out), 1e-12))


def _count_unreachable(result: dict) -> int:
    return sum(isinstance(r, _Failure) for r in result.values())


def _box_gap(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """Distance between two axis-aligned boxes ``(lo (3,), hi (3,))``; 0 where they touch."""
    return float(np.linalg.norm(np.maximum(0.0, np.maximum(a[0] - b[1], b[0] - a[1]))))


def _reorders(plan: Plan, steps: list[Step], pos: int, failure: _Failure, boxes: dict) -> list[list[Step]]:
    """Orders to try for the unreachable step at `pos`: it postponed until after a later step,
    or that step brought forward to just before it. The later step whose part got in the arm's
    way comes first; then the later steps nearest to it (their bounding boxes' gap), up to
    ``_REORDER_NEIGHBOURS``: a hand or a link that finds no way past the parts in place
    (no grasp clear of them, links or a pad on them) may find one once a neighbour is gone."""
    step = steps[pos]
    owner = {p: s.part for s in plan.steps for p in s.parts}
    later = [k for k in range(pos + 1, len(steps)) if steps[k].part != plan.fixture]
    first = [k for k in later if failure.blocker is not None and steps[k].part == owner.get(failure.blocker)]
    rest = sorted((k for k in later if k not in first), key=lambda k: _box_gap(boxes[step.part], boxes[steps[k].part]))
    out = []
    for k in first + rest[:_REORDER_NEIGHBOURS]:
        out.append(steps[:pos] + steps[pos + 1:k + 1] + [step] + steps[k + 1:])  # postponed after steps[k]
        out.append(steps[:pos] + [steps[k]] + steps[pos:k] + steps[k + 1:])      # steps[k] brought before it
    return out


def _reordered(plan: Plan, assembly: Assembly, steps: list[Step], chosen: dict, settled,
               other_grasps: bool) -> tuple[list[Step], dict]:
    """The order with the fewest unreachable steps that moving one step at a time finds
    (:func:`_reorders`), where the precedences allow it: a step the arm cannot do in one
    state is tried after a neighbour has gone, or with that neighbour gone first.

    Without `other_grasps` (a grasp source that offers grasps clear of the parts in place)
    only a step a part in place got in the way of is moved: a grasp out of the arm's reach
    stays so in any state. At most ``_REORDER_TRIES`` orders are checked, each by
    ``settled(order, baseline)`` (the reach of `order`, the table laid out again where that
    leaves fewer than `baseline` steps unreachable)."""
    from ..optimization.precedence import precedence_matrix, respects

    index = {s.part: i for i, s in enumerate(plan.steps)}
    before, _ = precedence_matrix(plan.steps, plan.interfering)
    boxes = {}
    for s in plan.steps:
        v = np.vstack([assembly.part(p).vertices for p in s.parts])
        boxes[s.part] = (v.min(axis=0), v.max(axis=0))
    tried: set[tuple[str, ...]] = {tuple(s.part for s in steps)}
    while _count_unreachable(chosen):
        better = None
        for pos, step in enumerate(steps):
            failure = chosen[step.part]
            if not isinstance(failure, _Failure) or failure.cell or (failure.blocker is None and not other_grasps):
                continue
            for candidate in _reorders(plan, steps, pos, failure, boxes):
                if len(tried) > _REORDER_TRIES:
                    return steps, chosen
                key = tuple(s.part for s in candidate)
                if key in tried or not respects([index[p] for p in key], before):
                    continue
                tried.add(key)
                result = settled(candidate, _count_unreachable(chosen))
                if _count_unreachable(result) < _count_unreachable(chosen):
                    better = (candidate, result)
                    break
            if better is not None:
                break
        if better is None:
            break
        steps, chosen = better
    return steps, chosen


def _rotations() -> tuple[np.ndarray, ...]:
    """The 24 proper rotations (3, 3) that take the axes onto the axes, identity first."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            r = np.zeros((3, 3))
            r[[0, 1, 2], list(perm)] = signs
            if np.linalg.det(r) > 0:
                out.append(r)
    return tuple(out)


#: The orientations a refixture may set the parts in place in (relative to their assembled pose).
_ORIENTATIONS = _rotations()
#: Turns, best first, on which a step that can only leave into the cell is tried in full (each
#: a reach of the step with every grasp it may take) before the refixture is given up.
_REFIXTURE_TRIES = 4


def _turn_name(rotation: np.ndarray) -> str:
    """``a half turn about (1, 0, 0)``: the axis and angle of an axis-aligned `rotation` (3, 3)."""
    angle = float(np.degrees(np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1.0, 1.0))))
    if angle < 1e-6:
        return "not at all"
    if angle > 179.999:
        w, v = np.linalg.eigh((rotation + rotation.T) / 2)
        axis = v[:, int(np.argmax(w))]
    else:
        axis = np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0],
                         rotation[1, 0] - rotation[0, 1]])
    axis = axis / np.linalg.norm(axis)
    if angle > 179.999 and axis[np.flatnonzero(np.abs(axis) > 1e-9)[0]] < 0:
        axis = -axis  # a half turn is the same either way round: name the axis along +
    shown = np.round(axis, 3) + 0.0
    name = {90: "a quarter turn", 180: "a half turn"}.get(int(round(angle)), f"{angle:.0f} deg")
    return f"{name} about ({shown[0]:g}, {shown[1]:g}, {shown[2]:g})"


class _Turns:
    """Refixtures: where a step's removal can only leave into the fixture or the table, the
    parts in place turned as one rigid body and set back on the fixture.

    Of the axis-aligned orientations that point the step's direction up (or, where the parts
    in place are stable in none of those, level: out sideways above the fixture's top), those
    the parts in place are stable in are ranked by how many of the
    remaining steps then leave clear of the cell (:meth:`_Builder.until_clear`), then by how
    straight up the step leaves, then by the smaller turn from the pose they stand in, then
    in :data:`_ORIENTATIONS`' order; the step is reached in full in the best few
    (``_REFIXTURE_TRIES``) and the first that works is taken. The parts are set back with their
    lowest point on the fixture's top, centred on its footprint.

    Stable: from the part the fixture clamps (``Plan.fixture``), every other step's parts in
    place must be held by those already held, by the planner's stability rule
    (:class:`glare.planning.stability.StabilityChecker`) under gravity along the turned
    pose's down (fastened, supported or captured); one that is not would fall out as the
    parts are turned, and that turn is refused. The checker comes from the pipeline (its
    screwed relations and press fits fasten); without one, only press fits do.
    """

    def __init__(self, root: _Builder, plan: Plan, stability, grasps) -> None:
        self.root, self.plan, self.stability, self.grasps = root, plan, stability, grasps
        self._checkers: dict = {}
        self._stable: dict = {}
        self._builders: dict = {}

    def _checker(self, up: np.ndarray):
        from ..model.relation import RelationalModel
        from ..planning.stability import StabilityChecker

        key = tuple(np.round(up, 9))
        if key not in self._checkers:
            base = self.stability
            if base is None:
                self._checkers[key] = StabilityChecker(self.root.original, RelationalModel(), up=up,
                                                       interfering=self.plan.interfering)
            else:
                # The pipeline's checker, along another up: its fastenings (screws, press fits) as pairs.
                pairs = sorted({tuple(sorted((a, b))) for a, bs in base.fasteners.items() for b in bs})
                self._checkers[key] = StabilityChecker(base.assembly, RelationalModel(), up=up, interfering=pairs,
                                                       tolerances=base.tolerances, interference=base.interference,
                                                       world=base.world, masses=base.mass)
        return self._checkers[key]

    def unstable(self, up: np.ndarray, in_place: Sequence[str]) -> str:
        """Why the parts `in_place` do not stay together with `up` (3,) (assembled frame) up, or ""."""
        key = (tuple(np.round(up, 9)), frozenset(in_place))
        if key in self._stable:
            return self._stable[key]
        fixture = self.plan.fixture
        if fixture is None or fixture not in in_place:
            why = "no part in place is clamped by the fixture"
        else:
            checker = self._checker(up)
            here = set(in_place)
            units = [tuple(p for p in s.parts if p in here) for s in self.plan.steps if any(p in here for p in s.parts)]
            held = {p for u in units if fixture in u for p in u}
            pending = [u for u in units if fixture not in u]
            grown = True
            while pending and grown:
                grown = False
                for unit in list(pending):
                    if checker.support(unit, held | set(unit), fixture).held:
                        held.update(unit)
                        pending.remove(unit)
                        grown = True
            shown = np.round(up, 3) + 0.0
            names = sorted(p for u in pending for p in u)
            more = f" and {len(names) - 3} more" if len(names) > 3 else ""
            why = (f"{', '.join(names[:3])}{more} would fall out (nothing holds "
                   f"{'it' if len(names) == 1 else 'them'} turned with its "
                   f"({shown[0]:g}, {shown[1]:g}, {shown[2]:g}) up)"
                   if pending else "")
        self._stable[key] = why
        return why

    def builder(self, rotation: np.ndarray, in_place: Sequence[str], why: str) -> _Builder:
        """The cell with the parts `in_place` turned by `rotation` (3, 3) from their assembled
        pose and set back on the fixture: lowest point on its top, centred on its footprint."""
        key = (rotation.tobytes(), frozenset(in_place), why)
        if key not in self._builders and np.allclose(rotation, np.eye(3)):
            # Back as assembled: the pose the cell was laid out for, the same obstacles.
            self._builders[key] = copy.copy(self.root)
            self._builders[key].why = why
        if key not in self._builders:
            vertices = np.vstack([self.root.original.part(p).vertices for p in in_place]) @ rotation.T
            lo, hi = vertices.min(axis=0), vertices.max(axis=0)
            top = np.asarray(self.root.layout.fixture.position, dtype=np.float64)
            work = np.eye(4)
            work[:3, :3] = rotation
            work[:3, 3] = [top[0] - (lo[0] + hi[0]) / 2, top[1] - (lo[1] + hi[1]) / 2, top[2] - lo[2]]
            self._builders[key] = self.root.turned(work, in_place, why)
        return self._builders[key]

    def find(self, current: _Builder, step: Step, rest: Sequence[Step], in_place: Sequence[str],
             q_seed) -> tuple[_Builder, _Paths] | str:
        """The turned cell in which `step` (the first of `rest`, the steps left in disassembly
        order) is reached, with its paths; or why no turn works."""
        d = np.asarray(step.direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        ranked, refused = [], []
        # Up first; level (out sideways, above the fixture's top) only where no upward turn is stable.
        ups = [float((r @ d)[2]) for r in _ORIENTATIONS]
        upward = [k for k, z in enumerate(ups) if z > 1e-9 and not self.unstable(_ORIENTATIONS[k].T @ [0.0, 0.0, 1.0],
                                                                                   in_place)]
        for k, rotation in enumerate(_ORIENTATIONS):
            up_along = ups[k]
            if up_along < -1e-9 or np.allclose(rotation, current.work[:3, :3]) or (upward and up_along <= 1e-9):
                continue
            why = self.unstable(rotation.T @ [0.0, 0.0, 1.0], in_place)
            if why:
                refused.append(why)
                continue
            leaves = "upwards" if up_along > 1 - 1e-9 else ("up" if up_along > 1e-9 else "sideways")
            turn = _turn_name(rotation @ current.work[:3, :3].T)  # from the pose they stand in
            turned = self.builder(rotation, in_place, f"turned {turn} so that {step.part} leaves {leaves}")
            feasible, now = 0, set(in_place)
            for later in rest:
                if later.part == self.plan.fixture:
                    continue
                travel = turned.until_clear(later, sorted(now))
                feasible += not (isinstance(travel, _Failure) and travel.cell)
                now -= set(later.parts)
            closeness = float(np.trace(current.work[:3, :3].T @ rotation))
            ranked.append(((-feasible, -up_along, -closeness, k), turned))
        if not ranked:
            return f"no turn keeps the parts in place together: {refused[0]}" if refused else "no turn points it up"
        ranked.sort(key=lambda item: item[0])
        first = None
        for _, turned in ranked[:_REFIXTURE_TRIES]:
            result = _reach_step(turned, step, in_place, q_seed, self.grasps)
            if isinstance(result, _Paths):
                return turned, result
            first = first or f"{turned.why}: {result if isinstance(result, str) else result.reason}"
        return first


def _base(builder: _Builder) -> np.ndarray:
    return builder.layout.arm.base_pose


def _step_segments(builder: _Builder, step: Step, paths: _Paths, order: TaskOrder, q_cur, in_place, feeder,
                   timings, jaws: float | None) -> tuple[tuple[Segment, ...], str]:
    """The timed segments of one step, or (), why not. `jaws`: the opening the hand comes with
    from the step before (None: from home, opened for this step); it opens to this step's
    opening at the end of the first transfer, where grasp planning checked the open hand."""
    arm, robot = builder.arm, builder.robot
    tool, hand, grasp = paths.grasp.tool, paths.hand, paths.grasp
    times = robot.tools.get(tool)
    grasp_s = times.grasp_s if times is not None else hand.grasp_s
    release_s = times.release_s if times is not None else hand.release_s
    open_width = hand.open_width(grasp.width)
    arriving = open_width if jaws is None else jaws
    twist_s = _twist_s(step, robot)
    removal_end = (step, paths, paths.out_offset)
    parts_in = list(in_place) + list(step.parts)
    if order is TaskOrder.DISASSEMBLY:
        plan = [
            ("transfer", q_cur, paths.approach[0], parts_in, arriving, None, Gripper.OPEN),
            (SegmentKind.APPROACH, paths.approach, Gripper.OPEN, False),
            (SegmentKind.GRASP, grasp_s, Gripper.CLOSED, False),
            (SegmentKind.REMOVE, paths.removal, Gripper.CLOSED, True),
            ("transfer", paths.removal[-1], paths.feeder[0], list(in_place), grasp.width, removal_end, Gripper.CLOSED),
            (SegmentKind.APPROACH, paths.feeder, Gripper.CLOSED, False),
            (SegmentKind.RELEASE, release_s, Gripper.OPEN, False),
            (SegmentKind.RETURN, paths.feeder[::-1], Gripper.OPEN, False),
        ]
    else:
        plan = [
            ("transfer", q_cur, paths.feeder[0], list(in_place), arriving, None, Gripper.OPEN),
            (SegmentKind.APPROACH, paths.feeder, Gripper.OPEN, False),
            (SegmentKind.GRASP, grasp_s, Gripper.CLOSED, False),
            (SegmentKind.REMOVE, paths.feeder[::-1], Gripper.CLOSED, False),
            ("transfer", paths.feeder[0], paths.removal[-1], list(in_place), grasp.width, removal_end, Gripper.CLOSED),
            (SegmentKind.INSERT, paths.removal[::-1], Gripper.CLOSED, True),
            (SegmentKind.RELEASE, release_s, Gripper.OPEN, False),
            (SegmentKind.RETURN, paths.approach[::-1], Gripper.OPEN, False),
        ]
    segments = []
    for item in plan:
        if item[0] == "transfer":
            _, start, goal, obstacles_in, width, carried, gripper = item
            t0 = time.perf_counter()
            path = builder.transfer(start, goal, obstacles_in, hand, width, carried)
            timings["transfer_s"] += time.perf_counter() - t0
            if isinstance(path, str):
                return (), path
            kind, twisted = SegmentKind.TRANSFER, False
        else:
            kind, path, gripper, twisted = item
            width = grasp.width if gripper is Gripper.CLOSED else open_width
            if isinstance(path, float):
                segments.append(_segment(kind, dwell(segments[-1].q[-1], path), tool, gripper, width))
                continue
        t0 = time.perf_counter()
        trajectory = time_path(path, arm.max_velocity, arm.max_acceleration)
        if twisted:
            trajectory = _slowed(trajectory, twist_s)
        timings["timing_s"] += time.perf_counter() - t0
        segments.append(_segment(kind, trajectory, tool, gripper, width))
    return tuple(segments), ""
