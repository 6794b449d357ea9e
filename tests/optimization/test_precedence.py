import logging

import numpy as np

from glare.model import Step
from glare.optimization import precedence_matrix, respects
from glare.optimization.precedence import AFTER, LEVELS, transitive_closure


def _step(i, part, level=0, subgraph=0, after=()):
    return Step(i, part, level, "fits", (0, 0, 1), 1.0, subgraph=subgraph, after=after)


def test_after_records_give_precedences_and_ignore_unremoved_parts():
    steps = [_step(0, "a"), _step(1, "b", after=("a", "base")), _step(2, "c", after=("b",))]
    before, rule = precedence_matrix(steps)
    assert rule == AFTER
    # closed: a before c through b
    assert before.astype(int).tolist() == [[0, 1, 1], [0, 0, 1], [0, 0, 0]]


def test_after_contradicting_the_plan_falls_back_to_levels(caplog):
    steps = [_step(0, "a", level=0, after=("b",)), _step(1, "b", level=0), _step(2, "c", level=1)]
    with caplog.at_level(logging.WARNING):
        before, rule = precedence_matrix(steps)
    assert rule == LEVELS and "inconsistent" in caplog.text
    assert not before[0, 1] and not before[1, 0]       # same level: free
    assert before[0, 2] and before[1, 2]               # later level: after both


def test_levels_rule_keeps_order_across_groups_only():
    steps = [_step(0, "a", 0), _step(1, "b", 1), _step(2, "c", 0), _step(3, "d", 0, subgraph=1)]
    before, rule = precedence_matrix(steps)
    assert rule == LEVELS
    assert before[0, 1] and before[1, 2]               # group changes keep the plan's order
    assert before[0, 2]                                # ... and closure keeps a before c
    assert before[2, 3] and not before[3, 2]
    assert respects([0, 1, 2, 3], before)
    assert not respects([1, 0, 2, 3], before)


def test_no_after_no_levels_means_free_order():
    steps = [_step(i, p) for i, p in enumerate("abc")]
    before, _ = precedence_matrix(steps)
    assert not before.any()


def test_transitive_closure_of_a_chain():
    chain = np.eye(4, k=1, dtype=bool)
    assert transitive_closure(chain).sum() == 6


def test_pairs_overlapping_at_rest_keep_their_plan_order():
    from glare.model import Step
    from glare.optimization.precedence import precedence_matrix

    steps = [Step(i, n, 0, "free", (0, 0, 1), 1.0, after=()) for i, n in enumerate(["screw", "cap", "plate"])]
    steps[2] = Step(2, "plate", 0, "free", (0, 0, 1), 1.0, after=("cap",))
    before, _ = precedence_matrix(steps, interfering=[("plate", "screw")])
    assert before[0, 2] and before[1, 2] and not before[0, 1]


def test_a_press_fit_inside_one_group_step_keeps_the_after_rule(caplog):
    # A module (a bearing pressed into its housing) leaves in one step; the pair's "plan
    # order" is that one step, which is no order at all, so the after records still hold.
    steps = [Step(0, "housing", 0, "free", (0, 0, 1), 1.0, parts=("housing", "bearing")),
             Step(1, "cover", 1, "free", (0, 0, 1), 1.0, after=("housing",)),
             Step(2, "base", 2, "free", (0, 0, 1), 1.0)]
    with caplog.at_level(logging.WARNING):
        before, rule = precedence_matrix(steps, interfering=[("bearing", "housing")])
    assert rule == AFTER and "inconsistent" not in caplog.text
    assert before[0, 1] and not before[0, 2] and not before[1, 2]
