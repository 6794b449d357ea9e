import tomllib
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

from glare.errors import InputError
from glare.model import Plan, Step
from glare.optimization import build_instance, default_robot, order_cost, robot_from_dict, sequence_cost


def _robot(**changes):
    data = tomllib.loads(resources.files("glare.optimization").joinpath("robot.toml").read_text())
    data.update(changes)
    return robot_from_dict(data, "test")


def test_transition_is_a_transfer_from_end_to_next_standoff(plan_factory):
    robot = _robot(put_down={"location": [0.0, 0.0, 100.0]}, initial_tool="gripper")
    plan = plan_factory([("a", 0.0, "gripper", ()), ("b", 300.0, "gripper", ())])
    inst = build_instance(plan, robot=robot)
    standoff_b = np.array([300.0, 0.0, robot.approach_distance])
    expected = robot.transfer.time(np.linalg.norm(standoff_b - [0.0, 0.0, 100.0]))
    assert inst.motion_s[0, 1] == pytest.approx(expected)
    assert inst.change_s[0, 1] == 0.0
    motion, change = order_cost(inst, [0, 1])
    assert change == 0.0
    assert motion == pytest.approx(inst.service_s.sum() + inst.motion_s[2, 0] + inst.motion_s[0, 1])


def test_tool_changes_are_counted(plan_factory):
    plan = plan_factory([("a", 0, "gripper", ()), ("s", 10, "screwdriver", ()), ("b", 20, "gripper", ())])
    cost = sequence_cost(plan)
    assert cost.tool_change_s == pytest.approx(2 * default_robot().tool_change_s)
    assert cost.total_s == pytest.approx(cost.motion_s + cost.tool_change_s)


def test_twist_time_follows_turns(plan_factory):
    plan = plan_factory([("s", 0, "screwdriver", ())])
    plain = plan_factory([("g", 0, "gripper", ())])
    robot = default_robot()
    extra = build_instance(plan).service_s[0] - build_instance(plain).service_s[0]
    tools = robot.tools
    assert extra == pytest.approx(2.0 * robot.twist_s_per_turn + tools["screwdriver"].grasp_s - tools["gripper"].grasp_s)


def test_plan_units_are_converted(plan_factory):
    in_mm = plan_factory([("a", 0, "gripper", ()), ("b", 500, "gripper", ())])
    scaled = tuple(
        replace(s, position=tuple(x / 1000 for x in s.position), distance=s.distance / 1000,
                primitives=tuple(replace(p, distance=None if p.distance is None else p.distance / 1000)
                                 for p in s.primitives))
        for s in in_mm.steps
    )
    in_m = replace(in_mm, steps=scaled, units="m")
    assert sequence_cost(in_m).total_s == pytest.approx(sequence_cost(in_mm).total_s)


def test_bad_inputs(plan_factory):
    plan = plan_factory([("a", 0, "gripper", ()), ("b", 10, "gripper", ("a",))])
    with pytest.raises(InputError, match="breaks a precedence"):
        sequence_cost(plan, ["b", "a"])
    with pytest.raises(InputError, match="exactly once"):
        sequence_cost(plan, ["a"])
    no_position = Plan("p", "", ("a",), True, steps=(Step(0, "a", 0, "fits", (0, 0, 1), 1.0),))
    with pytest.raises(InputError, match="has no position"):
        sequence_cost(no_position)
    with pytest.raises(InputError, match="units"):
        sequence_cost(plan_factory([("a", 0, "gripper", ())], units="parsec"))
