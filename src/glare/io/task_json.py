"""The ``glare.task/1`` file: a robot program, read and written with validation.

A task is what a cell runs: joint trajectories for a named arm, step by step, made by
``glare plan --cell CELL.toml --task TASK.json`` (:func:`glare.cell.task.build_task`) and
replayed by ``glare simulate``. Format::

    {"format": "glare.task/1",
     "assembly": "pen", "units": "mm",
     "arm": "panda",                       # example-robot-data model (glare.io.urdf)
     "joint_names": ["panda_joint1", ...],  # the order of every q row
     "base": [[...4...], ...],             # (4, 4) the arm's base frame in the assembly frame, units
     "order": "assembly",                  # or "disassembly": which way the steps run
     "robot_time_s": 123.4,                # every segment's duration + tool changes
     "tool_change_s": 6.0,                 # of that, the tool changes
     "table_estimate_s": 98.7,             # the optimiser's table model, same order (or null)
     "executable": true,                   # every step reachable
     "hands": [{"kind": "parallel", "name": "gripper", "stroke": [0, 80], ...}],
                                           # every field of glare.model.hand's class, units
     "steps": [
       {"index": 0, "part": "bolt_0", "parts": ["bolt_0"],
        "reachable": true, "reason": "",   # else why not: "out of reach by 312 mm"
        "feeder": [[...4...], ...],        # (4, 4) rigid motion from assembled pose to the table
        "width": 20.0,                     # jaw opening at the grasp (0: suction, screwdriver)
        "segments": [
          {"kind": "approach",             # approach|grasp|insert|remove|transfer|release|return
           "t": [0.0, 0.02, ...],          # s from the segment's start
           "q": [[...n joints, rad...], ...],
           "tool": "gripper",              # the hand on the flange (the cell file's tool name)
           "gripper": "open",              # "closed" while the hand holds the step's parts
           "width": 30.0}]},
       {"index": 7, "kind": "refixture",   # the parts in place turned as one body (no arm motion)
        "part": "body", "parts": ["body", "cover", ...],  # every part in place
        "reachable": true, "reason": "turned so that screw_1 leaves upwards",
        "motion": [[...4...], ...],        # (4, 4) rigid motion applied to `parts` where they stand
        "seconds": 20.0,                   # the cell file's [fixture] refixture_s
        "segments": []}]}

Steps run in ``order``: in an assembly task each part is picked at its feeder pose (its
assembled pose moved by ``feeder``: turned so the hand picks it from above), carried over
and inserted; in a disassembly task it is
removed and put down there. Times run from each segment's start; segments follow one another
without pause, and a segment starts where the one before ended.

A step's ``kind`` is ``"move"`` (the default: files without it read as before) or
``"refixture"``: where a part can only leave into the fixture, the parts in place are turned
as one rigid body and set back on it; ``motion`` is that turn applied to their pose then, a
proper rigid motion (an orthonormal rotation, determinant +1), ``seconds`` its time (counted in
``robot_time_s``), and the arm waits at home meanwhile (a refixture has no segments). Later
steps run on the parts in the turned pose: the motions compose in the task's order. In an
assembly task the parts in place at the start (the fixture's) stand where the task's
refixtures turn them back to their assembled pose, and each part is inserted where the later
refixtures bring it to its assembled pose; ``feeder`` stays the motion from the assembled
pose to the table.
"""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..errors import TaskFileError
from ..model.hand import HAND_CLASSES, Hand, ToolKind
from ..model.task import Gripper, Segment, SegmentKind, StepKind, Task, TaskOrder, TaskStep, is_rigid
from .atomic import atomic_write_text, read_json

__all__ = ["FORMAT", "task_to_dict", "task_from_dict", "read_task", "write_task"]

FORMAT = "glare.task/1"


def _rounded(a, nd: int) -> list:
    return np.round(np.asarray(a, dtype=np.float64), nd).tolist()


