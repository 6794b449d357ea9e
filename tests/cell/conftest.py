"""Small cells and assemblies the cell tests share: boxes, hand-made grasps, a Panda beside them."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from glare.cell.layout import ArmPlacement, CellLayout, Slab
from glare.model.assembly import Assembly, Part
from glare.model.hand import Grasp, ParallelGripper
from glare.model.plan import Plan, Step

__all__ = ["box", "grasp", "wall_scene", "layout", "SIDE", "TOP", "top_task"]


def box(name: str, lo, hi) -> Part:
    mesh = trimesh.creation.box(bounds=[lo, hi])
    return Part(name, mesh.vertices, mesh.faces)


def grasp(center, approach, jaw, width: float = 20.0) -> Grasp:
    """A parallel grasp at `center` (3,), coming in along `approach`, jaws closing along `jaw`."""
    z, y = np.asarray(approach, dtype=float), np.asarray(jaw, dtype=float)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    pose[:3, 3] = center
    center = np.asarray(center, dtype=float)
    return Grasp("gripper", "parallel", [center - width / 2 * y, center + width / 2 * y], z, width, pose, 1.0)


def layout(base=(-450.0, 0.0, 0.0)) -> CellLayout:
    """A Panda at `base`, a put-down table to its left, a fixture under the origin (assembly frame)."""
    return CellLayout(ArmPlacement("panda", tuple(base)), Slab((-250.0, 420.0, 0.0), (300.0, 200.0, 20.0)),
                      Slab((0.0, 0.0, 0.0), (60.0, 60.0, 20.0)))


#: A 20 x 20 x 60 mm post on the fixture, grasped from the arm's side (`SIDE`, the hand's body
#: 10 mm clear of whatever the post stands on) or from above (`TOP`).
SIDE = grasp([0.0, 0.0, 40.0], [1, 0, 0], [0, 1, 0])
TOP = grasp([0.0, 0.0, 50.0], [0, 0, -1], [0, -1, 0])


def wall_scene(target_grasp: Grasp = SIDE) -> tuple[Assembly, Plan]:
    """The post and a 130 mm wall between it and the arm; the wall is the fixture part.

    From the side, the arm's links reach over the wall's top edge; from above they clear it.
    """
    assembly = Assembly("wall", (box("target", [-10, -10, 0], [10, 10, 60]),
                                 box("wall", [-260, -200, 0], [-230, 200, 130])))
    plan = Plan("wall", "", ("target", "wall"), True, steps=(
        Step(0, "target", 0, "free", (0, 0, 1), 60.0, tool="gripper", grasp=target_grasp),
        Step(1, "wall", 0, "free", (0, 0, 1), 130.0, tool="gripper")),
        fixture="wall", hands=(ParallelGripper(),), executable=True)
    return assembly, plan


@pytest.fixture(scope="session")
def top_task():
    """``(assembly, plan, task, planned)``: the wall scene with the post grasped from above,
    built into an assembly task in :func:`layout` (every step reachable)."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("toppra")
    from glare.cell.task import build_task
    from glare.optimization import default_robot

    assembly, plan = wall_scene(TOP)
    task, planned = build_task(plan, assembly, layout(), default_robot())
    return assembly, plan, task, planned
