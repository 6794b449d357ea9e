"""Metrics of the paper's table 1: point accuracy, class accuracy, IoU; relation accuracy.

Numpy only. Relation accuracy (the share of true relations recovered, per type) uses
:func:`glare.relations.compare` and its origin and direction thresholds; see
:func:`glare.learning.predict.evaluate_relations`.

Examples
--------
>>> m = point_metrics([0, 0, 1, 2], [0, 1, 1, 2], n_classes=4)
>>> round(m["overall_acc"], 2), round(m["iou"][1], 2)
(0.75, 0.5)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


__all__ = ["confusion", "point_metrics", "grouped_point_metrics"]


def confusion(y_true, y_pred, n_classes: int = 4) -> np.ndarray:
    """(c, c) int64 confusion matrix, rows true class, columns predicted."""
    t = np.asarray(y_true, np.int64).reshape(-1)
    p = np.asarray(y_pred, np.int64).reshape(-1)
    return np.bincount(t * n_classes + p, minlength=n_classes * n_classes).reshape(n_classes, n_classes)


def _from_confusion(cm: np.ndarray) -> dict:
    tp = np.diag(cm).astype(float)
    support = cm.sum(axis=1).astype(float)
    predicted = cm.sum(axis=0).astype(float)
    present = support > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        class_acc = np.where(present, tp / support, np.nan)
        union = support + predicted - tp
        iou = np.where(union > 0, tp / union, np.nan)
    return {
        "overall_acc": float(tp.sum() / max(cm.sum(), 1)),
        "mean_class_acc": float(np.nanmean(class_acc)) if present.any() else float("nan"),
        "class_acc": class_acc.tolist(),
        "iou": iou.tolist(),
        # Mean over classes present in the truth, as PointNet++'s evaluation does.
        "miou": float(np.nanmean(np.where(present, iou, np.nan))) if present.any() else float("nan"),
        "points": int(cm.sum()),
        "confusion": cm.tolist(),
    }


def point_metrics(y_true, y_pred, n_classes: int = 4) -> dict:
    """Overall accuracy, mean class accuracy, IoU per class and mIoU.

    Parameters
    ----------
    y_true, y_pred : (...,) int
        Class per point, any shape (flattened).

    Returns
    -------
    dict
        ``overall_acc``, ``mean_class_acc``, ``class_acc`` (c,), ``iou`` (c,), ``miou``,
        ``points``, ``confusion`` (c, c). Fractions in [0, 1]; NaN for classes absent
        from both truth and prediction.
    """
    return _from_confusion(confusion(y_true, y_pred, n_classes))


def grouped_point_metrics(y_true, y_pred, groups, names: Sequence[str], n_classes: int = 4) -> dict:
    """:func:`point_metrics` over all samples and per group (e.g. tolerance class).

    Parameters
    ----------
    y_true, y_pred : (s, n) int
    groups : (s,) int
        Index into `names` per sample.
    names : sequence of str

    Returns
    -------
    dict
        ``{"all": metrics, name: metrics, ...}`` for every group with samples.
    """
    y_true, y_pred, groups = np.asarray(y_true), np.asarray(y_pred), np.asarray(groups)
    out = {"all": point_metrics(y_true, y_pred, n_classes)}
    for g, name in enumerate(names):
        rows = groups == g
        if rows.any():
            out[name] = point_metrics(y_true[rows], y_pred[rows], n_classes)
    return out