def task_to_dict(task: Task) -> dict:
    """The JSON document of `task` (joint angles to 1e-6 rad, times to 1e-4 s)."""
    return {
        "format": FORMAT, "assembly": task.assembly, "units": task.units, "arm": task.arm,
        "joint_names": list(task.joint_names), "base": _rounded(task.base, 9), "order": task.order.value,
        "robot_time_s": round(task.robot_time_s, 4), "tool_change_s": round(task.tool_change_s, 4),
        "table_estimate_s": None if task.table_estimate_s is None else round(task.table_estimate_s, 4),
        "executable": task.executable,
        "hands": [_hand_to_dict(h) for h in task.hands],
        "steps": [_step_to_dict(s) for s in task.steps],
    }


def _step_to_dict(s: TaskStep) -> dict:
    if s.refixture:
        return {"index": s.index, "kind": s.kind.value, "part": s.part, "parts": list(s.parts),
                "reachable": s.reachable, "reason": s.reason, "motion": _rounded(s.motion, 9),
                "seconds": round(s.seconds, 4), "segments": []}
    return {
        "index": s.index, "kind": s.kind.value, "part": s.part, "parts": list(s.parts), "reachable": s.reachable,
        "reason": s.reason, "feeder": _rounded(s.feeder, 6), "width": round(s.width, 6),
        "segments": [{"kind": g.kind.value, "t": _rounded(g.t, 4), "q": _rounded(g.q, 6),
                      "tool": g.tool, "gripper": g.gripper.value, "width": round(g.width, 6)}
                     for g in s.segments],
    }


_HANDS = HAND_CLASSES


def _hand_to_dict(hand: Hand) -> dict:
    out = {"kind": hand.kind.value}
    for f in fields(hand):
        value = getattr(hand, f.name)
        out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def _hand_from_dict(raw, where: str) -> Hand:
    try:
        cls = _HANDS[ToolKind(_field(raw, "kind", where))]
        names = {f.name for f in fields(cls)}
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items() if k in names})
    except (ValueError, TypeError) as exc:
        raise TaskFileError(f"task file: {where}: {exc}") from None


def _field(data: dict, key: str, where: str):
    if not isinstance(data, dict) or key not in data:
        raise TaskFileError(f"task file: {where} has no {key!r}")
    return data[key]


def _segment(raw: dict, n: int, where: str) -> Segment:
    try:
        kind = SegmentKind(_field(raw, "kind", where))
        gripper = Gripper(_field(raw, "gripper", where))
    except ValueError as exc:
        raise TaskFileError(f"task file: {where}: {exc}") from None
    t = np.asarray(_field(raw, "t", where), dtype=np.float64)
    q = np.asarray(_field(raw, "q", where), dtype=np.float64)
    if t.ndim != 1 or len(t) == 0 or q.shape != (len(t), n):
        raise TaskFileError(f"task file: {where}: t must be (m,) and q (m, {n}), got {t.shape} and {q.shape}")
    if not (np.isfinite(t).all() and np.isfinite(q).all()) or t[0] != 0 or np.any(np.diff(t) < 0):
        raise TaskFileError(f"task file: {where}: t must start at 0 and never decrease, all values finite")
    tool = _field(raw, "tool", where)
    return Segment(kind, t, q, str(tool), gripper, float(raw.get("width", 0.0)))


def _feeder(raw, where: str) -> np.ndarray:
    feeder = np.eye(4) if raw is None else np.asarray(raw, dtype=np.float64)
    if feeder.shape != (4, 4) or not np.isfinite(feeder).all():
        raise TaskFileError(f"task file: {where}.feeder must be a 4x4 matrix, got shape {feeder.shape}")
    return feeder


