"""The ``glare.plan/3`` file (format in DESIGN.md): read and write with validation.

Version 2 adds, per step, ``parts`` (every part the step moves: one, or a group that leaves
as one unit) and ``subplan`` (how a group comes apart once out); and, when the assembly
order was checked for gravity stability, per step ``support``, ``held_by`` and ``hold``, and
for the plan ``stability: {up, fixture, holds}`` (the indices of the steps needing a hold).
Version 3 adds grasps (issue 21): per step ``grasp: {tool, kind, contacts, approach, width,
pose, quality}`` (``tool`` the hand's name in the cell file; ``contacts`` the world points
where pads, cup or bit touch the part, two for a parallel grasp, one otherwise; ``approach``
the unit vector the hand comes in along; ``width`` the jaw opening in the plan's units;
``pose`` the tool frame as a 4x4 matrix, rows first) or ``null`` with a ``grasp_reason``; and
for the plan ``executable`` (every step has a grasp but the fixture's; ``null`` when grasps
were not planned) and ``hands``, the hands the grasps name, in the plan's units, each
``{kind, name, ...}`` with the fields of :mod:`glare.model.hand`, so a plan is checked alone.
``glare.plan/1`` (one part per step) and ``/2`` files are still read.
"""

from __future__ import annotations

import json
from dataclasses import asdict, fields

import numpy as np
from pathlib import Path

from ..errors import InputError, PlanFileError
from ..model.assembly import Assembly
from ..model.hand import HAND_CLASSES, Grasp, ToolKind
from ..model.overlap import RestOverlap
from ..model.plan import Cost, Plan, Primitive, Step, Timings, Unremoved
from .atomic import atomic_write_text, read_json

__all__ = ["FORMAT", "READABLE", "plan_to_dict", "plan_from_dict", "read_plan", "write_plan"]

FORMAT = "glare.plan/3"
#: Formats the reader accepts.
READABLE = ("glare.plan/1", "glare.plan/2", FORMAT)
_HANDS = HAND_CLASSES


def _r(x, nd=9):
    return None if x is None else round(float(x), nd)


def _primitive_to_dict(p: Primitive) -> dict:
    out: dict = {"type": p.type.value}
    if p.direction is not None:
        out["direction"] = [_r(x) for x in p.direction]
    if p.distance is not None:
        out["distance"] = _r(p.distance, 6)
    if p.axis is not None:
        out["axis"] = [_r(x) for x in p.axis]
    if p.turns is not None:
        out["turns"] = _r(p.turns, 4)
    if p.pitch is not None:
        out["pitch"] = _r(p.pitch, 4)
    return out


def _grasp_to_dict(g: Grasp | None) -> dict | None:
    if g is None:
        return None
    return {"tool": g.tool, "kind": g.kind.value, "contacts": [[_r(x, 6) for x in c] for c in g.contacts],
            "approach": [_r(x) for x in g.approach], "width": _r(g.width, 6),
            "pose": [[_r(x, 9) for x in row] for row in g.pose], "quality": _r(g.quality, 6)}


def _grasp_from_dict(data) -> Grasp | None:
    if data is None:
        return None
    pose = np.asarray(data["pose"], dtype=np.float64)
    if pose.shape != (4, 4) or not np.isfinite(pose).all():
        raise ValueError(f"grasp pose must be a 4x4 matrix of numbers, got shape {pose.shape}")
    return Grasp(tool=str(data["tool"]), kind=data.get("kind", ToolKind.PARALLEL), contacts=data["contacts"],
                 approach=data.get("approach", pose[:3, 2]), width=float(data.get("width", 0.0)), pose=pose,
                 quality=float(data.get("quality", 0.0)))


def _hand_to_dict(hand) -> dict:
    return {"kind": hand.kind.value, **{k: list(v) if isinstance(v, tuple) else v for k, v in asdict(hand).items()}}


def _hand_from_dict(data):
    cls = _HANDS[ToolKind(data["kind"])]
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in _known(cls, data).items()})


def plan_to_dict(plan: Plan) -> dict:
    return {
        "format": FORMAT,
        "units": plan.units,
        "assembly": {"name": plan.assembly_name, "source": plan.source, "parts": list(plan.parts)},
        "success": plan.success,
        "executable": plan.executable,
        "steps": [
            {
                "index": s.index, "part": s.part, "level": s.level, "sdof": s.sdof.value,
                "direction": [_r(x) for x in s.direction], "distance": _r(s.distance, 6),
                "tool": s.tool, "primitives": [_primitive_to_dict(p) for p in s.primitives],
                "blocked_by": s.blocked_by, "subgraph": s.subgraph, "after": list(s.after),
                "position": None if s.position is None else [_r(x, 6) for x in s.position],
                "parts": list(s.parts),
                **({"subplan": plan_to_dict(s.subplan)} if s.subplan is not None else {}),
                **({"support": s.support, "held_by": list(s.held_by), "hold": list(s.hold)} if s.support else {}),
                "grasp": _grasp_to_dict(s.grasp), "grasp_reason": s.grasp_reason,
            }
            for s in plan.steps
        ],
        "assembly_order": plan.assembly_order,
        "unremoved": [
            {"part": u.part, "reason": u.reason, "sdof": u.sdof.value, "blocked_by": u.blocked_by,
             "tried": [[_r(x) for x in d] for d in u.tried]}
            for u in plan.unremoved
        ],
        "interfering": [list(p) for p in plan.interfering],
        "deep_overlaps": [{"parts": list(o.parts), "volume": _r(o.volume, 6), "share": _r(o.share, 6),
                           "smaller": o.smaller} for o in plan.deep_overlaps],
        "warnings": list(plan.warnings),
        "cost": asdict(plan.cost),
        "timings": {k: _r(v, 6) for k, v in asdict(plan.timings).items()},
        "seed": plan.seed,
        "hands": [_hand_to_dict(h) for h in plan.hands],
        **({"stability": {"up": [_r(x) for x in plan.up], "fixture": plan.fixture,
                          "holds": [s.index for s in plan.holds]}} if plan.up is not None else {}),
    }


