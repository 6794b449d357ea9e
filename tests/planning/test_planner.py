"""The planner on the built-in examples and on hand-made assemblies."""

import numpy as np
import pytest

from glare import examples
from glare.errors import InputError, UnknownPartError
from glare.model import PrimitiveType, RelationalModel, SDof
from glare.planning import plan
from glare.verify import validate

from .conftest import relation

Z = (0.0, 0.0, 1.0)


def _plan(name, relations="truth"):
    assembly = examples.load(name)
    rels = examples.truth(name) if relations == "truth" else relations
    return assembly, plan(assembly, rels)


def test_pin_leaves_its_blind_hole_along_the_axis_out():
    assembly, result = _plan("peg_in_hole")
    step = result.step("peg")
    assert step.index == 0 and step.sdof is SDof.LIN
    assert np.allclose(step.direction, Z)
    assert step.distance == pytest.approx(20.0, abs=0.01)
    assert [p.type for p in step.primitives] == [PrimitiveType.PULL, PrimitiveType.PUT]
    assert validate(assembly, result).valid


def test_screwed_parts_get_twist_then_pull_with_a_screwdriver():
    assembly, result = _plan("bolted_plate")
    for name in ("screw", "screw#2", "screw#3", "screw#4"):
        step = result.step(name)
        kinds = [p.type for p in step.primitives]
        assert kinds[:2] == [PrimitiveType.TWIST, PrimitiveType.PULL], kinds
        twist = step.primitives[0]
        assert np.allclose(twist.axis, Z) and twist.pitch == 0.8  # M5 coarse
        assert twist.turns == pytest.approx(8.0 / 0.8, rel=0.05)  # 8 mm engaged in the base
        assert step.tool == "screwdriver" and np.allclose(step.direction, Z)
    plate = result.step("plate")
    assert plate.tool == "gripper" and set(plate.after) == {"screw", "screw#2", "screw#3", "screw#4"}
    assert validate(assembly, result).valid


def test_angled_slot_leaves_along_its_slot_not_an_axis():
    assembly, result = _plan("angled_slot")
    u = np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
    step = result.step("slider")
    assert step.index == 0
    assert np.dot(step.direction, u) == pytest.approx(1.0, abs=1e-6)
    assert validate(assembly, result).valid


def test_stack_comes_apart_from_the_top():
    assembly, result = _plan("stack")
    assert [s.part for s in result.steps] == ["top", "middle", "bottom"]
    assert [s.level for s in result.steps] == [0, 1, 2]
    assert all(np.allclose(s.direction, Z) for s in result.steps)
    assert result.assembly_order == ["bottom", "middle", "top"]


def test_interlocked_pair_fails_fast_and_names_the_pair():
    assembly, result = _plan("interlocked")
    assert not result.success and not result.steps
    report = {u.part: u for u in result.unremoved}
    assert set(report) == {"link_a", "link_b"}
    assert all(parts == ["link_b"] for parts in report["link_a"].blocked_by.values())
    assert all(parts == ["link_a"] for parts in report["link_b"].blocked_by.values())
    assert report["link_a"].tried and report["link_a"].reason == "blocked"
    assert validate(assembly, result).valid  # an honest partial plan is not invalid


@pytest.mark.parametrize("name", ["peg_in_hole", "bolted_plate", "stack", "shaft_bearings"])
def test_without_relations_geometry_still_decides(name):
    assembly = examples.load(name)
    result = plan(assembly, RelationalModel())
    report = validate(assembly, result)
    assert report.valid, report.failures
    assert result.success


def test_wrong_relations_cannot_push_a_part_through_its_neighbour():
    # Claims the peg may only go down into the block: geometry must overrule it.
    assembly = examples.load("peg_in_hole")
    wrong = RelationalModel((relation("concentric", "peg", "block", (0, 0, 20), Z),
                             relation("congruent", "peg", "block", (0, 0, 40), (0, 0, -1))))
    result = plan(assembly, wrong)
    assert validate(assembly, result).valid
    assert result.step("peg").direction[2] > 0.99 or result.steps[0].part == "block"


def test_steps_record_levels_positions_timings_and_are_deterministic():
    assembly, first = _plan("shaft_bearings")
    _, second = _plan("shaft_bearings")
    assert [(s.part, s.direction) for s in first.steps] == [(s.part, s.direction) for s in second.steps]
    assert all(s.position is not None for s in first.steps)
    levels = [s.level for s in first.steps]
    assert levels == sorted(levels)
    t = first.timings
    assert t.total_s >= t.raycast_s + t.collision_s
    assert first.success and validate(assembly, first).valid


def test_overlapping_screw_is_reported_and_still_unscrewed(screw_in_block):
    assembly, relations = screw_in_block
    result = plan(assembly, relations)
    assert result.interfering == (("block", "screw"),)
    step = result.steps[0]
    assert step.part == "screw" and np.allclose(step.direction, Z)
    assert [p.type for p in step.primitives][:2] == [PrimitiveType.TWIST, PrimitiveType.PULL]
    assert validate(assembly, result).valid


def test_bad_arguments_raise_input_errors():
    assembly = examples.load("stack")
    with pytest.raises(InputError, match="interference"):
        plan(assembly, RelationalModel(), interference=-1.0)
    with pytest.raises(InputError, match="n_directions"):
        plan(assembly, RelationalModel(), n_directions=2)
    with pytest.raises(UnknownPartError, match="nope"):
        plan(assembly, RelationalModel((relation("congruent", "top", "nope", (0, 0, 0), Z),)))


def test_strict_mode_trusts_the_relations_and_the_default_retries_the_sphere():
    """A wrong concentric axis makes strict (paper) planning fail; the default still finds the way out."""
    from dataclasses import replace

    import numpy as np

    from glare import examples
    from glare.planning import plan
    from glare.verify import validate

    assembly = examples.load("peg_in_hole")
    truth = examples.truth("peg_in_hole")
    axial = next(r for r in truth if r.is_axial)
    wrong = replace(axial, direction=np.cross(axial.direction, [1.0, 0.0, 0.0]) + np.cross(axial.direction, [0.0, 1.0, 0.0]))
    broken = truth.with_relations([wrong if r is axial else r for r in truth])
    strict = plan(assembly, broken, fallback=False)
    assert not strict.success
    assert axial.parts[0] in {u.part for u in strict.unremoved}
    default = plan(assembly, broken)
    assert default.success and validate(assembly, default).valid


def test_plans_that_share_a_memo_are_the_plans_without_it():
    from glare.io.plan_json import plan_to_dict
    from glare.planning.planner import PlanMemo
    from glare.relations import extract_relations

    assembly = examples.load("shaft_bearings")
    relations = extract_relations(assembly)

    def bare(p) -> dict:
        data = plan_to_dict(p)
        data.pop("timings")
        return data

    memo = PlanMemo()
    for up in ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0)):
        alone = plan(assembly, relations, up=up, workers=1)
        assert bare(plan(assembly, relations, up=up, workers=1, memo=memo)) == bare(alone)
    assert memo.spaces and memo.costs and memo.visibility
    with pytest.raises(InputError, match="memo"):
        plan(assembly, relations, seed=1, workers=1, memo=memo)
