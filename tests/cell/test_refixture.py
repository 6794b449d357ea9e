"""Re-fixturing: a part that can only leave into the fixture is taken after the parts in place
are turned over, the replay follows the turn, and a turn the parts would fall out of is refused."""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("toppra")

from glare.cell.task import build_task  # noqa: E402
from glare.errors import ConfigError  # noqa: E402
from glare.io.task_json import read_task, write_task  # noqa: E402
from glare.model.assembly import Assembly  # noqa: E402
from glare.model.hand import ParallelGripper  # noqa: E402
from glare.model.plan import Plan, Step  # noqa: E402
from glare.model.task import is_rigid  # noqa: E402
from glare.optimization import default_robot  # noqa: E402
from glare.cell.tools import shipped_cell_file  # noqa: E402
from glare.optimization.robot import robot_from_dict  # noqa: E402

from .conftest import box, grasp, layout  # noqa: E402

#: The plug sits under the base, on the fixture, and leaves downwards: into the fixture at once.
#: Its grasp comes in from below (assembled frame): from above once the parts are turned over.
PLUG = grasp([0.0, 0.0, 5.0], [0, 0, 1], [0, 1, 0])


def plugged(cap: bool = False, press_fit: bool = False) -> tuple[Assembly, Plan]:
    """A 60 x 60 x 40 mm base (the fixture's part) on a 20 x 20 x 10 mm plug; with `cap`, a
    loose 20 mm cube on the base's top that comes off after the plug (a press fit with
    `press_fit`)."""
    parts = [box("plug", [-10, -10, 0], [10, 10, 10]), box("base", [-30, -30, 10], [30, 30, 50])]
    steps = [Step(0, "plug", 0, "free", (0, 0, -1), 10.0, tool="gripper", grasp=PLUG)]
    if cap:
        parts.append(box("cap", [-10, -10, 50], [10, 10, 70]))
        steps.append(Step(1, "cap", 0, "free", (0, 0, 1), 20.0, tool="gripper",
                          grasp=grasp([0.0, 0.0, 65.0], [0, 0, -1], [0, -1, 0])))
    steps.append(Step(len(steps), "base", 0, "free", (0, 0, 1), 40.0, tool="gripper"))
    names = tuple(p.name for p in parts)
    plan = Plan("plugged", "", names, True, steps=tuple(steps), fixture="base", hands=(ParallelGripper(),),
                executable=True, interfering=(("cap", "base"),) if press_fit else ())
    return Assembly("plugged", tuple(parts)), plan


@pytest.fixture(scope="module")
def turned():
    """``(assembly, assembly task, disassembly task)`` of the plugged base."""
    assembly, plan = plugged()
    task, planned = build_task(plan, assembly, layout(), default_robot())
    back, _ = build_task(plan, assembly, layout(), default_robot(), order="disassembly")
    return assembly, task, planned, back


def _turned_points(assembly: Assembly, motion: np.ndarray, parts) -> np.ndarray:
    v = np.vstack([assembly.part(p).vertices for p in parts])
    return v @ motion[:3, :3].T + motion[:3, 3]


def test_a_part_that_only_leaves_downwards_is_taken_after_a_turn(turned):
    assembly, task, planned, back = turned
    robot = default_robot()
    # The disassembly turns first (the plug is in the way of nothing but the fixture), then
    # takes the plug upwards; the base stays clamped.
    assert [(s.kind.value, s.part) for s in back.steps] == [("refixture", "base"), ("move", "plug"),
                                                            ("move", "base")]
    turn = back.steps[0]
    assert turn.parts == ("plug", "base") and turn.reachable and turn.seconds == robot.refixture_s
    assert is_rigid(turn.motion)
    assert np.allclose(turn.motion[:3, :3] @ [0, 0, -1], [0, 0, 1])  # the plug's way out points up
    # Set back on the fixture: lowest point on its top (z = 0), centred on it.
    points = _turned_points(assembly, turn.motion, turn.parts)
    assert points[:, 2].min() == pytest.approx(0.0, abs=1e-9)
    assert np.allclose((points.min(axis=0) + points.max(axis=0))[:2] / 2, [0.0, 0.0], atol=1e-9)
    assert turn.reason == "turned a half turn about (1, 0, 0) so that plug leaves upwards"
    # The assembly runs backwards: the plug goes in from above, then the parts turn back.
    assert [(s.kind.value, s.part) for s in task.steps] == [("move", "base"), ("move", "plug"),
                                                            ("refixture", "base")]
    assert np.allclose(task.steps[-1].motion, np.linalg.inv(turn.motion))
    assert task.executable and planned.executable and len(task.moves) == 2
    # The plug leaves upwards in the turned pose: its insertion comes down onto the base.
    insert = next(g for g in task.steps[1].segments if g.kind.value == "insert")
    assert len(insert.t) > 1
    # Robot time counts the turn.
    moved = sum(g.duration for s in task.steps for g in s.segments)
    assert task.robot_time_s == pytest.approx(moved + robot.refixture_s + task.tool_change_s)