def _known(cls, data: dict) -> dict:
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in data.items() if k in names}


def plan_from_dict(data, assembly: Assembly | None = None) -> Plan:
    """Validate a parsed ``glare.plan/3`` (or ``/2``, ``/1``) document and build the :class:`Plan`.

    With `assembly`, every part the plan names must exist in it.
    """
    if not isinstance(data, dict) or data.get("format") not in READABLE:
        raise PlanFileError(f"not a glare plan document (its 'format' field must be one of {', '.join(READABLE)})")
    try:
        info = data["assembly"]
        steps = []
        for i, s in enumerate(data.get("steps", [])):
            try:
                steps.append(Step(
                    index=int(s.get("index", i)), part=str(s["part"]), level=int(s.get("level", 0)),
                    sdof=s.get("sdof", "fits"), direction=s["direction"], distance=float(s.get("distance", 0.0)),
                    tool=str(s.get("tool", "gripper")),
                    primitives=tuple(Primitive(**_known(Primitive, p)) for p in s.get("primitives", [])),
                    blocked_by={str(k): list(v) for k, v in s.get("blocked_by", {}).items()},
                    subgraph=int(s.get("subgraph", 0)),
                    after=tuple(str(p) for p in s.get("after", [])),
                    position=s.get("position"),
                    parts=tuple(str(p) for p in s.get("parts", [])),
                    subplan=plan_from_dict(s["subplan"], assembly) if s.get("subplan") is not None else None,
                    support=str(s.get("support", "")), held_by=tuple(str(p) for p in s.get("held_by", [])),
                    hold=tuple(str(p) for p in s.get("hold", [])),
                    grasp=_grasp_from_dict(s.get("grasp")), grasp_reason=str(s.get("grasp_reason", "")),
                ))
            except (KeyError, TypeError, ValueError) as exc:
                raise PlanFileError(f"step {i}: malformed ({exc})") from None
        unremoved = tuple(
            Unremoved(part=str(u["part"]), reason=str(u.get("reason", "blocked")), sdof=u.get("sdof", "fix"),
                      blocked_by={str(k): list(v) for k, v in u.get("blocked_by", {}).items()},
                      tried=tuple(tuple(d) for d in u.get("tried", [])))
            for u in data.get("unremoved", [])
        )
        plan = Plan(
            assembly_name=str(info.get("name", "")), source=str(info.get("source", "")),
            parts=tuple(info.get("parts", [p for s in steps for p in s.parts])), success=bool(data["success"]),
            steps=tuple(steps), unremoved=unremoved, units=str(data.get("units", "mm")),
            cost=Cost(**_known(Cost, data.get("cost", {}))), timings=Timings(**_known(Timings, data.get("timings", {}))),
            interfering=tuple(tuple(p) for p in data.get("interfering", [])), seed=int(data.get("seed", 0)),
            deep_overlaps=tuple(RestOverlap(tuple(o["parts"]), float(o["volume"]), float(o["share"]),
                                            str(o.get("smaller", o["parts"][0])))
                                for o in data.get("deep_overlaps", [])),
            warnings=tuple(str(w) for w in data.get("warnings", [])),
            up=data["stability"]["up"] if data.get("stability") else None,
            fixture=data["stability"].get("fixture") if data.get("stability") else None,
            executable=None if data.get("executable") is None else bool(data["executable"]),
            hands=tuple(_hand_from_dict(h) for h in data.get("hands", [])),
        )
    except PlanFileError:
        raise
    except (KeyError, TypeError, ValueError, InputError) as exc:
        raise PlanFileError(f"malformed plan: {exc}") from None
    for s in plan.steps:
        for primitive in s.primitives:
            if primitive.direction is not None and len(primitive.direction) != 3:
                raise PlanFileError(f"step {s.index}: primitive direction must have 3 components")
    if assembly is not None:
        known = set(assembly.names)
        for name in [p for s in plan.steps for p in s.parts] + [u.part for u in plan.unremoved]:
            if name not in known:
                raise PlanFileError(f"the plan names part {name!r}, which the assembly {assembly.name!r} does not have")
    seen = [p for s in plan.steps for p in s.parts]
    if len(seen) != len(set(seen)):
        raise PlanFileError("the plan removes some part twice")
    return plan


def read_plan(path, assembly: Assembly | None = None) -> Plan:
    data = read_json(path, "plan file", PlanFileError)
    try:
        return plan_from_dict(data, assembly)
    except PlanFileError as exc:
        raise PlanFileError(f"{path}: {exc}") from None


def write_plan(plan: Plan, path) -> Path:
    return atomic_write_text(path, json.dumps(plan_to_dict(plan), indent=1) + "\n")
