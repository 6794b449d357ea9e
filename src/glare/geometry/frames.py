"""Direction frames: an orthonormal basis around a direction, and boxes measured in it.

A sweep along ``d`` only meets what lies in its shadow (the projection across ``d``) and
ahead of it (further along ``d``), so every sweep first measures parts in the frame
``(u, v, d)``.

Examples
--------
>>> axes = frame(np.array([0.0, 0.0, 1.0]))
>>> np.allclose(axes @ axes.T, np.eye(3)), axes[2].tolist()
(True, [0.0, 0.0, 1.0])
"""

from __future__ import annotations

import numpy as np

__all__ = ["frame", "box_in_frame"]


#: Frames made, by their direction's shape and bytes: a planner's sweeps and ray tests ask for the
#: frames of the same few hundred directions tens of thousands of times.
_FRAMES: dict[tuple, np.ndarray] = {}


def frame(direction: np.ndarray) -> np.ndarray:
    """(3, 3) orthonormal rows ``u, v, d``: two axes across `direction` and `direction` itself
    (read-only: the frame of a direction is made once).

    Parameters
    ----------
    direction : (3,) float
        Unit vector.
    """
    d = np.asarray(direction, dtype=np.float64)
    key = (d.shape, d.tobytes())
    found = _FRAMES.get(key)
    if found is None:
        if len(_FRAMES) > 65536:
            _FRAMES.clear()
        helper = np.eye(3)[int(np.argmin(np.abs(d)))]
        u = np.cross(d, helper)
        u /= np.linalg.norm(u)
        found = _FRAMES[key] = np.array([u, np.cross(d, u), d])
        found.flags.writeable = False
    return found


def box_in_frame(points: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """(2, 3) min/max of `points` (n, 3) in the frame `axes` (rows u, v, d)."""
    projected = np.asarray(points) @ np.asarray(axes).T
    return np.array([projected.min(axis=0), projected.max(axis=0)])
