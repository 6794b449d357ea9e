"""The gravity stability rule, the stable assembly order, and the physics cross-check.

Each case is built so that the answer is plain from the geometry: a centred box rests, an
overhanging one tips, a plank needs both posts, a pin in a horizontal bore is caught, one
in a vertical through-bore falls. The cross-check runs the same states in MuJoCo (extra
``sim``): a part the rule holds moves less than 1 mm in 1 s, one it does not moves more.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from glare.io.plan_json import plan_from_dict, plan_to_dict
from glare.model import Assembly, Plan, RelationalModel, Step
from glare.optimization import optimize
from glare.planning.stability import StabilityChecker, check_order, stable_order
from glare.verify import validate

from .conftest import box, part

UP = (0.0, 0.0, 1.0)


def checker(assembly: Assembly, relations: RelationalModel | None = None, **kw) -> StabilityChecker:
    return StabilityChecker(assembly, relations or RelationalModel(), up=UP, **kw)


def plate_and_box(dx: float) -> Assembly:
    """A 40×40×20 box on a 20×20 post standing on a floor, its centre `dx` from the post's centre."""
    return Assembly("post", (box("floor", (-200, -200, -10), (200, 200, 0)), box("post", (-10, -10, 0), (10, 10, 50)),
                             box("box", (dx - 20, -20, 50), (dx + 20, 20, 70))))


def plank(posts: int) -> Assembly:
    """A 200×20×10 plank on posts near its ends (one post: only the left end)."""
    parts = [box("floor", (-300, -100, -10), (300, 100, 0)), box("post_0", (-100, -10, 0), (-80, 10, 40))]
    if posts == 2:
        parts.append(box("post_1", (80, -10, 0), (100, 10, 40)))
    parts.append(box("plank", (-100, -10, 40), (100, 10, 50)))
    return Assembly("plank", tuple(parts))


def pin_in_bore(axis: str, head: bool = False) -> Assembly:
    """A block with a through-bore r 5 along `axis` and a pin r 4.9 in it (with a head on top for z)."""
    block = trimesh.creation.box(extents=(40, 40, 40))
    block.apply_translation((0, 0, 20))
    turn = {"x": trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)), "z": np.eye(4)}[axis]
    bore = trimesh.creation.cylinder(radius=5, height=60, sections=64, transform=turn)
    bore.apply_translation((0, 0, 20))
    block = block.difference(bore, engine="manifold")
    pin = trimesh.creation.cylinder(radius=4.9, height=40, sections=64, transform=turn)
    pin.apply_translation((0, 0, 20))
    if head:
        cap = trimesh.creation.cylinder(radius=8, height=4, sections=64)
        cap.apply_translation((0, 0, 42))
        pin = pin.union(cap, engine="manifold")
    return Assembly("pin", (part("block", block), part("pin", pin)))


def test_a_centred_box_rests_on_its_post_and_an_overhanging_one_does_not():
    centred = checker(plate_and_box(0.0)).support(("box",), {"floor", "post", "box"})
    assert (centred.how, centred.by) == ("supported", ("post",))
    # The centre of mass 15 mm beyond the post's edge: the contact square does not hold it.
    over = checker(plate_and_box(25.0)).support(("box",), {"floor", "post", "box"})
    assert over.how == "unheld"


def test_a_plank_needs_both_posts():
    two = checker(plank(2)).support(("plank",), {"floor", "post_0", "post_1", "plank"})
    assert (two.how, two.by) == ("supported", ("post_0", "post_1"))
    assert checker(plank(2)).support(("plank",), {"floor", "post_0", "plank"}).how == "unheld"
    assert checker(plank(1)).support(("plank",), {"floor", "post_0", "plank"}).how == "unheld"


def test_a_pin_in_a_horizontal_bore_is_captured_and_in_a_vertical_one_falls_unless_headed():
    across = checker(pin_in_bore("x")).support(("pin",), {"block", "pin"})
    assert (across.how, across.by) == ("captured", ("block",))
    assert checker(pin_in_bore("z")).support(("pin",), {"block", "pin"}).how == "unheld"
    headed = checker(pin_in_bore("z", head=True)).support(("pin",), {"block", "pin"})
    assert (headed.how, headed.by) == ("supported", ("block",))


def test_a_screwed_part_is_fastened_and_a_press_fit_too(screw_in_block):
    assembly, relations = screw_in_block
    held = checker(assembly, relations).support(("screw",), {"block", "screw"})
    assert (held.how, held.by) == ("fastened", ("block",))
    pressed = checker(pin_in_bore("x"), interfering=[("pin", "block")]).support(("pin",), {"block", "pin"})
    assert (pressed.how, pressed.by) == ("fastened", ("block",))


def test_the_fixture_and_a_part_with_nothing_under_it():
    c = checker(plank(2))
    assert c.support(("post_0",), {"post_0"}, fixture="post_0").how == "fixture"
    assert c.support(("post_0",), {"post_0"}).how == "unheld"


