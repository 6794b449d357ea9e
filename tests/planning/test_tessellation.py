"""Tessellation noise must not block a motion along which the exact geometry slides.

A pin in a bushing of the same radius, both facetted with different segment counts, overlap
at rest by the facets' mismatch (issue 12: the shear mold's guide pin and bushing). Pulled
along its axis the pin leaves; pushed sideways it meets the bushing wall.
"""

import numpy as np
import pytest
import trimesh

from glare.model import Assembly, Part, Relation, RelationalModel, RelationType
from glare.planning import plan
from glare.geometry.sampling import chord_error
from glare.geometry.sweep import CollisionWorld

RADIUS = 13.0


def _part(name, mesh: trimesh.Trimesh) -> Part:
    return Part(name, mesh.vertices, mesh.faces)


def _pin_in_bushing(pin_sections: int = 72, bushing_sections: int = 61) -> Assembly:
    """A pin r 13, z -60..40, through a bushing r 13..25, z -38..0, on nothing else."""
    pin = trimesh.creation.cylinder(RADIUS, 100.0, sections=pin_sections)
    pin.apply_translation((0.0, 0.0, -10.0))
    bushing = trimesh.creation.annulus(RADIUS, 25.0, 38.0, sections=bushing_sections)
    bushing.apply_translation((0.0, 0.0, -19.0))
    return Assembly("pin_in_bushing", (_part("pin", pin), _part("bushing", bushing)))


def test_chord_error_of_a_regular_cylinder_is_its_sagitta():
    for sections in (12, 32, 64):
        mesh = trimesh.creation.cylinder(10.0, 30.0, sections=sections)
        assert chord_error(mesh) == pytest.approx(10.0 * (1.0 - np.cos(np.pi / sections)), rel=1e-6)


def test_chord_error_of_a_box_is_zero():
    assert chord_error(trimesh.creation.box((10.0, 20.0, 30.0))) == 0.0


def test_facet_mismatch_overlaps_at_rest():
    """The fixture does what it claims: the two meshes interpenetrate at rest."""
    world = CollisionWorld(_pin_in_bushing())
    assert world.is_interfering("pin", "bushing")


@pytest.mark.parametrize("tilt", [0.0, 2e-5, 5e-5])
def test_pin_slides_out_of_its_bushing_along_a_fitted_axis(tilt):
    """An axis fitted to a mesh is off by some 1e-5 rad; the pin still slides out along it."""
    world = CollisionWorld(_pin_in_bushing())
    for sign in (1.0, -1.0):
        d = np.array([tilt, 0.0, sign])
        d /= np.linalg.norm(d)
        assert world.sweep("bushing", d, ["pin"]).free, (tilt, sign)
        assert world.sweep("pin", -d, ["bushing"]).free, (tilt, sign)


@pytest.mark.parametrize("direction", [(1, 0, 0), (0, -1, 0), (0.7071, 0.7071, 0.0), (0.6, 0.0, 0.8)])
def test_pin_pushed_sideways_hits_the_bushing_wall(direction):
    world = CollisionWorld(_pin_in_bushing())
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    assert not world.sweep("pin", d, ["bushing"]).free
    assert not world.sweep("bushing", d, ["pin"]).free


def test_pin_in_bushing_is_taken_apart_along_the_axis():
    assembly = _pin_in_bushing()
    result = plan(assembly, RelationalModel())
    assert result.success
    first = result.steps[0]
    assert abs(first.direction[2]) == pytest.approx(1.0, abs=1e-4), first.direction


def test_tilted_concentric_relation_still_lets_the_pin_out_strictly():
    """The relation's axis is 5e-5 rad off (as fitted to facets); strict planning trusts it."""
    assembly = _pin_in_bushing()
    axis = np.array([5e-5, 0.0, 1.0])
    relation = Relation(RelationType.CONCENTRIC, ("pin", "bushing"), (0.0, 0.0, -19.0), axis / np.linalg.norm(axis))
    result = plan(assembly, RelationalModel((relation,)), fallback=False)
    assert result.success, result.unremoved
    assert all(abs(s.direction @ axis) / np.linalg.norm(axis) > 0.999 for s in result.steps[:1])


def test_exact_pin_in_exact_bushing_with_aligned_facets_slides_with_a_tilt():
    """Same segment count, aligned: apart at rest by float noise only, in contact within the
    chord error; a tilted slide must not be read as a collision."""
    world = CollisionWorld(_pin_in_bushing(64, 64))
    assert frozenset(("pin", "bushing")) in world.allowance
    d = np.array([4e-5, 0.0, 1.0])
    assert world.sweep("bushing", d / np.linalg.norm(d), ["pin"]).free
    assert not world.sweep("bushing", np.array([1.0, 0.0, 0.0]), ["pin"]).free


def test_planner_takes_apart_what_a_six_direction_sweep_does():
    """A plain sweep over ±x, ±y, ±z with the planner's own collision test takes these
    assemblies apart; so must the planner, whatever its relations say."""
    from glare import examples

    for assembly in (_pin_in_bushing(), examples.load("peg_in_hole"), examples.load("stack")):
        world = CollisionWorld(assembly)
        state = set(assembly.names)
        axes = np.vstack([np.eye(3), -np.eye(3)])
        progress = True
        while state and progress:
            progress = False
            for name in sorted(state):
                if any(world.sweep(name, d, state).free for d in axes):
                    state.discard(name)
                    progress = True
                    break
        assert not state, (assembly.name, state)  # the premise: six directions take it apart
        # Wrong relations: every pair in planar contact with normal +x, as if stacked along x.
        wrong = RelationalModel(tuple(
            Relation(RelationType.CONGRUENT, (a, b), assembly.part(a).mesh.centroid, (1.0, 0.0, 0.0))
            for i, a in enumerate(assembly.names) for b in assembly.names[i + 1:]))
        assert plan(assembly, wrong).success, assembly.name
