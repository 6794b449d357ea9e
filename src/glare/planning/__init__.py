"""Disassembly planning: relative spaces, visibility, collision-checked removal, validation.

``plan(assembly, relations)`` returns a :class:`~glare.model.Plan`; ``validate(assembly, plan)``
replays it with an independent collision method and returns a :class:`ValidationReport`.
"""

from .planner import plan
from .validate import StepFailure, ValidationReport, validate

__all__ = ["plan", "validate", "ValidationReport", "StepFailure"]
