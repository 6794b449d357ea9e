"""glare.task/1: round trip and clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from glare.errors import TaskFileError
from glare.io.task_json import read_task, task_from_dict, task_to_dict, write_task
from glare.model.hand import ParallelGripper, Screwdriver
from glare.model.task import Segment, Task, TaskStep


def _task() -> Task:
    segment = Segment("insert", [0.0, 0.5], [[0.1] * 7, [0.2] * 7], "gripper", "closed")
    feeder = np.eye(4)
    feeder[:3, 3] = [1.0, 2.0, 3.0]
    steps = (TaskStep(0, "a", ("a",), True, "", feeder, 20.0, (segment,)),
             TaskStep(1, "b", ("b",), False, "out of reach by 312 mm"))
    return Task("panda", tuple(f"panda_joint{i}" for i in range(1, 8)), np.eye(4), "assembly", steps, 0.5,
                table_estimate_s=0.4, assembly="ab", hands=(ParallelGripper(), Screwdriver()))


def test_round_trip(tmp_path):
    task = _task()
    back = read_task(write_task(task, tmp_path / "t.json"))
    assert back.hands == task.hands and back.order == task.order and not back.executable
    assert back.steps[1].reason == "out of reach by 312 mm"
    assert np.allclose(back.steps[0].segments[0].q, task.steps[0].segments[0].q)
    assert np.allclose(back.steps[0].feeder[:3, 3], [1.0, 2.0, 3.0]) and back.steps[0].width == 20.0
    data = json.loads((tmp_path / "t.json").read_text())
    assert data["format"] == "glare.task/1" and data["order"] == "assembly" and data["executable"] is False


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(format="glare.plan/2"), "reads 'glare.task/1'"),
    (lambda d: d["steps"][0]["segments"][0].update(kind="fly"), "fly"),
    (lambda d: d["steps"][0]["segments"][0].update(q=[[0.0] * 6, [0.0] * 6]), r"q \(m, 7\)"),
    (lambda d: d["steps"][0]["segments"][0].update(t=[0.5, 0.0]), "start at 0"),
    (lambda d: d.update(order="sideways"), "sideways"),
    (lambda d: d.pop("joint_names"), "joint_names"),
    (lambda d: d["steps"][0].update(feeder=[1, 2, 3]), "4x4"),
])
def test_malformed_files_say_what(edit, match):
    data = task_to_dict(_task())
    edit(data)
    with pytest.raises(TaskFileError, match=match):
        task_from_dict(data)


def test_missing_file(tmp_path):
    with pytest.raises(TaskFileError, match="does not exist"):
        read_task(tmp_path / "none.json")


def _turn() -> np.ndarray:
    """A half turn about x, then 50 mm up: a refixture's motion."""
    motion = np.diag([1.0, -1.0, -1.0, 1.0])
    motion[2, 3] = 50.0
    return motion


def _with_refixture() -> Task:
    task = _task()
    turn = TaskStep(2, "a", ("a", "b"), True, "turned a half turn about (1, 0, 0) so that b leaves upwards",
                    kind="refixture", motion=_turn(), seconds=20.0)
    return Task(task.arm, task.joint_names, task.base, task.order, task.steps + (turn,), 20.5,
                assembly=task.assembly, hands=task.hands)


def test_a_refixture_round_trips(tmp_path):
    task = _with_refixture()
    back = read_task(write_task(task, tmp_path / "t.json"))
    turn = back.steps[2]
    assert turn.refixture and turn.kind.value == "refixture" and turn.parts == ("a", "b")
    assert np.allclose(turn.motion, _turn()) and turn.seconds == 20.0 and turn.segments == ()
    assert turn.reason == task.steps[2].reason and turn.duration == 20.0
    assert [s.part for s in back.moves] == ["a", "b"] and len(back.refixtures) == 1
    assert not back.steps[0].refixture and np.allclose(back.steps[0].motion, np.eye(4))
    data = json.loads((tmp_path / "t.json").read_text())
    assert data["steps"][2]["kind"] == "refixture" and data["steps"][0]["kind"] == "move"


def test_files_without_step_kinds_still_read():
    data = task_to_dict(_task())
    for step in data["steps"]:
        del step["kind"]
    back = task_from_dict(data)
    assert [s.kind.value for s in back.steps] == ["move", "move"] and not back.refixtures


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.update(kind="teleport"), "'move' or 'refixture'"),
    (lambda s: s.update(motion=(np.diag([2.0, 1.0, 1.0, 1.0])).tolist()), "rigid motion"),
    (lambda s: s.update(motion=np.diag([-1.0, 1.0, 1.0, 1.0]).tolist()), "rigid motion"),  # a mirror
    (lambda s: s.update(motion=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]), "rigid motion"),
    (lambda s: s.pop("motion"), "'motion'"),
    (lambda s: s.update(seconds=-1.0), "seconds must be a number >= 0"),
    (lambda s: s.update(parts=[]), "non-empty list"),
    (lambda s: s.update(segments=[{"kind": "transfer"}]), "has no segments"),
])
def test_malformed_refixtures_say_what(edit, match):
    data = task_to_dict(_with_refixture())
    edit(data["steps"][2])
    with pytest.raises(TaskFileError, match=match):
        task_from_dict(data)