def test_without_a_turn_the_plug_is_refused_as_before():
    """The cell refuses the plug outright where the turn is not allowed: the fixture's part
    is another, loose one, so nothing clamps the parts in place to turn them by."""
    assembly, plan = plugged()
    task, planned = build_task(plan, assembly, layout(), default_robot())
    assert task.refixtures  # the test below is about the same scene
    task, planned = build_task(replace(plan, fixture=None), assembly, layout(), default_robot())
    plug = next(s for s in task.steps if s.part == "plug")
    assert not plug.reachable and not task.refixtures and planned.executable is False
    assert plug.reason.startswith("removal: plug goes into the fixture after 0.5 mm along (0, 0, -1)")
    assert plug.reason.endswith("no refixture helps (no turn keeps the parts in place together: no part in place "
                                "is clamped by the fixture)")


def test_a_turn_a_loose_part_would_fall_out_of_is_refused():
    # The cap rests on the base's top, held by nothing but gravity: turned over, it would fall.
    assembly, plan = plugged(cap=True)
    task, planned = build_task(plan, assembly, layout(), default_robot())
    plug = next(s for s in task.steps if s.part == "plug")
    assert not plug.reachable and not task.refixtures and planned.executable is False
    assert plug.reason.endswith("no refixture helps (no turn keeps the parts in place together: cap would fall "
                                "out (nothing holds it turned with its (0, 0, -1) up))")
    # Pressed into the base, the cap turns with it (the planner's stability rule: fastened).
    # Upside down it would leave into the fixture in turn: the cell turns the base back for it.
    assembly, plan = plugged(cap=True, press_fit=True)
    task, planned = build_task(plan, assembly, layout(), default_robot(), order="disassembly")
    assert [(s.kind.value, s.part) for s in task.steps] == [
        ("refixture", "base"), ("move", "plug"), ("refixture", "base"), ("move", "cap"), ("move", "base")]
    assert task.steps[0].parts == ("plug", "base", "cap") and task.steps[2].parts == ("base", "cap")
    assert np.allclose(task.steps[2].motion[:3, :3] @ task.steps[0].motion[:3, :3], np.eye(3))
    assert task.steps[2].reason == "turned a half turn about (1, 0, 0) so that cap leaves upwards"
    assert task.executable


def test_the_turned_task_replays_clean_and_round_trips(turned, tmp_path):
    pytest.importorskip("mujoco._specs")
    from glare.verify.physics import replay

    assembly, task, _, back = turned
    again = read_task(write_task(task, tmp_path / "task.json"))
    assert [s.kind for s in again.steps] == [s.kind for s in task.steps]
    assert np.allclose(again.steps[-1].motion, task.steps[-1].motion, atol=1e-9)
    for t in (again, back):
        report = replay(assembly, t, keep_frames=4)
        assert report.ok, report.summary_lines()
        assert report.duration_s == pytest.approx(sum(s.duration for s in t.steps), abs=1e-6)
    # Mid-run the parts stand turned: in the frames after the disassembly's turn, the base is upside down.
    report = replay(assembly, back, keep_frames=4)
    assert np.allclose(report.frames[-1].poses["base"], back.steps[0].motion)


def test_the_replay_fails_a_wrong_turn(turned):
    pytest.importorskip("mujoco._specs")
    from glare.verify.physics import replay

    assembly, task, _, back = turned
    index = len(task.steps) - 1
    for wrong in (np.diag([-1.0, 1.0, -1.0, 1.0]), np.eye(4)):  # about y instead of x; no turn at all
        motion = np.array(task.steps[index].motion)
        motion[:3, :3] = wrong[:3, :3]
        bad = replace(task, steps=task.steps[:index] + (replace(task.steps[index], motion=motion),))
        report = replay(assembly, bad, keep_frames=0)
        assert not report.ok
        assert "plug" in {name for name, _ in report.misplaced}, report.summary_lines()
    # Shifted by 10 mm: the base starts where the turn would bring it back, the plug goes in 10 mm off.
    motion = np.array(task.steps[index].motion)
    motion[0, 3] += 10.0
    bad = replace(task, steps=task.steps[:index] + (replace(task.steps[index], motion=motion),))
    report = replay(assembly, bad, keep_frames=0)
    assert [name for name, _ in report.misplaced] == ["plug"]
    assert dict(report.misplaced)["plug"] == pytest.approx(10.0, abs=0.01)
    # A turn that leaves a part in place behind is no turn of the parts in place.
    first = back.steps[0]
    bad = replace(back, steps=(replace(first, parts=("base",)),) + back.steps[1:])
    report = replay(assembly, bad, keep_frames=0)
    assert not report.ok
    assert any("leaves ['plug'] in place unturned" in p for p in report.problems)


def test_the_cell_file_sets_the_turn_time():
    data = copy.deepcopy(shipped_cell_file())
    assert robot_from_dict(data).refixture_s == 20.0
    data["fixture"] = dict(data["fixture"], refixture_s=35.0)
    slow = robot_from_dict(data)
    assert slow.refixture_s == 35.0
    assembly, plan = plugged()
    fast_task, _ = build_task(plan, assembly, layout(), default_robot())
    slow_task, _ = build_task(plan, assembly, layout(), slow)
    assert slow_task.refixtures[0].seconds == 35.0
    assert slow_task.robot_time_s - fast_task.robot_time_s == pytest.approx(15.0, abs=1e-6)
    data["fixture"] = dict(data["fixture"], refixture_s=-1.0)
    with pytest.raises(ConfigError, match="fixture.refixture_s must be >= 0"):
        robot_from_dict(data)
