"""Pairs that overlap too deeply at rest for an inset are judged on exact volumes.

A 20 mm cube sunk 10 mm into a block (issue 13's silent hole) is lifted out, clear under
either reading of the overlap (a pocket in the block, or a cube cut to fit), and collides
pushed deeper. Slid sideways, the readings disagree (the pocket wall, or a slab sliding over
the block): geometry cannot tell, and the checker names such a pair as unjudged. A peg sunk
in a block next to a foot of the block collides under both readings when pushed into the
foot. A tube pressed 1 mm radially into a smaller hole leaves along its axis.
"""

import numpy as np
import trimesh

from glare.model import Assembly, Part, RelationalModel
from glare.planning import plan
from glare.geometry.sweep import CollisionWorld


def _part(name, mesh):
    return Part(name, mesh.vertices, mesh.faces)


def _sunk_cube() -> Assembly:
    block = trimesh.creation.box((100.0, 100.0, 40.0))
    block.apply_translation((0.0, 0.0, -20.0))
    cube = trimesh.creation.box((20.0, 20.0, 20.0))  # z -10..10: half of it inside the block
    return Assembly("sunk", (_part("block", block), _part("cube", cube)))


def test_the_sunk_cube_is_a_deep_pair():
    world = CollisionWorld(_sunk_cube())
    assert frozenset(("block", "cube")) in world.deep


def test_lifted_out_is_clear_pushed_deeper_collides():
    world = CollisionWorld(_sunk_cube())
    assert world.sweep("cube", np.array([0.0, 0.0, 1.0]), ["block"]).free
    assert not world.sweep("cube", np.array([0.0, 0.0, -1.0]), ["block"]).free
    assert not world.sweep("block", np.array([0.0, 0.0, 1.0]), ["cube"]).free


def test_plan_lifts_the_cube_out():
    result = plan(_sunk_cube(), RelationalModel())
    assert result.success
    cube = result.step("cube")
    assert cube.direction @ np.array([0.0, 0.0, 1.0]) > 0.99 or result.step("block").direction[2] < -0.99


def test_tube_pressed_into_a_smaller_hole_leaves_along_its_axis():
    plate = trimesh.creation.box((40.0, 40.0, 10.0))
    plate = plate.difference(trimesh.creation.cylinder(1.0, 20.0, sections=48))
    tube = trimesh.creation.annulus(1.0, 2.0, 14.0, sections=48)  # a 4 mm tube in a 2 mm hole
    tube.apply_translation((0.0, 0.0, 2.0))
    world = CollisionWorld(Assembly("tube", (_part("plate", plate), _part("tube", tube))))
    assert frozenset(("plate", "tube")) in world.deep
    assert world.sweep("tube", np.array([0.0, 0.0, 1.0]), ["plate"]).free


def test_deep_pair_with_both_readings_colliding_blocks_by_volume():
    """A peg sunk half into a block and under a bridge: pushed sideways into the bridge's
    foot, which is part of the block, both readings gain volume."""
    block = trimesh.creation.box((60.0, 60.0, 20.0))
    block.apply_translation((0.0, 0.0, -10.0))
    foot = trimesh.creation.box((10.0, 60.0, 30.0))
    foot.apply_translation((20.0, 0.0, 5.0))
    block = block.union(foot)
    peg = trimesh.creation.box((10.0, 10.0, 20.0))  # z -10..10, half inside the block
    world = CollisionWorld(Assembly("foot", (_part("block", block), _part("peg", peg))))
    assert frozenset(("block", "peg")) in world.deep
    assert not world.sweep("peg", np.array([1.0, 0.0, 0.0]), ["block"]).free
    assert world.sweep("peg", np.array([0.0, 0.0, 1.0]), ["block"]).free
