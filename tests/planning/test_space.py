"""Relative disassembly space: exact cone, sdof semantics, injected directions."""

import numpy as np
import pytest

from glare.model import SDof
from glare.planning.space import fibonacci_sphere, relative_space

from .conftest import relation

Z = np.array([0.0, 0.0, 1.0])


def test_no_relations_is_free_with_the_whole_sphere():
    space = relative_space("p", [])
    assert space.sdof is SDof.FREE
    assert len(space.directions) > 100
    assert np.allclose(np.linalg.norm(space.directions, axis=1), 1.0)


def test_resting_part_is_agpp_and_never_pushes_in():
    space = relative_space("top", [relation("congruent", "top", "bottom", (0, 0, 0), Z)])
    assert space.sdof is SDof.AGPP
    assert (space.directions @ Z >= -1e-9).all()
    assert any(np.allclose(d, Z) for d in space.directions)


def test_pin_in_blind_hole_has_only_the_way_out():
    rels = [relation("concentric", "pin", "block", (0, 0, 0), Z), relation("congruent", "pin", "block", (0, 0, 0), Z)]
    pin = relative_space("pin", rels)
    assert pin.sdof is SDof.LIN and pin.dimension == 1
    assert np.allclose(pin.directions, [Z])
    block = relative_space("block", rels)
    assert np.allclose(block.directions, [-Z])


def test_channel_edge_direction_is_injected_though_not_on_the_lattice():
    n1 = np.array([np.sin(0.3), np.cos(0.3), 0.0])
    n2 = np.array([-np.sin(0.3), np.cos(0.3), 0.0])
    rels = [relation("congruent", "key", "base", (0, 0, 0), n) for n in (n1, n2)]
    space = relative_space("key", rels)
    assert space.sdof is SDof.FITS and space.dimension == 3
    edge = np.cross(n1, n2) / np.linalg.norm(np.cross(n1, n2))
    assert np.max(np.abs(space.directions @ edge)) == pytest.approx(1.0, abs=1e-9)
    assert (space.directions @ n1 >= -1e-9).all() and (space.directions @ n2 >= -1e-9).all()


def test_opposite_contacts_leave_a_plane_and_closing_it_fixes_the_part():
    rels = [relation("congruent", "k", "a", (0, 0, 0), Z), relation("congruent", "k", "b", (0, 0, 0), -Z)]
    space = relative_space("k", rels)
    assert space.sdof is SDof.FITS and space.dimension == 2
    assert np.allclose(space.directions[:, 2], 0.0)
    walls = rels + [relation("congruent", "k", "c", (0, 0, 0), n) for n in np.eye(3)[:2]]
    walls += [relation("congruent", "k", "c", (0, 0, 0), -n) for n in np.eye(3)[:2]]
    boxed = relative_space("k", walls)
    assert boxed.sdof is SDof.FIX and len(boxed.directions) == 0


def test_thin_wedge_below_angle_tolerance_is_not_an_interior():
    # CAD wobble: two nearly opposite normals (0.5 deg apart) must not become a 3-D cone.
    tilt = np.array([np.sin(np.radians(0.5)), 0.0, -np.cos(np.radians(0.5))])
    rels = [relation("congruent", "k", "a", (0, 0, 0), Z), relation("congruent", "k", "b", (0, 0, 0), tilt)]
    assert relative_space("k", rels).dimension == 2


def test_screwed_part_is_rot_and_leaves_outward_only_after_a_twist():
    space = relative_space("bolt", [relation("screwed", "bolt", "nut", (0, 0, 0), Z)])
    assert space.sdof is SDof.ROT and space.twist
    assert np.allclose(space.directions, [Z])


def test_a_part_screwed_on_two_thread_lines_turns_about_neither():
    # A plate held by two parallel screws 40 mm apart: turning about one screw's axis would
    # swing the plate through the other, so it cannot twist off them (they go first).
    two = [relation("screwed", "plate", "screw", (0, 0, 0), -Z), relation("screwed", "plate", "screw#2", (40, 0, 0), -Z)]
    space = relative_space("plate", two)
    assert space.sdof is SDof.FIX and space.locked and len(space.directions) == 0
    # A stud screwed into two parts on one line (its origins apart only along the axis, and
    # off it by less than a fit's radial gap) still twists out.
    stud = [relation("screwed", "stud", "base", (0, 0, 0), Z), relation("screwed", "stud", "nut", (0.2, 0, 30), Z)]
    space = relative_space("stud", stud)
    assert space.sdof is SDof.ROT and not space.locked and np.allclose(space.directions, [Z])


def test_sampling_never_loses_a_line_that_the_lattice_misses():
    # An axis not on any lattice point nor a world axis.
    axis = np.array([0.3, 0.5, 0.81])
    axis /= np.linalg.norm(axis)
    space = relative_space("p", [relation("concentric", "p", "q", (0, 0, 0), axis)], n_directions=12)
    assert space.sdof is SDof.LIN
    assert np.max(np.abs(space.directions @ axis)) == pytest.approx(1.0)


def test_fibonacci_sphere_is_uniform_enough():
    d = fibonacci_sphere(500)
    assert abs(d.mean(axis=0)).max() < 0.01
