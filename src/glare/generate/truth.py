"""The true sequence as a file (``glare.truth/1``) and as a :class:`~glare.model.Plan`.

``truth.json``::

    {"format": "glare.truth/1", "units": "mm", "assembly": "bolted-0003",
     "family": "bolted", "seed": 123, "translational": true,
     "parts": ["bolt_0", ...], "threaded": ["bolt_0", "nut_0"],
     "rotation": [[...], [...], [...]],
     "sequence": [{"index": 0, "part": "nut_0", "direction": [x, y, z], "twist": true,
                   "distance": 14.2}, ...],
     "remaining": [], "validation": "valid"}

``sequence`` is one feasible disassembly order with unit directions in the world frame
(``twist``: unscrew about the direction first). ``translational`` is false for an
interlocked assembly; ``sequence`` then holds the removable prefix and ``remaining`` the
parts no translation separates. ``rotation`` maps the design frame to the world.
``validation`` is what :func:`glare.verify.validate` said of the sequence (``valid``,
``invalid``, ``error``, or ``skipped``: no planner installed, or more parts than
:data:`glare.generate.corpus.VALIDATE_MAX_PARTS`).

Families built to stand under gravity (``gravity``) add keys; each is written only when
it has content, so the files of the other families are unchanged::

     "up": [0, 0, 1],
     "sequence": [..., {"index": 4, "part": "bracket", ..., "parts": ["bracket", "plate", "rivet_0", ...]}],
     "groups": [["bracket", "plate", "rivet_0", "rivet_1"], ["link_1", "link_0", "link_2"]],
     "modules": [["cartridge", "bearing", "shaft"]],
     "stable_before": [["base", "frame"], ["post_0", "beam"], ...]

- ``up``: the world direction against gravity (the design is turned about it only).
- A step with ``parts`` moves all of them as one rigid unit, ``part`` (the one grasped)
  first; a step without it moves ``part`` alone. ``translational`` stays true when the
  sequence takes every part out this way: a group is never taken apart, so each group
  counts as one unit.
- ``groups``: parts no translation separates from each other (riveted, interlinked); each
  leaves in one step whose ``parts`` are the group.
- ``modules``: parts fastened into one subassembly (separable, but belonging together);
  the fasteners that join a module to the rest of the assembly are not in it.
- ``stable_before``: pairs ``[a, b]`` such that every gravity-stable assembly order places
  ``a`` before ``b``; the reversed ``sequence`` is one such order. Which pairs a family
  lists is in its module (:mod:`glare.generate.families.gravity`).
"""

from __future__ import annotations


import numpy as np

from ..errors import InputError
from ..io.atomic import read_json
from ..model.plan import Plan, Primitive, PrimitiveType, SDof, Step, Unremoved
from .builder import Generated

__all__ = ["TRUTH_FORMAT", "truth_to_dict", "read_truth", "truth_plan"]

TRUTH_FORMAT = "glare.truth/1"


def _vec(v) -> list[float]:
    return [round(float(x), 9) for x in np.asarray(v).reshape(-1)]


def _step_dict(i: int, s) -> dict:
    out = {"index": i, "part": s.part, "direction": _vec(s.direction), "twist": bool(s.twist),
           "distance": round(float(s.distance), 6)}
    if len(s.parts) > 1:
        out["parts"] = list(s.parts)
    return out


def truth_to_dict(gen: Generated) -> dict:
    """The ``truth.json`` content of `gen` (format in the module docstring)."""
    out = {
        "format": TRUTH_FORMAT,
        "units": "mm",
        "assembly": gen.name,
        "family": gen.family,
        "seed": gen.seed,
        "translational": gen.translational,
        "parts": gen.names,
        "threaded": sorted(gen.relations.threaded),
        "rotation": [_vec(row) for row in gen.rotation],
        "sequence": [_step_dict(i, s) for i, s in enumerate(gen.sequence)],
        "remaining": list(gen.remaining),
        "validation": gen.validation,
    }
    # gravity keys, only where there is something to say: other families' files stay as they were
    if gen.up is not None:
        out["up"] = _vec(gen.up)
    for key in ("groups", "modules", "stable_before"):
        if getattr(gen, key):
            out[key] = [list(item) for item in getattr(gen, key)]
    return out


def read_truth(path) -> dict:
    """Read a ``truth.json`` and check its format tag."""
    data = read_json(path, "truth file", InputError)
    if not isinstance(data, dict) or data.get("format") != TRUTH_FORMAT:
        raise InputError(f"{path}: 'format' must be {TRUTH_FORMAT!r}")
    return data


def truth_plan(gen: Generated) -> Plan:
    """The true sequence as a plan (twist then pull for screwed parts, pull then put otherwise).

    A group step becomes one :class:`~glare.model.Step` with ``parts`` (grasped part first,
    no subplan: the group stays one unit); its grasp point is the grasped part's centroid.
    """
    steps = []
    for i, s in enumerate(gen.sequence):
        direction = tuple(float(x) for x in s.direction)
        prims = [Primitive(PrimitiveType.PULL, direction=direction, distance=s.distance), Primitive(PrimitiveType.PUT)]
        if s.twist:
            prims.insert(0, Primitive(PrimitiveType.TWIST, axis=direction, turns=5.0))
        centroid = gen.meshes[s.part][0].mean(axis=0)
        steps.append(Step(index=i, part=s.part, level=i, sdof=SDof.ROT if s.twist else SDof.FITS,
                          direction=direction, distance=s.distance,
                          tool="screwdriver" if s.twist else "gripper", primitives=tuple(prims),
                          position=tuple(float(x) for x in centroid), parts=s.parts))
    unremoved = tuple(Unremoved(part=p, reason="interlocked") for p in gen.remaining)
    return Plan(assembly_name=gen.name, source=f"generated:{gen.family}:{gen.seed}", parts=tuple(gen.names),
                success=gen.translational, steps=tuple(steps), unremoved=unremoved)
