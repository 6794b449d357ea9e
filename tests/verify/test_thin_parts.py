"""Thin parts passing through each other are collisions, however small the overlap volume.

Regression: the interlocked example's two 4 mm chain links, link_a moved along
(0.094, -0.904, -0.417), overlap by up to 64 mm³ (exact booleans every 0.05 mm: a 4 mm cube
where the bars cross). That stayed below the volume allowance (0.15 mm times a link's
silhouette, 67 mm³), so the checker accepted a move that passes one link through the other.
"""

import numpy as np

from glare import examples
from glare.model import Plan, Primitive, Step
from glare.verify import validate


def _two_steps(assembly, direction):
    d = tuple(float(x) for x in np.asarray(direction) / np.linalg.norm(direction))
    up = (0.0, 0.0, 1.0)
    return Plan(assembly.name, "test", tuple(assembly.names), True, (
        Step(index=0, part="link_a", level=0, sdof="lin", direction=d, distance=120.0,
             primitives=(Primitive("pull", d, 120.0), Primitive("put"))),
        Step(index=1, part="link_b", level=1, sdof="free", direction=up, distance=1.0,
             primitives=(Primitive("move", up, 1.0), Primitive("put")))))


def test_a_link_passed_through_the_other_is_a_collision():
    assembly = examples.load("interlocked")
    report = validate(assembly, _two_steps(assembly, (0.094, -0.904, -0.417)))
    assert not report.valid
    failure = report.failures[0]
    assert failure.reason == "collision" and failure.hit == ("link_b",)
    assert "deep over its surface" in failure.detail
