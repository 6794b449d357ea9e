"""Modules: fastened parts found in the relation graph, moved as one unit where that saves robot time."""

import numpy as np
import pytest

import glare
from glare.generate import Builder
from glare.generate.families.gravity import gravity
from glare.geometry.sweep import CollisionWorld
from glare.model import Region, Relation, RelationType
from glare.optimization import sequence_cost
from glare.planning.groups import fastened_modules
from glare.planning.modules import module_moves
from glare.verify import validate

UP = np.array([0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def cartridge():
    """A bearing cartridge bolted into a frame on a base; truth module (cartridge, bearing, shaft)."""
    b = Builder("gravity", 0, np.random.default_rng(0))
    gravity(b, 10, designs=("cartridge",))
    gen = b.build("cartridge-0")
    assert gen.modules == (("cartridge", "bearing", "shaft"),)
    return gen


def _axial(kind, a, b, clearance, radius=5.0):
    return Relation(kind, (a, b), (0, 0, 0), (0, 0, 1), clearance=clearance, region=Region(radius=radius))


def test_threads_and_fits_without_clearance_fasten_and_clearance_holes_do_not():
    relations = [
        _axial(RelationType.SCREWED, "bolt", "frame", 0.0),
        _axial(RelationType.CONCENTRIC, "bearing", "housing", 0.0),  # drawn at nominal size
        _axial(RelationType.CONCENTRIC, "bolt", "housing", 0.5),  # an M10 clearance hole
        Relation(RelationType.CONGRUENT, ("housing", "frame"), (0, 0, 0), (0, 0, 1)),
        _axial(RelationType.CONCENTRIC, "pin", "lever", 0.0, radius=float("nan")),  # size unknown: no grip
    ]
    parts = ["bolt", "frame", "bearing", "housing", "pin", "lever", "base"]
    assert fastened_modules(relations, [], parts) == [("bearing", "housing"), ("bolt", "frame")]
    # Overlapping at rest (a press fit) fastens too.
    assert fastened_modules(relations, [("pin", "lever")], parts)[-1] == ("lever", "pin")
    # The whole assembly in one piece is no module.
    assert fastened_modules(relations, [("housing", "frame"), ("base", "frame"), ("pin", "lever"), ("lever", "base")],
                            parts) == []


def test_the_cartridge_leaves_in_one_piece_after_its_bolts_and_comes_apart_in_its_subplan(cartridge):
    assembly = cartridge.assembly()
    # Without grasps: with them the move is refused (the next test says why).
    single = glare.run(assembly, glare.RunOptions(up=cartridge.up, grasps=False), relations=cartridge.relations)
    grouped = glare.run(assembly, glare.RunOptions(groups=True, modules=True, up=cartridge.up, grasps=False),
                        relations=cartridge.relations)

    (unit,) = [s for s in grouped.plan.steps if s.is_group]
    assert set(unit.parts) == {"cartridge", "bearing", "shaft"}
    assert unit.vector @ UP > 0.99  # out of the frame's seat upwards, not sideways
    order = [s.part for s in grouped.plan.steps]
    # The bolts that join the module to the frame are twisted out before it moves.
    for k in range(4):
        bolt = grouped.plan.steps[order.index(f"bolt_c{k}")]
        assert order.index(f"bolt_c{k}") < order.index(unit.part)
        assert [p.type.value for p in bolt.primitives][0] == "twist"
    # Once out, the module comes apart on its own, the shaft first (it hangs in the bearing).
    assert unit.subplan is not None and unit.subplan.success
    assert [s.part for s in unit.subplan.steps] == ["shaft", "bearing", "cartridge"]
    assert validate(assembly, grouped.final).valid
    # It was kept because it is cheaper for the cell, and the plan says by how much.
    before = sequence_cost(single.plan, assembly=assembly).total_s
    after = sequence_cost(grouped.plan, assembly=assembly).total_s
    assert after < before
    (note,) = [w for w in grouped.plan.warnings if w.startswith("module ")]
    assert "bearing, cartridge, shaft leaves as one unit" in note and f"{before:.1f} s" in note


def test_a_module_move_holds_each_step_it_delays_again_with_the_module_in_place(cartridge):
    # The plan takes the shaft out before the last bolt: with the shaft in place, the nut
    # runner's socket on bolt_c0 meets it. Moving the module in one piece after the bolts would
    # keep the shaft there, so that round is refused and every grasp stays one the independent
    # checker accepts (it used to keep the grasp found without the shaft, which it rejected).
    assembly = cartridge.assembly()
    grouped = glare.run(assembly, glare.RunOptions(groups=True, modules=True, up=cartridge.up),
                        relations=cartridge.relations)
    order = [s.part for s in grouped.final.steps]
    assert order.index("shaft") < order.index("bolt_c0")
    assert not any(s.is_group and "shaft" in s.parts for s in grouped.final.steps)
    report = validate(assembly, grouped.final)
    assert report.valid and report.checks["grasps"]["checked"] >= 4


def test_a_module_move_is_kept_only_where_the_cost_says_it_pays(cartridge):
    assembly = cartridge.assembly()
    planned = glare.plan(assembly, cartridge.relations, up=UP)
    world = CollisionWorld(assembly)
    assert not any(s.is_group for s in planned.steps)
    # A cost that rewards fewer steps keeps the module move; one that punishes it does not.
    moved = module_moves(planned, assembly, cartridge.relations, world, lambda p: len(p.steps), up=UP)
    kept = module_moves(planned, assembly, cartridge.relations, world, lambda p: -len(p.steps), up=UP)
    assert [set(s.parts) for s in moved.steps if s.is_group] == [{"cartridge", "bearing", "shaft"}]
    assert kept == planned
    assert validate(assembly, moved).valid