def _refixture(raw: dict, where: str) -> TaskStep:
    """A ``refixture`` step: every part it turns, a proper rigid motion, a time >= 0, no segments."""
    parts = _field(raw, "parts", where)
    if not isinstance(parts, list) or not parts or not all(isinstance(p, str) for p in parts):
        raise TaskFileError(f"task file: {where}: a refixture's parts must be a non-empty list of part names")
    motion, seconds = _field(raw, "motion", where), _field(raw, "seconds", where)
    try:
        motion, seconds = np.asarray(motion, dtype=np.float64), float(seconds)
    except (TypeError, ValueError):
        raise TaskFileError(f"task file: {where}: a refixture's motion must be a 4x4 matrix of numbers "
                            "and its seconds a number") from None
    if not is_rigid(motion):
        raise TaskFileError(f"task file: {where}.motion must be a rigid motion (4x4, an orthonormal rotation "
                            f"of determinant +1, last row 0 0 0 1), got {np.round(motion, 4).tolist()}")
    if not (np.isfinite(seconds) and seconds >= 0):
        raise TaskFileError(f"task file: {where}.seconds must be a number >= 0, got {seconds!r}")
    if raw.get("segments"):
        raise TaskFileError(f"task file: {where}: a refixture has no segments (the arm waits at home)")
    return TaskStep(int(_field(raw, "index", where)), str(raw.get("part") or parts[0]), tuple(parts),
                    bool(_field(raw, "reachable", where)), str(raw.get("reason", "")),
                    kind=StepKind.REFIXTURE, motion=motion, seconds=seconds)


def task_from_dict(data) -> Task:
    """The :class:`Task` of a parsed ``glare.task/1`` document.

    Raises
    ------
    TaskFileError
        For another format, a missing field, or arrays of the wrong shape.
    """
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise TaskFileError(f"task file: format is {found!r}; this version reads {FORMAT!r}")
    names = tuple(_field(data, "joint_names", "the task"))
    base = np.asarray(_field(data, "base", "the task"), dtype=np.float64)
    if base.shape != (4, 4):
        raise TaskFileError(f"task file: base must be a 4x4 matrix, got shape {base.shape}")
    try:
        order = TaskOrder(_field(data, "order", "the task"))
    except ValueError as exc:
        raise TaskFileError(f"task file: {exc}") from None
    steps = []
    for i, raw in enumerate(_field(data, "steps", "the task")):
        where = f"steps[{i}]"
        try:
            kind = StepKind(raw.get("kind", StepKind.MOVE.value) if isinstance(raw, dict) else StepKind.MOVE.value)
        except ValueError as exc:
            raise TaskFileError(f"task file: {where}: {exc}; a step is 'move' or 'refixture'") from None
        if kind is StepKind.REFIXTURE:
            steps.append(_refixture(raw, where))
            continue
        segments = tuple(_segment(g, len(names), f"{where}.segments[{k}]")
                         for k, g in enumerate(_field(raw, "segments", where)))
        steps.append(TaskStep(int(_field(raw, "index", where)), str(_field(raw, "part", where)),
                              tuple(raw.get("parts", ())), bool(_field(raw, "reachable", where)),
                              str(raw.get("reason", "")), _feeder(raw.get("feeder"), where),
                              float(raw.get("width", 0.0)), segments))
    estimate = data.get("table_estimate_s")
    return Task(arm=str(_field(data, "arm", "the task")), joint_names=names, base=base, order=order,
                steps=tuple(steps), robot_time_s=float(_field(data, "robot_time_s", "the task")),
                tool_change_s=float(data.get("tool_change_s", 0.0)),
                table_estimate_s=None if estimate is None else float(estimate),
                assembly=str(data.get("assembly", "")), units=str(data.get("units", "mm")),
                hands=tuple(_hand_from_dict(h, f"hands[{i}]") for i, h in enumerate(data.get("hands", ()))))


def read_task(path) -> Task:
    """Read a ``glare.task/1`` file.

    Raises
    ------
    TaskFileError
        If it is missing, not JSON, or malformed.
    """
    return task_from_dict(read_json(path, "task file", TaskFileError))


def write_task(task: Task, path) -> Path:
    """Write `task` as ``glare.task/1`` JSON (atomically)."""
    return atomic_write_text(path, json.dumps(task_to_dict(task), separators=(",", ":")) + "\n")
