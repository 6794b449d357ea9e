"""Robot programs: joint trajectories for a named arm, step by step.

Dataclasses only. :mod:`glare.cell.task` builds a :class:`Task` from a plan and a cell;
:mod:`glare.io.task_json` reads and writes it as ``glare.task/1`` (and documents the format);
:mod:`glare.verify.physics` replays it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from .assembly import readonly
from .hand import Hand

__all__ = ["SegmentKind", "Gripper", "TaskOrder", "StepKind", "Segment", "TaskStep", "Task", "is_rigid"]


class SegmentKind(enum.StrEnum):
    APPROACH = "approach"   # straight in along the grasp's approach (onto a part or down to the table)
    GRASP = "grasp"         # the hand closes; the arm stands still
    INSERT = "insert"       # along the reverse of the removal path, into the assembly
    REMOVE = "remove"       # along the removal path (or lifting a part off the table)
    TRANSFER = "transfer"   # a collision-free joint-space move
    RELEASE = "release"     # the hand opens; the arm stands still
    RETURN = "return"       # straight back out along the approach, hand open


class Gripper(enum.StrEnum):
    OPEN = "open"
    CLOSED = "closed"


class TaskOrder(enum.StrEnum):
    ASSEMBLY = "assembly"
    DISASSEMBLY = "disassembly"


class StepKind(enum.StrEnum):
    MOVE = "move"            # the arm moves one plan step's parts
    REFIXTURE = "refixture"  # the parts in place are turned as one body and set back on the fixture


def is_rigid(motion: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether `motion` (4, 4) is a proper rigid motion: an orthonormal rotation of
    determinant +1 (within `tol`), a finite translation and the row ``[0, 0, 0, 1]``."""
    m = np.asarray(motion, dtype=np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        return False
    r = m[:3, :3]
    return (np.allclose(r.T @ r, np.eye(3), atol=tol) and abs(np.linalg.det(r) - 1.0) < tol
            and np.allclose(m[3], [0.0, 0.0, 0.0, 1.0], atol=tol))


@dataclass(frozen=True, eq=False)
class Segment:
    """One timed motion of the arm.

    Attributes
    ----------
    kind : SegmentKind
    t : (m,) float
        Seconds from the segment's start, increasing from 0.
    q : (m, n) float
        Joint positions at `t`, rad, in the task's ``joint_names`` order.
    tool : str
        The hand on the flange.
    gripper : Gripper
        Whether the hand holds the step's part during the segment.
    """

    kind: SegmentKind
    t: np.ndarray
    q: np.ndarray
    tool: str
    gripper: Gripper
    width: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "width", float(self.width))
        object.__setattr__(self, "kind", SegmentKind(self.kind))
        object.__setattr__(self, "gripper", Gripper(self.gripper))
        object.__setattr__(self, "t", readonly(self.t, np.float64).reshape(-1))
        q = readonly(self.q, np.float64)
        object.__setattr__(self, "q", q.reshape(len(self.t), -1))

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


@dataclass(frozen=True, eq=False)
class TaskStep:
    """The motions that move one plan step's parts, or a turn of the parts in place.

    Attributes
    ----------
    index : int
        Position in the task's order, from 0.
    part : str
        The part the hand holds; `parts` are all the step moves (a group moves as one). For a
        refixture, the part the fixture clamps (or the first of `parts`).
    parts : tuple of str
        For a refixture: every part in place, turned as one body.
    reachable : bool
        False when the arm cannot do the step; `reason` says why and `segments` is empty.
    reason : str
        ``out of reach by 312 mm``, ``panda_link5 hits base`` ...; for a reachable step, a
        note or empty (``held by the fixture``: the fixture holds it, the arm does nothing).
    feeder : (4, 4) float
        The rigid motion from the step's parts' assembled pose to their place on the put-down
        table (translation in assembly units).
    width : float
        The jaws' opening at the grasp (0 for suction and screwdriver), assembly units; they
        open to the hand's ``open_width(width)`` when the gripper is open.
    segments : tuple of Segment
        Empty for a refixture (the arm waits at home meanwhile).
    kind : StepKind
        ``move``, or ``refixture``: `parts` are turned by `motion` and set back on the fixture
        (a person or a turnover station), in `seconds`.
    motion : (4, 4) float
        For a refixture, the rigid motion applied to `parts` where they stand (translation in
        assembly units); identity for a move.
    seconds : float
        For a refixture, how long the turn takes (the cell file's ``[fixture] refixture_s``).
    """

    index: int
    part: str
    parts: tuple[str, ...]
    reachable: bool
    reason: str = ""
    feeder: np.ndarray | None = None
    width: float = 0.0
    segments: tuple[Segment, ...] = ()
    kind: StepKind = StepKind.MOVE
    motion: np.ndarray | None = None
    seconds: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", tuple(self.parts) or (self.part,))
        feeder = np.eye(4) if self.feeder is None else self.feeder
        object.__setattr__(self, "feeder", readonly(feeder, np.float64).reshape(4, 4))
        object.__setattr__(self, "segments", tuple(self.segments))
        object.__setattr__(self, "kind", StepKind(self.kind))
        motion = np.eye(4) if self.motion is None else self.motion
        object.__setattr__(self, "motion", readonly(motion, np.float64).reshape(4, 4))
        object.__setattr__(self, "seconds", float(self.seconds))

    @property
    def refixture(self) -> bool:
        return self.kind is StepKind.REFIXTURE

    @property
    def duration(self) -> float:
        return sum(s.duration for s in self.segments) + self.seconds


@dataclass(frozen=True)
class Task:
    """A robot program for one assembly in one cell.

    Attributes
    ----------
    arm : str
        ``panda`` or ``ur5``.
    joint_names : tuple of str
    base : (4, 4) float
        The arm's base frame in the assembly frame, translation in `units`.
    order : TaskOrder
    steps : tuple of TaskStep
        In the task's order; refixtures among them.
    robot_time_s : float
        Sum of every step's duration (segments, refixtures) plus the tool changes.
    tool_change_s : float
        Of that, the tool changes (the cell file's time per change).
    table_estimate_s : float or None
        The optimiser's table model's estimate for the same order, for comparison.
    assembly : str
    units : str
    hands : tuple of Hand
        The hands the segments' ``tool`` names, in the assembly's units.
    """

    arm: str
    joint_names: tuple[str, ...]
    base: np.ndarray
    order: TaskOrder
    steps: tuple[TaskStep, ...]
    robot_time_s: float
    tool_change_s: float = 0.0
    table_estimate_s: float | None = None
    assembly: str = ""
    units: str = "mm"
    hands: tuple[Hand, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "hands", tuple(self.hands))
        object.__setattr__(self, "order", TaskOrder(self.order))
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "base", readonly(self.base, np.float64).reshape(4, 4))
        object.__setattr__(self, "steps", tuple(self.steps))

    @property
    def executable(self) -> bool:
        """Every step reachable."""
        return all(s.reachable for s in self.steps)

    @property
    def moves(self) -> list[TaskStep]:
        """The steps that move a plan step's parts (not the refixtures)."""
        return [s for s in self.steps if not s.refixture]

    @property
    def refixtures(self) -> list[TaskStep]:
        return [s for s in self.steps if s.refixture]

    @property
    def unreachable(self) -> list[TaskStep]:
        return [s for s in self.steps if not s.reachable]

    def hand(self, name: str) -> Hand:
        """The hand a segment's ``tool`` names."""
        for h in self.hands:
            if h.name == name:
                return h
        raise KeyError(f"task has no hand named {name!r}; it has {[h.name for h in self.hands]}")
