"""The failure loop: where planning stopped, and re-planning on the edited relations.

A failed ``glare.plan`` says which parts were never removed, what blocked each tried
direction, and in which state (``sdof``) the part was left. The page shows that with the
relations of those parts, a person fixes them, and :func:`replan` runs the planner and its
validator on the edited relations (the paper's re-annotation, section 3.1).

What the page says first is :func:`headline`: one verdict that takes the validator's word
over the planner's (a plan that removes every part but that the validator refutes is not
valid), with one colour: red when the plan is incomplete or refuted, amber when it is
accepted but leaves pairs unjudged or parts overlapping at rest (listed "to look at"),
green only when it is complete, accepted and nothing is left to look at. A plan loaded from
a file is checked (:func:`check_plan`) before it is shown, so its headline is the
checker's word too. The tried directions of a stuck part are grouped by the parts that blocked them and
by the nearest axis (:func:`blocked_cones`): a planner tries dozens of directions, and a
person needs to see "everything around +z is blocked by the cover".
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..io.plan_json import plan_to_dict
from ..model.assembly import Assembly
from ..model.plan import Plan, SDof, direction_label
from ..model.relation import RelationalModel

__all__ = ["SDOF_WORDS", "blocked_cones", "check_plan", "failure_report", "hand_boxes", "headline", "replan"]

#: What each symbolic state (paper section 3.3, after Mosemann) means, in a CAD engineer's words.
SDOF_WORDS = {
    SDof.FIX: "cannot move in any direction",
    SDof.LIN: "slides along one axis",
    SDof.ROT: "screwed: twists out along its axis",
    SDof.FITS: "moves only within a plane or a cone of directions",
    SDof.AGPP: "lifts off a face (any direction away from it)",
    SDof.FREE: "free to move in any direction",
}

_AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
_AXIS_LABELS = ["+x", "-x", "+y", "-y", "+z", "-z"]
# Beyond this many, the headline says how many more: a broken file can overlap in hundreds of pairs.
_REASONS_KEPT = 50


def blocked_cones(unremoved) -> list[dict]:
    """The directions tried for one stuck part, grouped by blockers and nearest world axis.

    Parameters
    ----------
    unremoved : Unremoved

    Returns
    -------
    list of dict
        ``{"label", "axis", "count", "spread_deg", "blockers": [part...], "directions": (k, 3)}``
        per group, in axis order then by blockers. `label` is the axis itself (``"+z"``) when
        the group is that one direction, else ``"around +z"``; `spread_deg` is the largest
        angle between a direction of the group and its axis.

    Examples
    --------
    >>> from glare.model.plan import Unremoved
    >>> u = Unremoved("pin", "blocked", blocked_by={"+z": ["cap"], "(0.100, 0.000, 0.995)": ["cap"]},
    ...               tried=((0, 0, 1), (0.1, 0, 0.995)))
    >>> [(g["label"], g["count"], g["blockers"]) for g in blocked_cones(u)]
    [('around +z', 2, ['cap'])]
    """
    if not unremoved.tried:
        return []
    directions = np.asarray(unremoved.tried, dtype=np.float64)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    nearest = np.argmax(directions @ _AXES.T, axis=1)
    groups: dict[tuple[int, tuple[str, ...]], list[int]] = {}
    for i, d in enumerate(directions):
        blockers = tuple(sorted(set(unremoved.blocked_by.get(direction_label(unremoved.tried[i]), []))))
        groups.setdefault((int(nearest[i]), blockers), []).append(i)
    out = []
    for (axis, blockers), rows in sorted(groups.items()):
        members = directions[rows]
        cos = np.clip(members @ _AXES[axis], -1.0, 1.0)
        spread = float(np.degrees(np.arccos(cos.min())))
        exact = len(rows) == 1 and spread < 1e-6
        out.append({
            "label": _AXIS_LABELS[axis] if exact else f"around {_AXIS_LABELS[axis]}",
            "axis": _AXIS_LABELS[axis],
            "count": len(rows),
            "spread_deg": round(spread, 1),
            "blockers": list(blockers),
            "directions": np.round(members, 4).tolist(),
        })
    return out


def failure_report(plan: Plan, relation_ids: dict[str, list[str]] | None = None) -> dict:
    """What the page shows about a plan: removed parts in order, and for each part left the reasons.

    Parameters
    ----------
    plan : Plan
    relation_ids : dict of str to list of str, optional
        For each part, the ids of its relations in the session, listed as "relations involved".

    Returns
    -------
    dict
        ``{"success", "removed": [part...], "unremoved": [{"part", "reason", "sdof", "sdof_words",
        "blocked_by": {label: [part...]}, "tried": [{"label", "direction"}], "cones": [...]
        (:func:`blocked_cones`), "blockers": [part...], "relations": [id...]}], "interfering":
        [[a, b]...], "deep_overlaps": [{"parts", "share", "smaller", "message"}], "warnings":
        [str...], "plan": <glare.plan/3 dict>, "hands": [{"step", "tool", "boxes": [(8, 3)
        corners...]} | {"step", "reason"}]}``; ``hands`` draws each step's hand at its grasp
        (world frame, the assembled pose) or says why the step has none.
    """
    relation_ids = relation_ids or {}
    unremoved = []
    for u in plan.unremoved:
        blockers = sorted({p for parts in u.blocked_by.values() for p in parts})
        unremoved.append({
            "part": u.part,
            "reason": u.reason,
            "sdof": u.sdof.value,
            "sdof_words": SDOF_WORDS[u.sdof],
            "blocked_by": {k: sorted(v) for k, v in u.blocked_by.items()},
            "tried": [{"label": direction_label(d), "direction": list(d)} for d in u.tried],
            "cones": blocked_cones(u),
            "blockers": blockers,
            "relations": list(relation_ids.get(u.part, [])),
        })
    return {
        "success": plan.success,
        "removed": [name for s in plan.steps for name in s.parts],
        "unremoved": unremoved,
        "interfering": [list(p) for p in plan.interfering],
        "deep_overlaps": [{"parts": list(o.parts), "share": o.share, "smaller": o.smaller,
                           "message": o.message(plan.units)} for o in plan.deep_overlaps],
        "warnings": list(plan.warnings),
        "plan": plan_to_dict(plan),
        "hands": hand_boxes(plan),
    }


def hand_boxes(plan: Plan) -> list[dict]:
    """Each step's hand at its grasp as box corners, for the page to draw; or why it has none.

    >>> from glare.model import Grasp, ParallelGripper, Step
    >>> g = Grasp("gripper", "parallel", [[0, -5, 0], [0, 5, 0]], [0, 0, 1], 10.0, np.eye(4))
    >>> step = Step(0, "a", 0, "free", (0, 0, 1), 5.0, grasp=g)
    >>> out = hand_boxes(Plan("x", "", ("a",), True, (step,), hands=(ParallelGripper(),)))
    >>> out[0]["tool"], len(out[0]["boxes"]), np.asarray(out[0]["boxes"][0]).shape
    ('gripper', 5, (8, 3))
    """
    out = []
    for i, s in enumerate(plan.steps):
        if s.grasp is None:
            if s.grasp_reason:
                out.append({"step": i, "reason": s.grasp_reason})
            continue
        try:
            hand = plan.hand(s.grasp.tool)
        except KeyError:
            out.append({"step": i, "reason": f"the plan does not carry the hand {s.grasp.tool!r}"})
            continue
        boxes = [np.round(b.corners(s.grasp.pose), 6).tolist() for b in hand.boxes(s.grasp.width)]
        out.append({"step": i, "tool": s.grasp.tool, "boxes": boxes})
    return out


def _capped(items: list[dict]) -> list[dict]:
    if len(items) <= _REASONS_KEPT:
        return items
    more = len(items) - _REASONS_KEPT
    return items[:_REASONS_KEPT] + [{"text": f"… and {more} more (see the plan file)", "detail": None, "parts": None}]


def headline(plan: Plan | None, verdict: dict | None = None) -> dict:
    """The one verdict the page puts first, its colour, and why.

    Parameters
    ----------
    plan : Plan or None
    verdict : dict or None
        The validator's verdict on this same `plan` (:func:`check_plan` or :func:`replan`):
        ``{"valid", "reasons": [failure...], "unjudged": [pair...]}``.

    Returns
    -------
    dict
        ``{"status", "colour", "title", "reasons": [...], "look_at": [...]}``. `status` is
        ``"none"`` (no plan), ``"failed"`` (parts left), ``"invalid"`` (every part removed,
        the validator refutes it), ``"review"`` (removed and accepted, with something to
        look at), ``"valid"`` (removed, accepted, nothing to look at) or ``"unchecked"``
        (removed, not validated). `colour` is ``"red"`` for failed and invalid, ``"amber"``
        for review and unchecked, ``"green"`` for valid, ``"none"`` without a plan.
        `reasons` are why it is red (the stuck parts, the validator's failures);
        `look_at` the pairs the validator could not judge and those overlapping at rest.
        Each item has a line of `text`, a longer `detail` or None, and the `parts` it is
        about (to show them) or None. No line says "accepted" of a plan that is red.

    Examples
    --------
    >>> p = Plan("stack", "", ("top", "bottom"), True)
    >>> h = headline(p, {"valid": False, "reasons": ["step 0: top: collision (hits bottom)"]})
    >>> h["colour"], h["reasons"][0]["text"]
    ('red', 'step 0: top: collision (hits bottom)')
    >>> h["title"]
    'Plan NOT valid: the planner removed all 2 parts, but the validator found 1 problem'
    >>> headline(p, {"valid": True, "reasons": [], "unjudged": []})["colour"]
    'green'
    """
    if plan is None:
        return {"status": "none", "colour": "none", "title": "Planning", "reasons": [], "look_at": []}
    checked = verdict is not None
    problems = [{"text": r, "detail": None, "parts": None} for r in (verdict.get("reasons", []) if checked else [])]
    look_at = [{"text": f"not judged: {u}", "detail": "the validator could not judge this pair; look at it",
                "parts": None} for u in (verdict.get("unjudged", []) if checked else [])]
    look_at += [{"text": f"{o.parts[0]} and {o.parts[1]} overlap at rest ({100.0 * o.share:.0f} % of {o.smaller})",
                 "detail": o.message(plan.units), "parts": list(o.parts)} for o in plan.deep_overlaps]
    reasons = []
    n = len(plan.parts)
    if not plan.success:
        status = "failed"
        title = f"Planning failed: {len(plan.unremoved)} of {n} parts not removed"
        for u in plan.unremoved:
            blockers = sorted({p for parts in u.blocked_by.values() for p in parts})
            text = f"{u.part} {SDOF_WORDS[u.sdof]} and is blocked by {', '.join(blockers)}" if blockers else f"{u.part}: {u.reason}"
            reasons.append({"text": text, "detail": f"symbolic state {u.sdof.value}", "parts": [u.part, *blockers]})
        if checked and not verdict["valid"]:
            title += "; the validator also refutes the steps made"
            reasons += problems
    elif checked and not verdict["valid"]:
        status = "invalid"
        title = (f"Plan NOT valid: the planner removed all {n} parts, but the validator found "
                 f"{len(problems)} problem{'s' if len(problems) != 1 else ''}")
        reasons = problems
    elif not checked:
        status = "unchecked"
        title = f"Plan: all {n} parts removed, not validated yet"
    elif look_at:
        status = "review"
        title = (f"Plan accepted, {len(look_at)} to look at: all {n} parts removed and the validator found no "
                 "collision, but it could not judge everything")
        if not verdict.get("unjudged"):
            title = (f"Plan accepted, {len(look_at)} to look at: all {n} parts removed and the validator agrees, "
                     "with parts overlapping at rest")
    else:
        status = "valid"
        title = f"Plan valid: all {n} parts removed, and the validator agrees"
    colour = {"failed": "red", "invalid": "red", "review": "amber", "unchecked": "amber", "valid": "green"}[status]
    return {"status": status, "colour": colour, "title": title, "reasons": _capped(reasons),
            "look_at": _capped(look_at)}


def _verdict(report, seconds: float) -> dict:
    return {"valid": bool(report.valid), "reasons": [str(f) for f in report.failures],
            "unjudged": [str(u) for u in report.unjudged], "report": _jsonable(report), "seconds": seconds}


def check_plan(assembly: Assembly, plan: Plan) -> dict:
    """The validator's verdict on `plan` (:func:`glare.verify.validate` at its defaults, as
    :func:`glare.pipeline.run` checks a plan), in the shape :func:`headline` reads.

    Returns
    -------
    dict
        ``{"valid": bool, "reasons": [failure...], "unjudged": [pair...], "report": <the
        validator's report as data>, "seconds": float}``.
    """
    from ..verify import validate

    start = time.perf_counter()
    report = validate(assembly, plan)
    return _verdict(report, time.perf_counter() - start)


def _jsonable(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def replan(assembly: Assembly, relations: RelationalModel, *, strict: bool = False) -> tuple[Plan, dict]:
    """Plan `assembly` with `relations` (strictly by them with `strict`) and validate the
    result: :func:`glare.pipeline.run` on the assembly in memory.

    Returns
    -------
    plan : Plan
    verdict : dict
        As :func:`check_plan` gives, `seconds` for planning and validating.
    """
    from ..pipeline import RunOptions, run

    start = time.perf_counter()
    done = run(assembly, RunOptions(strict=strict), relations=relations)
    return done.plan, _verdict(done.validation, time.perf_counter() - start)
