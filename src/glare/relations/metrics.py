"""Precision and recall of predicted relations against true ones (paper, section 4.2).

A predicted relation matches a true one when the type and the unordered part pair agree
and both its origin and its direction lie within thresholds:

- congruent: the directions, seen from the same part, differ by at most
  `max_angle_deg`; the origin lies within `max_distance` of the true origin, or, when
  the true relation has a region polygon, within `max_distance` of that polygon's plane
  and of the polygon itself (so a contact found as one merged face or as several split
  faces still matches);
- concentric and screwed: the axes agree up to sign within `max_angle_deg`, and the
  predicted origin lies within `max_distance` of the true axis line.

Matching is one-to-one: each true relation takes at most one prediction, nearest first.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from ..errors import InputError
from ..model.relation import Relation, RelationalModel, RelationType
from .brep import plane_frame

__all__ = ["relation_error", "compare"]


def _relations(model, what: str) -> tuple[Relation, ...]:
    if isinstance(model, RelationalModel):
        return model.relations
    try:
        items = tuple(model)
    except TypeError:
        raise InputError(f"{what} must be a RelationalModel or a list of Relation, got {type(model).__name__}") from None
    if not all(isinstance(r, Relation) for r in items):
        raise InputError(f"{what} must hold only Relation objects")
    return items


def relation_error(predicted: Relation, truth: Relation) -> tuple[float, float] | None:
    """(distance, angle in degrees) between two relations, or None if type or pair differ.

    Distances are in model units, measured as described in the module docstring.
    """
    if predicted.type is not truth.type or set(predicted.parts) != set(truth.parts):
        return None
    direction = predicted.direction_for(truth.parts[0])
    cos = float(direction @ truth.direction)
    if truth.is_axial:
        cos = abs(cos)
        rel = predicted.origin - truth.origin
        distance = float(np.linalg.norm(rel - (rel @ truth.direction) * truth.direction))
    else:
        distance = float(np.linalg.norm(predicted.origin - truth.origin))
        polygon = truth.region.polygon if truth.region is not None else None
        if polygon is not None and len(polygon) >= 3:
            rel = predicted.origin - truth.origin
            off_plane = abs(float(rel @ truth.direction))
            frame = plane_frame(truth.direction)
            outline = shapely.Polygon((polygon - truth.origin) @ frame.T)
            in_plane = float(outline.distance(shapely.Point(rel @ frame.T))) if outline.is_valid else distance
            distance = min(distance, max(off_plane, in_plane))
    angle = math.degrees(math.acos(min(1.0, max(-1.0, cos))))
    return distance, angle


def _score(tp: int, n_pred: int, n_true: int) -> dict:
    return {
        "precision": tp / n_pred if n_pred else (1.0 if n_true == 0 else 0.0),
        "recall": tp / n_true if n_true else (1.0 if n_pred == 0 else 0.0),
        "tp": tp, "predicted": n_pred, "truth": n_true,
    }


def compare(predicted, truth, *, max_distance: float = 1.0, max_angle_deg: float = 5.0) -> dict:
    """Precision and recall of `predicted` relations against `truth`, per type and overall.

    Parameters
    ----------
    predicted, truth : RelationalModel or sequence of Relation
    max_distance : float
        Translational threshold (model units) on the origin.
    max_angle_deg : float
        Angular threshold on the direction (degrees; up to sign for axial relations).

    Returns
    -------
    dict
        ``{"congruent": {...}, "concentric": {...}, "screwed": {...}, "all": {...}}``,
        each with ``precision``, ``recall``, ``tp``, ``predicted``, ``truth``, plus
        ``"missed"`` and ``"extra"``: the unmatched true and predicted relations.
        With nothing to find and nothing found, precision and recall are 1; with
        nothing found but something to find, precision is 0 (and the reverse for recall).

    Raises
    ------
    InputError
        For non-positive thresholds or inputs that are not relations.

    Examples
    --------
    >>> r = Relation("congruent", ("a", "b"), (0, 0, 0), (0, 0, 1))
    >>> compare([r.swapped()], [r])["congruent"]["recall"]
    1.0
    """
    if not (max_distance > 0 and max_angle_deg > 0):
        raise InputError(f"thresholds must be positive, got max_distance={max_distance}, max_angle_deg={max_angle_deg}")
    pred, true = _relations(predicted, "predicted"), _relations(truth, "truth")
    candidates = []
    for i, p in enumerate(pred):
        for j, t in enumerate(true):
            err = relation_error(p, t)
            if err is not None and err[0] <= max_distance and err[1] <= max_angle_deg:
                candidates.append((err[0] / max_distance + err[1] / max_angle_deg, i, j))
    used_p, used_t = set(), set()
    for _, i, j in sorted(candidates):
        if i not in used_p and j not in used_t:
            used_p.add(i)
            used_t.add(j)
    out: dict = {}
    for kind in RelationType:
        tp = sum(1 for j in used_t if true[j].type is kind)
        out[kind.value] = _score(tp, sum(r.type is kind for r in pred), sum(r.type is kind for r in true))
    out["all"] = _score(len(used_t), len(pred), len(true))
    out["missed"] = [true[j] for j in range(len(true)) if j not in used_t]
    out["extra"] = [pred[i] for i in range(len(pred)) if i not in used_p]
    return out
