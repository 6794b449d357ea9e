"""The independent validator accepts right plans and rejects wrong ones."""

from dataclasses import replace

import numpy as np

from glare import examples
from glare.model import Plan, Step
from glare.planning import plan, validate


def _step(index, part, direction, distance=100.0):
    return Step(index=index, part=part, level=index, sdof="free", direction=direction, distance=distance)


def _plan(assembly, steps, success=True):
    return Plan(assembly.name, "", tuple(assembly.names), success, tuple(steps))


def test_accepts_a_right_hand_made_plan():
    stack = examples.load("stack")
    right = _plan(stack, [_step(0, "top", (0, 0, 1)), _step(1, "middle", (0, 0, 1)), _step(2, "bottom", (0, 0, 1))])
    report = validate(stack, right)
    assert report.valid and report.checked == 3


def test_rejects_a_part_pushed_into_its_neighbour():
    peg = examples.load("peg_in_hole")
    wrong = _plan(peg, [_step(0, "peg", (0, 0, -1)), _step(1, "block", (0, 0, 1))])
    report = validate(peg, wrong)
    assert not report.valid
    assert report.failures[0].index == 0 and report.failures[0].hit == ("block",)
    sideways = _plan(peg, [_step(0, "peg", (1, 0, 0)), _step(1, "block", (0, 0, 1))])
    assert validate(peg, sideways).failures[0].reason == "collision"


def test_rejects_the_middle_of_a_stack_lifted_through_the_top():
    stack = examples.load("stack")
    wrong = _plan(stack, [_step(0, "middle", (0, 0, 1)), _step(1, "top", (0, 0, 1)), _step(2, "bottom", (0, 0, 1))])
    failures = validate(stack, wrong).failures
    assert [(f.index, f.part, f.hit) for f in failures] == [(0, "middle", ("top",))]


def test_rejects_a_short_distance_and_a_false_success_claim():
    peg = examples.load("peg_in_hole")
    good = plan(peg, examples.truth("peg_in_hole"))
    short = replace(good, steps=(replace(good.steps[0], distance=5.0),) + good.steps[1:])
    assert [f.reason for f in validate(peg, short).failures] == ["distance"]
    claim = replace(good, steps=good.steps[:1])
    assert [f.reason for f in validate(peg, claim).failures] == ["success"]


def test_catches_a_diagonal_escape_through_linked_bars():
    links = examples.load("interlocked")
    d = np.array([0.186, -0.982, 0.037])
    wrong = _plan(links, [_step(0, "link_a", d / np.linalg.norm(d)), _step(1, "link_b", (0, 0, 1))])
    assert validate(links, wrong).failures[0].hit == ("link_b",)
