"""Shared builders for the optimizer tests: tiny plans with hand-placed parts."""

from __future__ import annotations

import pytest

from glare.model import Plan, Primitive, Step


def make_plan(spec, units: str = "mm") -> Plan:
    """A plan from ``[(part, x, tool, after), ...]``: parts on the x axis, removed along +z."""
    steps = []
    for i, (part, x, tool, after) in enumerate(spec):
        primitives = (Primitive("pull", direction=(0, 0, 1), distance=10.0), Primitive("put"))
        if tool == "screwdriver":
            primitives = (Primitive("twist", axis=(0, 0, 1), turns=2.0),) + primitives
        steps.append(Step(i, part, 0, "fits", (0, 0, 1), 10.0, tool=tool, primitives=primitives,
                          after=tuple(after), position=(float(x), 0.0, 0.0)))
    return Plan("test", "", tuple(s.part for s in steps), True, steps=tuple(steps), units=units)


@pytest.fixture
def plan_factory():
    return make_plan
