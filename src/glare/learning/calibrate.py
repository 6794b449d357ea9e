"""Per-type confidence thresholds for learned relations, chosen on a validation split.

Every learned relation carries the network's confidence: the mean probability of its
class over the points that made it (for axial relations, of either axial class). A
threshold per type drops the proposals below it. It is chosen on validation
assemblies, never on the test set, as the lowest confidence that still keeps the
precision of that type at the target: the most recall the target allows. When no
threshold reaches the target, the one with the best F1 score is taken. The thresholds
travel in the checkpoint (``RelationSegmenter.thresholds_``) and
:func:`~glare.learning.predict.extract_learned_relations` applies them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..model.relation import RelationType
from ..tolerances import TOLERANCES, Tolerances

__all__ = ["calibrate_thresholds", "choose_threshold"]


def choose_threshold(confidence: np.ndarray, correct: np.ndarray, n_true: int, target_precision: float) -> dict:
    """The threshold of one type from its scored proposals.

    Parameters
    ----------
    confidence : (k,) float
        Confidence of each proposal.
    correct : (k,) bool
        Whether the proposal matched a true relation.
    n_true : int
        True relations of the type (the recall's denominator).
    target_precision : float
        In (0, 1].

    Returns
    -------
    dict
        ``threshold`` (0.0 keeps everything), with the ``precision``, ``recall`` and
        ``kept`` count it gives on these proposals, and ``reached``: whether the target
        precision was met (else the threshold maximises F1).

    Examples
    --------
    >>> out = choose_threshold(np.array([0.9, 0.8, 0.3]), np.array([True, True, False]), 2, 0.9)
    >>> out["threshold"], out["recall"]
    (0.8, 1.0)
    """
    confidence = np.asarray(confidence, dtype=np.float64)
    correct = np.asarray(correct, dtype=bool)
    if confidence.shape != correct.shape or confidence.ndim != 1:
        raise InputError(f"confidence {confidence.shape} and correct {correct.shape} must be equal 1-D shapes")
    if not 0.0 < target_precision <= 1.0:
        raise InputError(f"target_precision must lie in (0, 1], got {target_precision}")
    order = np.argsort(-confidence, kind="stable")
    conf, hits = confidence[order], np.cumsum(correct[order])
    kept = np.arange(1, len(conf) + 1)
    # A threshold can only sit at a proposal's confidence, and ties go together.
    last_of_tie = np.r_[conf[1:] != conf[:-1], True] if len(conf) else np.zeros(0, bool)
    precision = hits / kept
    recall = hits / n_true if n_true else np.ones(len(conf))
    options = np.flatnonzero(last_of_tie)
    if not len(options):
        return {"threshold": 0.0, "precision": 1.0, "recall": 0.0 if n_true else 1.0, "kept": 0, "reached": True}
    good = options[precision[options] >= target_precision]
    reached = bool(len(good))
    if reached:
        pick = int(good[np.argmax(kept[good])])
    else:
        f1 = 2 * precision * recall / np.maximum(precision + recall, 1e-12)
        pick = int(options[np.argmax(f1[options])])
    threshold = 0.0 if pick == len(conf) - 1 else float(conf[pick])
    return {"threshold": threshold, "precision": float(precision[pick]), "recall": float(recall[pick]),
            "kept": int(kept[pick]), "reached": reached}


def calibrate_thresholds(segmenter, corpus, assemblies: Sequence[str], *, target_precision: float = 0.9,
                         max_distance: float = 1.0, max_angle_deg: float = 5.0,
                         tolerances: Tolerances = TOLERANCES,
                         progress: Callable[[int, int, str], None] | None = None) -> dict:
    """Thresholds per relation type from learned extraction on validation assemblies.

    Parameters
    ----------
    segmenter : RelationSegmenter
        Its own thresholds are ignored while calibrating.
    corpus : path
        Corpus folder; ``corpus/<name>`` holds each assembly and its ``relations.json``.
    assemblies : sequence of str
        Validation assemblies (a dataset's ``val`` split), never the test set.
    target_precision : float
        Precision each type must keep.
    max_distance, max_angle_deg : float
        Matching thresholds of :func:`glare.relations.compare`.

    Returns
    -------
    dict
        ``thresholds``: type -> float, ready for ``segmenter.thresholds_``; ``by_type``:
        the :func:`choose_threshold` record per type; ``assemblies``; ``target_precision``.
    """
    from ..relations.metrics import compare
    from .dataset import load_corpus_item
    from .predict import extract_learned_relations

    if not assemblies:
        raise InputError("calibration needs at least one validation assembly")
    scored: dict[RelationType, list[tuple[float, bool]]] = {t: [] for t in RelationType}
    n_true = dict.fromkeys(RelationType, 0)
    for done, name in enumerate(assemblies):
        if progress:
            progress(done, len(assemblies), name)
        assembly, truth = load_corpus_item(Path(corpus) / name)
        predicted = extract_learned_relations(assembly, segmenter=segmenter, tolerances=tolerances, thresholds={})
        result = compare(predicted, truth, max_distance=max_distance, max_angle_deg=max_angle_deg)
        extra = {id(r) for r in result["extra"]}
        for r in predicted.relations:
            scored[r.type].append((r.confidence, id(r) not in extra))
        for r in truth.relations:
            n_true[r.type] += 1
    if progress:
        progress(len(assemblies), len(assemblies), "")
    by_type = {}
    for kind, items in scored.items():
        conf = np.array([c for c, _ in items], dtype=np.float64)
        ok = np.array([k for _, k in items], dtype=bool)
        by_type[kind.value] = choose_threshold(conf, ok, n_true[kind], target_precision)
    return {"thresholds": {k: v["threshold"] for k, v in by_type.items()}, "by_type": by_type,
            "assemblies": list(assemblies), "target_precision": target_precision}
