"""Break the planner's collision kernel; the checker, which shares none of it, must notice.

Each mutant patches ``glare.geometry.sweep.CollisionWorld.sweep``: one reports every sweep
free, the others judge a direction other than the one the planner then writes into the plan
(a sign slip, a 90° turn). Planning the built-in examples with a mutant gives plans that move
parts through others; ``glare.verify.validate`` must reject every one. The same examples
planned without a mutant must be accepted, so the checker does not just reject everything.
"""

import numpy as np
import pytest

import glare
from glare import examples
from glare.model import RelationalModel
from glare.geometry import sweep as collision
from glare.verify import validate

ORIGINAL = collision.CollisionWorld.sweep
TURN = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # 90° about x


def _free(self, part, direction, obstacles, *args, **kwargs):
    found = ORIGINAL(self, part, direction, obstacles, *args, **kwargs)
    return collision.Sweep(True, (), found.distance)


def _flipped(self, part, direction, obstacles, *args, **kwargs):
    return ORIGINAL(self, part, -np.asarray(direction, dtype=np.float64), obstacles, *args, **kwargs)


def _turned(self, part, direction, obstacles, *args, **kwargs):
    return ORIGINAL(self, part, TURN @ np.asarray(direction, dtype=np.float64), obstacles, *args, **kwargs)


def _relations(name: str, which: str):
    return examples.truth(name) if which == "truth" else RelationalModel()


MUTANTS = {
    # mutant: (sweep, relations, examples whose mutated plan moves a part through another)
    "every sweep free": (_free, "none", ["bolted_plate", "shaft_bearings", "pen", "angled_slot", "stack"]),
    "direction sign slip": (_flipped, "truth", ["bolted_plate", "shaft_bearings", "peg_in_hole", "pen", "angled_slot"]),
    "direction turned 90°": (_turned, "truth", ["bolted_plate", "shaft_bearings", "peg_in_hole", "beam"]),
}
CASES = [(mutant, name) for mutant, (_, _, names) in MUTANTS.items() for name in names]


@pytest.mark.parametrize("mutant, name", CASES, ids=[f"{m}-{n}" for m, n in CASES])
def test_a_plan_from_a_broken_collision_kernel_is_rejected(monkeypatch, mutant, name):
    sweep, which, _ = MUTANTS[mutant]
    monkeypatch.setattr(collision.CollisionWorld, "sweep", sweep)
    assembly = examples.load(name)
    result = glare.plan(assembly, _relations(name, which))
    assert result.steps, "the mutant planned nothing, so this case tests nothing"
    report = validate(assembly, result)
    assert not report.valid
    assert any(f.reason == "collision" for f in report.failures), report.failures


@pytest.mark.parametrize("which", ["truth", "none"])
@pytest.mark.parametrize("name", ["bolted_plate", "shaft_bearings", "peg_in_hole", "pen", "angled_slot", "stack",
                                  "beam"])
def test_the_same_examples_planned_without_a_mutant_are_accepted(name, which):
    assert collision.CollisionWorld.sweep is ORIGINAL
    assembly = examples.load(name)
    result = glare.plan(assembly, _relations(name, which))
    report = validate(assembly, result, strict=True)
    assert result.success and report.valid, report.failures[:3]
