"""Translation sweeps of the kernel (glare.geometry.sweep) the planner judges with: contact tolerance, thin bars, overlapping pairs."""

import numpy as np

from glare import examples
from glare.geometry.sampling import inset_vertices
from glare.geometry.sweep import CollisionWorld

import trimesh


def test_resting_contact_is_not_a_collision(two_boxes):
    world = CollisionWorld(two_boxes)
    assert not world.interfering
    assert world.sweep("b", (0, 0, 1), ["a", "c"]).free
    # Sliding along the contact face is free; pushing into the neighbour is not.
    assert world.sweep("b", (0, 1, 0), ["a", "c"]).free
    blocked = world.sweep("b", (0, 0, -1), ["a", "c"])
    assert not blocked.free and blocked.blockers == ("a",)
    assert world.sweep("a", (1, 0, 0), ["b", "c"]).blockers == ("c",)


def test_clear_distance_is_the_travel_past_every_obstacle(two_boxes):
    world = CollisionWorld(two_boxes)
    assert world.sweep("a", (0, 0, -1), ["b", "c"]).distance == 0.0
    assert np.isclose(world.clear_distance("a", (1, 0, 0), ["b", "c"]), 20.0)


def test_linked_bars_are_caught_without_time_steps():
    # Sampled steps of half a part's length jump over the 4 mm bars of these links.
    world = CollisionWorld(examples.load("interlocked"))
    for d in ([1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [0.186, -0.982, 0.037]):
        d = np.asarray(d, float) / np.linalg.norm(d)
        assert not world.sweep("link_a", d, ["link_b"]).free, d


def test_screw_overlapping_its_hole_leaves_along_the_axis_only(screw_in_block):
    assembly, _ = screw_in_block
    world = CollisionWorld(assembly)
    assert world.interfering == frozenset({frozenset({"screw", "block"})})
    assert world.sweep("screw", (0, 0, 1), ["block"]).free
    assert not world.sweep("screw", (1, 0, 0), ["block"]).free
    assert not world.sweep("screw", (0, 0, -1), ["block"]).free


def test_inset_moves_every_face_of_a_corner_inward():
    cube = trimesh.creation.box(extents=(2, 2, 2))
    moved = inset_vertices(cube, 0.1)
    assert np.allclose(np.abs(moved), 0.9)


def test_a_ray_along_a_face_grazes_it_and_does_not_enter():
    """Regression: a bolt sliding out of its exact-fit nut was rejected because embree hit a
    long shank sliver whose normal is at right angles to the sweep, up to rounding."""
    from embreex import rtcore_scene
    from embreex.mesh_construction import TriangleMesh

    from glare.geometry.rays import entering_hits

    vertices = np.array([[0, -1, -1], [0, 1, -1], [0, 0, 1]], dtype=np.float32)
    scene = rtcore_scene.EmbreeScene()
    TriangleMesh(scene=scene, vertices=vertices, indices=np.array([[0, 1, 2]], dtype=np.int32))
    origins = np.array([[-1.0, 0.0, 0.0]])
    direction = np.array([1.0, 0.0, 0.0])
    offset = np.zeros(3)
    facing = entering_hits(scene, offset, np.array([[-1.0, 0.0, 0.0]]), origins, direction, np.inf, 1e-9)
    grazing = entering_hits(scene, offset, np.array([[-1e-13, 1.0, 0.0]]), origins, direction, np.inf, 1e-9)
    assert facing.tolist() == [True] and grazing.tolist() == [False]


def test_a_rod_inside_a_cups_sweep_blocks_it_at_the_smallest_contact_tolerance():
    """Regression (found when the blocking graphs moved onto this kernel): a rod standing in
    a cup's cavity, end against its bottom, lies wholly inside the swept volume of the cup
    moved towards it, so only the probe ray decides. The probe started on the rod's end,
    a contact tolerance from the cup, and at a tolerance of 1e-7 of the assembly that hit
    did not count: the cup passed through the rod."""
    from dataclasses import replace

    from glare.model import Assembly, Part
    from glare.tolerances import TOLERANCES

    cup = trimesh.creation.box((20.0, 20.0, 20.0)).difference(
        trimesh.creation.cylinder(radius=6.0, height=20.0, sections=48).apply_translation((0, 0, 10.0)),
        engine="manifold")
    rod = trimesh.creation.cylinder(radius=3.0, height=30.0, sections=48).apply_translation((0, 0, 15.0))
    assembly = Assembly("cup", (Part("cup", cup.vertices, cup.faces), Part("rod", rod.vertices, rod.faces)))
    tiny = 1e-7 * assembly.diagonal
    for contact in (tiny, TOLERANCES.contact):
        world = CollisionWorld(assembly, tolerances=replace(TOLERANCES, contact=contact))
        assert world.sweep("cup", (0, 0, 1), ["rod"]).blockers == ("rod",), contact
        assert world.sweep("rod", (0, 0, 1), ["cup"]).free, contact
