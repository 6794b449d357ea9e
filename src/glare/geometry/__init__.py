"""The geometry kernel the stages share: sampling, rays, sweeps, frames and rest overlaps.

- :mod:`.frames`: an orthonormal frame around a direction; boxes and shadows in it.
- :mod:`.sampling`: surface samples, inset vertices and samples, chord error.
- :mod:`.rays`: embree scenes and the layered ray walk (first part a ray enters).
- :mod:`.sweep`: :class:`CollisionWorld`, swept collision with contact, interference and
  tessellation allowances.
- :mod:`.overlap`: overlap at rest, measured with exact booleans.

It knows nothing of relations or plans. The independent checker (:mod:`glare.verify`) does
not use this package, so one bug here cannot make planner and checker wrong together.
"""

from .overlap import DEEP_SHARE, RestOverlap, deep_overlaps, rest_overlaps
from .sweep import CollisionWorld, Sweep

__all__ = ["DEEP_SHARE", "RestOverlap", "deep_overlaps", "rest_overlaps", "CollisionWorld", "Sweep"]