def _trap_plan(assembly: Assembly) -> Plan:
    """post_1 slides out sideways first, then the plank lifts, post_0, the floor: reversed, the
    plank is placed on post_0 alone and post_1 pushed under it afterwards."""
    steps = [Step(0, "post_1", 0, "free", (1, 0, 0), 250.0), Step(1, "plank", 1, "free", (0, 0, 1), 60.0),
             Step(2, "post_0", 2, "free", (0, 0, 1), 60.0, after=("plank",)),
             Step(3, "floor", 3, "free", (0, 0, -1), 60.0, after=("post_0", "post_1"))]
    steps = [Step(**{**{f: getattr(s, f) for f in ("index", "part", "level", "sdof", "direction", "distance",
                                                    "after")}, "position": assembly.part(s.part).mesh.centroid})
             for s in steps]
    return Plan("plank", "", tuple(assembly.names), True, tuple(steps))


def test_the_planned_order_puts_the_plank_on_one_post_and_the_stable_order_waits_for_both():
    assembly = plank(2)
    c = checker(assembly)
    as_planned = check_order(_trap_plan(assembly), c)
    assert as_planned.fixture == "floor"
    assert as_planned.step("plank").support == "unheld"
    # The plank is held by hand from its placing until post_1 arrives under it.
    assert as_planned.step("plank").hold == ("plank",) and as_planned.step("post_1").hold == ()
    stable = stable_order(_trap_plan(assembly), c)
    assert stable.assembly_order == ["floor", "post_0", "post_1", "plank"]
    assert stable.holds == []
    assert stable.step("plank").held_by == ("post_0", "post_1")
    assert validate(assembly, stable).valid
    # The optimiser keeps what holds a part before it, so its order stays stable.
    best = check_order(optimize(stable, assembly), c)
    assert best.holds == [] and best.assembly_order.index("plank") == 3
    assert validate(assembly, best).valid


def test_a_plan_without_after_records_is_reordered_by_sweeps():
    """Without `after` records only the level rule is known, which freezes the order; the
    stable order then places each step where its own path is free of the parts placed."""
    assembly = plank(2)
    bare = _trap_plan(assembly)
    bare = Plan(bare.assembly_name, "", bare.parts, True, tuple(Step(**{
        f: getattr(s, f) for f in ("index", "part", "level", "sdof", "direction", "distance", "position")})
        for s in bare.steps))
    c = checker(assembly)
    assert check_order(bare, c).holds
    stable = stable_order(bare, c)
    assert stable.assembly_order == ["floor", "post_0", "post_1", "plank"] and stable.holds == []
    assert validate(assembly, stable).valid
    # Its levels now give each step a state of its own, so the optimiser keeps that order.
    best = check_order(optimize(stable, assembly), c)
    assert best.assembly_order == stable.assembly_order and validate(assembly, best).valid


def test_stability_survives_the_plan_file():
    assembly = plank(2)
    stable = stable_order(_trap_plan(assembly), checker(assembly))
    back = plan_from_dict(plan_to_dict(stable), assembly)
    assert back.up == UP and back.fixture == "floor"
    assert [(s.support, s.held_by, s.hold) for s in back.steps] == [(s.support, s.held_by, s.hold) for s in stable.steps]
    as_planned = check_order(_trap_plan(assembly), checker(assembly))
    assert plan_to_dict(as_planned)["stability"]["holds"] == [1]


def test_the_pipeline_marks_a_shaft_that_would_fall_through_its_bearings():
    from glare.pipeline import RunOptions, run

    # Without grasps: with them the bearings, which no hand reaches in their bores, wait
    # until the housing is lifted off them (tests/cell covers that order).
    result = run("example:shaft_bearings", RunOptions(optimize=True, grasps=False))
    final = result.final
    assert final.fixture == "housing"
    # The plain shaft sticks out below the housing and slides through the bores: nothing holds it.
    assert final.step("shaft").support == "unheld" and sorted({p for s in final.steps for p in s.hold}) == ["shaft"]
    # Everything else sits on what is under it, which is placed first.
    order = final.assembly_order
    for s in final.steps:
        assert all(order.index(h) < order.index(s.part) for h in s.held_by)
    assert result.valid


# -- the cross-check with a physics engine (extra `sim`) ---------------------------------------

CASES = [
    ("centred box on a post", plate_and_box(0.0), {"floor", "post"}, "box"),
    ("box 15 mm past the post's edge", plate_and_box(25.0), {"floor", "post"}, "box"),
    ("box 8 mm inside the post's edge", plate_and_box(2.0), {"floor", "post"}, "box"),
    ("plank on two posts", plank(2), {"floor", "post_0", "post_1"}, "plank"),
    ("plank on one post", plank(1), {"floor", "post_0"}, "plank"),
]


@pytest.mark.parametrize("name, assembly, fixed, moving", CASES, ids=[c[0] for c in CASES])
def test_physics_agrees_with_the_rule(name, assembly, fixed, moving):
    pytest.importorskip("mujoco", reason="the physics cross-check needs the sim extra: pip install -e '.[sim]'")
    from glare.verify.physics import settle

    held = checker(assembly).support((moving,), fixed | {moving}).held
    moved = settle(assembly, sorted(fixed), [moving], seconds=1.0, up=UP)[moving]
    if held:
        assert moved < 1.0, f"{name}: the rule holds it, yet it moved {moved:.2f} mm"
    else:
        assert moved > 1.0, f"{name}: the rule lets it fall, yet it moved only {moved:.3f} mm"
