"""CollisionWorld.nudge: what stops a part within a small move (the stability rule's test)."""

from __future__ import annotations

import trimesh

from glare.geometry.sweep import CollisionWorld
from glare.model import Assembly

from .conftest import box, part


def test_a_box_on_a_plate_is_stopped_going_down_not_sideways():
    world = CollisionWorld(Assembly("rest", (box("plate", (0, 0, 0), (100, 100, 10)),
                                            box("box", (40, 40, 10), (60, 60, 30)),
                                            box("wall", (60, 40, 10), (70, 60, 30)))))
    assert world.nudge("box", (0, 0, -1), 0.5, ["plate", "wall"]) == ("plate",)
    assert world.nudge("box", (1, 0, 0), 0.5, ["plate", "wall"]) == ("wall",)
    assert world.nudge("box", (-1, 0, 0), 0.5, ["plate", "wall"]) == ()
    assert world.nudge("box", (0, 0, 1), 0.5, ["plate", "wall"]) == ()
    # Pairs are judged one by one: among a subset, the blockers are those in it.
    assert world.nudge("box", (0, 0, -1), 0.5, ["wall"]) == ()


def test_a_pin_with_clearance_is_stopped_across_its_bore_once_the_move_exceeds_the_gap():
    block = trimesh.creation.box(extents=(40, 40, 40))
    block.apply_translation((0, 0, 20))
    bore = trimesh.creation.cylinder(radius=5.0, height=60, sections=64)
    bore.apply_translation((0, 0, 20))
    pin = trimesh.creation.cylinder(radius=4.7, height=30, sections=64)
    pin.apply_translation((0, 0, 20))
    world = CollisionWorld(Assembly("pin", (part("block", block.difference(bore, engine="manifold")),
                                            part("pin", pin))))
    assert world.nudge("pin", (1, 0, 0), 0.5, ["block"]) == ("block",)
    assert world.nudge("pin", (1, 0, 0), 0.2, ["block"]) == ()  # within the 0.3 mm gap
    assert world.nudge("pin", (0, 0, -1), 0.5, ["block"]) == ()  # along the bore: free
