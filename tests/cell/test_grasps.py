"""Grasps and gripper-aware removal (issue 21), on geometry built here."""

from dataclasses import replace

import numpy as np
import pytest
import trimesh

from glare.cell.grasps import Holder, grasp_candidates, hexagon, key_grasp, socket_grasp
from glare.cell.tools import Cell, default_cell
from glare.geometry.sweep import CollisionWorld
from glare.model import Assembly, Grasp, Part, Plan, Step
from glare.model.hand import ToolKind
from glare.model.relation import RelationalModel
from glare.planning import plan
from glare.verify import validate


def _box(name, size, at) -> Part:
    mesh = trimesh.creation.box(size)
    mesh.apply_translation(at)
    return Part(name, mesh.vertices, mesh.faces)


def _pocket(name, outer, inner, depth) -> Part:
    """A block `outer` (x, y, z) from z = 0 up, with a pocket `inner` (x, y) `depth` deep in its top."""
    block = trimesh.creation.box(outer)
    block.apply_translation((0, 0, outer[2] / 2))
    cut = trimesh.creation.box((inner[0], inner[1], depth + 1.0))
    cut.apply_translation((0, 0, outer[2] - depth + (depth + 1.0) / 2))
    mesh = block.difference(cut, engine="manifold")
    return Part(name, mesh.vertices, mesh.faces)


def _plan(parts, cell=None):
    assembly = Assembly("t", tuple(parts))
    return plan(assembly, RelationalModel(), cell=default_cell() if cell is None else cell)


def test_narrow_gap_neighbour_leaves_first():
    # "a" is 30 mm across x and 120 mm along y (wider than the stroke): only its x faces can be
    # pinched, and "b" stands 2 mm off one of them, so the fingers need "b" gone first.
    # Without grasps both leave in the first round, "a" first by name.
    base = _box("base", (300, 300, 10), (0, 0, -5))
    a = _box("a", (30, 120, 30), (0, 0, 15))
    b = _box("b", (30, 30, 30), (32, 0, 15))
    bare = plan(Assembly("t", (base, a, b)), RelationalModel())
    assert [s.part for s in bare.steps][:2] == ["a", "b"]
    result = _plan([base, a, b], cell=default_cell().without("suction"))
    order = [s.part for s in result.steps]
    assert order.index("b") < order.index("a")
    step = result.step("a")
    assert step.grasp is not None and step.grasp.kind is ToolKind.PARALLEL
    assert step.level > result.step("b").level
    # The jaws close along x: across the faces "b" stood beside.
    assert abs(step.grasp.pose[:3, 1] @ [1, 0, 0]) == pytest.approx(1.0, abs=1e-6)


def test_block_in_pocket_is_pinched_above_the_rim():
    tray = _pocket("tray", (120, 120, 30), (40.4, 40.4), 20.0)
    block = _box("block", (40, 40, 30), (0, 0, 25))  # sits on the pocket floor, 10 mm above the rim
    result = _plan([tray, block], cell=default_cell().without("suction"))
    step = result.step("block")
    assert result.steps[0].part == "block"
    grasp = step.grasp
    assert grasp is not None and grasp.kind is ToolKind.PARALLEL
    # The pads touch the block above the rim (z = 30) and nowhere below it.
    gripper = default_cell().gripper
    pad_low = grasp.pose[:3, 3][2] - gripper.pad_length / 2
    assert pad_low >= 30.0 - 1e-6
    assert np.all(grasp.contacts[:, 2] > 30.0)


def test_wide_plate_is_lifted_by_suction_or_reported():
    base = _box("base", (300, 300, 20), (0, 0, 10))
    plate = _box("plate", (200, 150, 4), (0, 0, 22))
    result = _plan([base, plate])
    grasp = result.step("plate").grasp
    assert grasp is not None and grasp.tool == "suction" and grasp.kind is ToolKind.SUCTION
    assert grasp.approach @ [0, 0, 1] == pytest.approx(-1.0)
    assert grasp.contacts[0][2] == pytest.approx(24.0)
    no_cup = _plan([base, plate], cell=default_cell().without("suction"))
    step = no_cup.step("plate")
    assert step.grasp is None
    assert step.grasp_reason.startswith("no grasp")
    # Across x and y it is wider than the stroke; across its 4 mm the fingers meet the base.
    assert "fingers hit base" in step.grasp_reason
    assert no_cup.success and no_cup.executable is False


def test_finger_hitting_a_neighbour_along_the_removal_is_rejected():
    # A cube leaves along +x; a post stands beside its path, 5 mm off the side the cube's
    # +y face sweeps. A grasp from above that closes across y puts a finger on that face,
    # and the finger would sweep into the post on the way out.
    base = _box("base", (400, 400, 10), (0, 0, -5))
    cube = _box("cube", (30, 30, 30), (0, 0, 15))
    post = _box("post", (20, 20, 60), (80, 30, 30))
    assembly = Assembly("t", (base, cube, post))
    cell = default_cell().without("suction")
    holder = Holder(assembly, cell, CollisionWorld(assembly))
    across_y = [g for g in grasp_candidates(cube, cell).grasps
                if abs(g.pose[:3, 1] @ [0, 1, 0]) > 0.99 and g.approach @ [0, 0, 1] < -0.99]
    assert across_y
    d = np.array([1.0, 0.0, 0.0])
    assert all(holder.blocking(g, ("cube",), d, assembly.names) == ("post",) for g in across_y)
    # Without the post the same grasps are clear: only the removal sweep met it.
    assert all(holder.blocking(g, ("cube",), d, ["base", "cube"]) == () for g in across_y)
    hold = holder.hold(("cube",), d, assembly.names)
    assert hold.grasp is not None and holder.blocking(hold.grasp, ("cube",), d, assembly.names) == ()
    assert not any(hold.grasp is g for g in across_y)


def test_glare_plan_exits_3_for_a_plan_no_cell_can_run(tmp_path, capsys):
    from importlib import resources

    from glare.cli import main
    from glare.io import read_plan

    folder = tmp_path / "plate"
    folder.mkdir()
    for part in (_box("base", (300, 300, 20), (0, 0, 10)), _box("plate", (200, 150, 4), (0, 0, 22))):
        part.mesh.export(folder / f"{part.name}.stl")
    text = resources.files("glare").joinpath("optimization", "robot.toml").read_text()
    no_cup = tmp_path / "no_cup.toml"
    no_cup.write_text(text.replace('kind = "suction"\n', ""))  # the cup keeps its times, loses its hand
    out = tmp_path / "p.json"
    assert main(["plan", str(folder), "--robot", str(no_cup), "-o", str(out)]) == 3
    assert "no grasp for plate: fingers hit base" in " ".join(capsys.readouterr().out.split())
    plan = read_plan(out)
    assert plan.success and plan.executable is False and plan.step("plate").grasp is None
    assert main(["plan", str(folder), "-o", str(out)]) == 0
    assert read_plan(out).step("plate").grasp.tool == "suction"
    assert main(["validate", str(folder), str(out)]) == 0  # the checker replays the cup too
    assert main(["plan", str(folder), "--robot", str(no_cup), "--no-grasps", "-o", str(out)]) == 0
    assert read_plan(out).executable is None
    assert main(["validate", str(folder), str(out)]) == 0


def test_twist_steps_keep_a_driving_tool_and_groups_get_a_grasp_on_the_unit():
    from glare import examples

    bolted = plan(examples.load("bolted_plate"), examples.truth("bolted_plate"), cell=default_cell())
    twists = [s for s in bolted.steps if any(p.type == "twist" for p in s.primitives)]
    assert len(twists) == 4
    for step in twists:
        # A hexagon head takes the socket, any other head the screwdriver's bit.
        has_hexagon = hexagon(examples.load("bolted_plate").part(step.part)) is not None
        kind = ToolKind.SOCKET if has_hexagon else ToolKind.SCREWDRIVER
        assert step.grasp.kind is kind and step.grasp.tool == kind.value
        # The tool comes down onto the head along the screw's axis, against the way it leaves.
        assert step.grasp.approach @ np.asarray(step.direction) == pytest.approx(-1.0)
    assert validate(examples.load("bolted_plate"), bolted).valid
    without = plan(examples.load("bolted_plate"), examples.truth("bolted_plate"),
                   cell=default_cell().without("socket"))
    # Without the runner, no hexagon head is turned by the screwdriver: the round bit turns
    # no hexagon.
    heads = {t.part for t in twists if hexagon(examples.load("bolted_plate").part(t.part)) is not None}
    assert heads
    for s in without.steps:
        turned = any(p.type == "twist" for p in s.primitives)
        assert not (s.part in heads and turned and s.grasp is not None and s.grasp.kind is ToolKind.SCREWDRIVER)
    # Nor is the base twisted off its four screws (it turns about none of their axes): the
    # screws still come first, and without a tool for them the plan is not executable.
    assert [s.part for s in without.steps[:4]] == [t.part for t in twists] and not without.executable
    assert bolted.executable
    links = plan(examples.load("interlocked"), RelationalModel(), groups=True, cell=default_cell())
    unit = next(s for s in links.steps if s.is_group)
    assert unit.grasp is not None and links.executable
    # The hand holds the unit by its lead part: the contacts lie on that part's surface.
    lead = examples.load("interlocked").part(unit.part).mesh
    assert np.abs(lead.nearest.signed_distance(unit.grasp.contacts)).max() < 1e-3 * lead.scale


def _hull_part(name, vertices) -> Part:
    mesh = trimesh.convex.convex_hull(np.asarray(vertices, dtype=np.float64))
    return Part(name, mesh.vertices, mesh.faces)


def test_flat_pads_do_not_claim_the_middle_of_tapered_faces():
    # A block whose y faces lean 12 degrees inwards towards the top (within the friction cone
    # of mu 0.4): closed flat pads would touch only the bottom edges, so no grasp may put its
    # contacts in the faces' middles, off the part.
    slope = np.tan(np.radians(12.0))
    h = 30.0
    corners = [[x, sy * (20.0 - slope * z), z] for x in (-15.0, 15.0) for sy in (-1.0, 1.0) for z in (0.0, h)]
    wedge = _hull_part("wedge", corners)
    base = _box("base", (200, 200, 10), (0, 0, -5))
    assembly = Assembly("t", (base, wedge))
    world = CollisionWorld(assembly)
    holder = Holder(assembly, default_cell().without("suction"), world)
    grasps = holder.candidates("wedge").grasps
    raw = grasp_candidates(wedge, default_cell().without("suction")).grasps
    assert len(grasps) < len(raw)  # the tapered pair offered some, and they are gone
    for g in grasps:
        _, distance, _ = wedge.mesh.nearest.on_surface(g.contacts)
        assert distance.max() < 1e-3 * wedge.diagonal


def test_a_bit_finds_no_drive_in_a_bore_wider_than_itself():
    # A nut-like ring (bore 14 mm) twisted off its axis: the 6 mm bit sits in the bore's
    # empty middle and drives nothing, so there is no screwdriver grasp, with the reason.
    ring = trimesh.creation.annulus(r_min=7.0, r_max=12.0, height=8.0)
    ring.apply_translation((0, 0, 4.0))
    nut = Part("nut", ring.vertices, ring.faces)
    base = _box("base", (200, 200, 10), (0, 0, -5))
    assembly = Assembly("t", (base, nut))
    holder = Holder(assembly, default_cell(), CollisionWorld(assembly))
    held = holder.hold(("nut",), (0, 0, 1), {"base", "nut"}, twist=True)
    assert held.grasp is None and "finds no drive" in held.reason
    # A screw head with a 6.1 mm drive takes the bit.
    head = trimesh.creation.annulus(r_min=3.05, r_max=5.0, height=4.0)
    head.apply_translation((0, 0, 12.0))
    shank = trimesh.creation.cylinder(radius=3.0, height=10.0)
    shank.apply_translation((0, 0, 5.0))
    screw = Part("screw", *_union(head, shank))
    assembly = Assembly("t", (base, screw))
    holder = Holder(assembly, default_cell(), CollisionWorld(assembly))
    held = holder.hold(("screw",), (0, 0, 1), {"base", "screw"}, twist=True)
    assert held.grasp is not None and held.grasp.kind is ToolKind.SCREWDRIVER


def _union(a, b):
    mesh = a.union(b, engine="manifold")
    return mesh.vertices, mesh.faces


# -- the socket (nut runner) ---------------------------------------------------------------


def _nut_on_bolt(*extra: Part, nut_height=6.5, across_flats=13.0, bolt_above=4.0) -> Assembly:
    """An M8 hexagon nut (13 mm across flats) on a bolt through a 10 mm plate, its round head below."""
    plate = trimesh.creation.box((100, 100, 10))
    plate.apply_translation((0, 0, 5))
    hole = trimesh.creation.cylinder(radius=4.0, height=30, sections=48)
    plate = plate.difference(hole, engine="manifold")
    shaft = trimesh.creation.cylinder(radius=4.0, height=15 + nut_height + bolt_above, sections=48)
    shaft.apply_translation((0, 0, -5 + (15 + nut_height + bolt_above) / 2))
    head = trimesh.creation.cylinder(radius=7.0, height=5.0, sections=48)
    head.apply_translation((0, 0, -2.5))
    bolt = shaft.union(head, engine="manifold")
    nut = trimesh.creation.cylinder(radius=across_flats / np.sqrt(3.0), height=nut_height, sections=6)
    nut = nut.difference(trimesh.creation.cylinder(radius=4.0, height=2 * nut_height, sections=48), engine="manifold")
    nut.apply_translation((0, 0, 10 + nut_height / 2))
    parts = [Part("plate", plate.vertices, plate.faces), Part("bolt", bolt.vertices, bolt.faces),
             Part("nut", nut.vertices, nut.faces)]
    return Assembly("nut", tuple(parts) + extra)


def _socket_only():
    return default_cell().without("parallel").without("suction").without("screwdriver")


def test_a_hexagon_nut_is_found_with_its_axis_and_flats():
    found = hexagon(_nut_on_bolt().part("nut"))
    assert found is not None
    assert abs(found.axis @ [0, 0, 1]) == pytest.approx(1.0, abs=1e-6)
    assert found.across_flats == pytest.approx(13.0, abs=1e-6)
    assert sorted(abs(x) for x in found.span) == pytest.approx([10.0, 16.5], abs=1e-6)
    # A round part has none, and neither has a plain block (four sides, not six).
    assert hexagon(_nut_on_bolt().part("bolt")) is None
    assert hexagon(_box("block", (13, 13, 6), (0, 0, 0))) is None


def test_a_nut_on_a_bolt_gets_a_socket_the_checker_accepts():
    assembly = _nut_on_bolt()
    result = plan(assembly, RelationalModel(), cell=_socket_only())
    step = result.step("nut")
    assert result.steps[0].part == "nut"
    grasp = step.grasp
    assert grasp is not None and grasp.kind is ToolKind.SOCKET and grasp.tool == "socket"
    assert grasp.width == pytest.approx(13.0)  # the rack's 13 mm socket
    assert grasp.approach @ [0, 0, 1] == pytest.approx(-1.0)  # slides on from above, where the nut goes
    # Its mouth stays off the plate; the bolt end (4 mm above the nut) fits inside the socket.
    assert 10.0 < grasp.pose[2, 3] < 16.5
    report = validate(assembly, result)
    assert not [f for f in report.failures if f.reason == "grasp"], report
    assert report.checks["grasps"]["checked"] >= 1


def test_a_twisted_nut_takes_the_socket_before_the_screwdriver():
    assembly = _nut_on_bolt()
    world = CollisionWorld(assembly)
    holder = Holder(assembly, default_cell(), world)
    hold = holder.hold(["nut"], [0, 0, 1], assembly.names, twist=True)
    assert hold.grasp is not None and hold.grasp.kind is ToolKind.SOCKET
    # Without the runner the bit finds no drive in the nut's bore.
    no_socket = Holder(assembly, default_cell().without("socket"), world)
    hold = no_socket.hold(["nut"], [0, 0, 1], assembly.names, twist=True)
    assert hold.grasp is None and "does not turn nut's hexagon head" in hold.reason


def test_no_socket_for_a_nut_too_deep_on_its_bolt_or_off_the_rack():
    # A bolt end standing 45 mm out of the nut reaches the drive behind the 40 mm socket.
    long_bolt = _nut_on_bolt(bolt_above=45.0)
    hold = Holder(long_bolt, _socket_only(), CollisionWorld(long_bolt)).hold(["nut"], [0, 0, 1], long_bolt.names)
    assert hold.grasp is None and "bolt" in hold.blockers
    # 13.6 mm across flats: the 13 mm socket is too small, the 14 mm one too loose.
    odd = _nut_on_bolt(across_flats=13.6)
    hold = Holder(odd, _socket_only(), CollisionWorld(odd)).hold(["nut"], [0, 0, 1], odd.names, twist=True)
    assert hold.grasp is None and "no socket" in hold.reason


def test_a_socket_beside_a_wall_is_refused_by_planner_and_checker():
    # A wall 1 mm off one of the nut's corners: inside the socket's wall.
    wall = _box("wall", (4, 40, 20), (13.0 / np.sqrt(3.0) + 1.0 + 2.0, 0, 20))
    assembly = _nut_on_bolt(wall)
    runner = default_cell().socket
    grasp = socket_grasp(assembly.part("nut"), runner, np.array([0.0, 0.0, 1.0]))
    assert isinstance(grasp, Grasp)
    hold = Holder(assembly, _socket_only(), CollisionWorld(assembly)).hold(["nut"], [0, 0, 1], assembly.names)
    assert hold.grasp is None and "wall" in hold.blockers and "socket" in hold.reason
    steps = [Step(index=0, part="nut", level=0, sdof="free", direction=(0.0, 0.0, 1.0), distance=200.0, grasp=grasp)]
    forced = Plan("nut", "", tuple(assembly.names), False, tuple(steps), hands=(runner,))
    failures = [f for f in validate(assembly, forced).failures if f.reason == "grasp"]
    assert failures and failures[0].hit == ("wall",) and "socket" in failures[0].detail


def test_a_pin_in_the_socket_corner_is_seen_past_the_box_tube():
    # A thin pin beside a flat, inside the rectangle the socket's boxes leave open but inside
    # the socket's real walls: the corner prisms see it, as the checker's exact walls do.
    assembly = _nut_on_bolt()
    runner = default_cell().socket
    grasp = socket_grasp(assembly.part("nut"), runner, np.array([0.0, 0.0, 1.0]))
    at = grasp.pose[:3, :3] @ [5.0, 6.5, 0.0]
    pin = trimesh.creation.cylinder(radius=0.3, height=6.0, sections=16)
    pin.apply_translation((at[0], at[1], 13.0))
    assembly = _nut_on_bolt(Part("pin", pin.vertices, pin.faces))
    inside_tube = [b for b in runner.boxes(grasp.width) if b.name.startswith("socket")]
    local = (np.array([at[0], at[1], 13.0]) - grasp.pose[:3, 3]) @ grasp.pose[:3, :3]
    assert not any(np.all(np.abs(local - b.center) <= b.half_extents) for b in inside_tube)
    hold = Holder(assembly, _socket_only(), CollisionWorld(assembly)).hold(["nut"], [0, 0, 1], assembly.names)
    assert hold.grasp is None and "pin" in hold.blockers
    steps = [Step(index=0, part="nut", level=0, sdof="free", direction=(0.0, 0.0, 1.0), distance=200.0, grasp=grasp)]
    forced = Plan("nut", "", tuple(assembly.names), False, tuple(steps), hands=(runner,))
    failures = [f for f in validate(assembly, forced).failures if f.reason == "grasp"]
    assert failures and failures[0].hit == ("pin",)


def test_grasps_whose_hand_enters_the_part_itself_spend_no_check(monkeypatch):
    # A 30 mm stem under a 100 mm head (wider than the stroke): every pinch of the stem from
    # above, where the part goes, would pass through the head; from the side it holds.
    from glare.cell import grasps

    head = trimesh.creation.box((100, 100, 10))
    head.apply_translation((0, 0, 95))
    stem = trimesh.creation.box((30, 30, 80))
    stem.apply_translation((0, 0, 50))
    ell = head.union(stem, engine="manifold")
    base = _box("base", (300, 300, 10), (0, 0, 5))
    assembly = Assembly("ell", (base, Part("ell", ell.vertices, ell.faces)))
    cell = default_cell().without("suction")
    holder = Holder(assembly, cell, CollisionWorld(assembly))
    up, names = np.array([0.0, 0.0, 1.0]), frozenset(assembly.names)
    verdicts = [holder._blocked(g, ("ell",), up, names)[0] for g in
                grasps._ranked(holder.candidates("ell").grasps, up)]
    first_clear = next(k for k, hit in enumerate(verdicts) if hit is None)
    itself = sum(hit[1] == "ell" for hit in verdicts[:first_clear])
    assert verdicts[0][1] == "ell" and itself >= 1  # the best-ranked grasps enter the part
    # As many checks as the grasps before the first clear one that hit another part: those
    # that enter the part itself do not use them up.
    checks = max(first_clear - itself, 1)
    assert first_clear >= checks  # counted as before, the checks would run out first
    monkeypatch.setattr(grasps, "_MAX_CHECKS", checks)
    fresh = Holder(assembly, cell, CollisionWorld(assembly))
    hold = fresh.hold(["ell"], [0, 0, 1], assembly.names)
    assert hold.grasp is not None
    assert fresh._blocked(hold.grasp, ("ell",), np.array([0.0, 0.0, 1.0]), frozenset(assembly.names))[0] is None


def test_the_socket_draws_in_pictures_and_failure_pages():
    from glare.annotate.failure import hand_boxes
    from glare.report.render import with_hand

    assembly = _nut_on_bolt()
    result = plan(assembly, RelationalModel(), cell=_socket_only())
    grasp = result.step("nut").grasp
    drawn = next(h for h in hand_boxes(result) if h.get("tool") == "socket")
    assert len(drawn["boxes"]) == 5
    # The walls stand round the nut's axis, from the mouth back past the nut's top.
    corners = np.concatenate([np.asarray(b) for b in drawn["boxes"][:4]])
    assert corners[:, 2].min() == pytest.approx(grasp.pose[2, 3]) and corners[:, 2].max() > 16.5
    assert np.allclose(corners[:, :2].mean(axis=0), 0.0, atol=1e-6)
    shown, colors = with_hand(assembly, result.hand("socket"), grasp)
    assert {n for n in shown.names if n.startswith("hand:")} == {"hand:socket_left", "hand:socket_right",
                                                                "hand:socket_front", "hand:socket_back", "hand:body"}
    assert set(colors) == {n for n in shown.names if n.startswith("hand:")}


# -- the hexagon key ------------------------------------------------------------------------


def _plug_in_counterbore(drive=6.0, sections=6) -> Assembly:
    """A round plug flush in a plate's counterbore, with a hexagon drive `drive` across flats
    (a round bore as wide, with `sections` > 6) 8 mm deep in its top."""
    plate = trimesh.creation.box((100, 100, 20))
    plate.apply_translation((0, 0, 10))
    bore = trimesh.creation.cylinder(radius=9.0, height=10.0, sections=64)
    bore.apply_translation((0, 0, 15.0 + 0.01))
    plate = plate.difference(bore, engine="manifold")
    plug = trimesh.creation.cylinder(radius=9.0, height=10.0, sections=64)
    plug.apply_translation((0, 0, 15.0))
    radius = drive / np.sqrt(3.0) if sections == 6 else drive / 2.0
    hole = trimesh.creation.cylinder(radius=radius, height=8.0 + 1.0, sections=sections)
    hole.apply_translation((0, 0, 20.0 - 8.0 + 4.5))
    plug = plug.difference(hole, engine="manifold")
    return Assembly("plug", (Part("plate", plate.vertices, plate.faces), Part("plug", plug.vertices, plug.faces)))


def test_a_flush_plug_is_held_by_a_hexagon_key_the_checker_accepts():
    assembly = _plug_in_counterbore()
    assert hexagon(assembly.part("plug")) is None  # no hexagon outside: no socket
    found = hexagon(assembly.part("plug"), inner=True)
    assert found is not None and found.across_flats == pytest.approx(6.0, abs=1e-6)
    result = plan(assembly, RelationalModel(), cell=default_cell())
    step = result.step("plug")
    grasp = step.grasp
    assert grasp is not None and grasp.kind is ToolKind.HEX_KEY and grasp.width == pytest.approx(6.0)
    assert grasp.approach @ [0, 0, 1] == pytest.approx(-1.0)
    assert 12.0 < grasp.pose[2, 3] < 20.0  # the key's tip in the drive, off its bottom
    report = validate(assembly, result)
    assert not [f for f in report.failures if f.reason == "grasp"], report
    # In the plate, the flush plug offers the gripper and the cup nothing; the key holds it.
    world = CollisionWorld(assembly)
    hold = Holder(assembly, default_cell(), world).hold(["plug"], [0, 0, 1], assembly.names)
    assert hold.grasp is not None and hold.grasp.kind is ToolKind.HEX_KEY
    hold = Holder(assembly, default_cell().without("hexkey"), world).hold(["plug"], [0, 0, 1], assembly.names)
    assert hold.grasp is None and "plate" in hold.blockers


def test_a_key_in_a_round_bore_is_refused_by_the_checker():
    round_bore = _plug_in_counterbore(sections=64)
    assert hexagon(round_bore.part("plug"), inner=True) is None
    # The hexagon plug's key grasp, forced onto the round bore of the same width.
    key = next(h for h in default_cell().hands.values() if h.kind is ToolKind.HEX_KEY)
    grasp = key_grasp(_plug_in_counterbore().part("plug"), key, np.array([0.0, 0.0, 1.0]))
    steps = [Step(index=0, part="plug", level=0, sdof="free", direction=(0.0, 0.0, 1.0), distance=200.0, grasp=grasp)]
    forced = Plan("plug", "", tuple(round_bore.names), False, tuple(steps), hands=(key,))
    failures = [f for f in validate(round_bore, forced).failures if f.reason == "grasp"]
    assert failures and "nothing to turn" in failures[0].detail
    # A 6.8 mm drive: the 1/4" key (6.35 mm) is too loose in it, no key of the rack fits.
    loose = _plug_in_counterbore(drive=6.8)
    hold = Holder(loose, default_cell(), CollisionWorld(loose)).hold(["plug"], [0, 0, 1], loose.names, twist=True)
    assert hold.grasp is None and "no key" in hold.reason


def _cap_screw(drive: float, depth: float) -> Assembly:
    """An M8 cap screw in a plate, its 16 mm head on top with a hexagon socket `drive` across
    flats and `depth` deep (mm)."""
    plate = trimesh.creation.box((60, 60, 10))
    plate.apply_translation((0, 0, 5))
    plate = plate.difference(trimesh.creation.cylinder(radius=4.0, height=30, sections=48), engine="manifold")
    shank = trimesh.creation.cylinder(radius=4.0, height=10.0, sections=48)
    shank.apply_translation((0, 0, 5.0))
    head = trimesh.creation.cylinder(radius=8.0, height=5.0, sections=64)
    head.apply_translation((0, 0, 12.5))
    socket = trimesh.creation.cylinder(radius=drive / np.sqrt(3.0), height=2 * depth, sections=6)
    socket.apply_translation((0, 0, 15.0))
    screw = shank.union(head, engine="manifold").difference(socket, engine="manifold")
    return Assembly("screw", (Part("plate", plate.vertices, plate.faces), Part("screw", screw.vertices, screw.faces)))


def test_a_bit_does_not_turn_a_hexagon_socket_no_key_fits():
    # The diaphragm pump's button heads: a 6.6 mm hexagon socket (no standard key) only 2.5 mm
    # deep. The round 6 mm bit's tip on the head lies 2.5 mm from the socket's bottom, within
    # its radius, yet a round bit turns no hexagon: the twist is refused and says why.
    shallow = _cap_screw(6.6, 2.5)
    assert hexagon(shallow.part("screw"), inner=True).across_flats == pytest.approx(6.6, abs=1e-6)
    world = CollisionWorld(shallow)
    hold = Holder(shallow, default_cell(), world).hold(["screw"], [0, 0, 1], shallow.names, twist=True)
    assert hold.grasp is None
    assert "does not turn screw's hexagon drive" in hold.reason and "no key" in hold.reason
    # With a key of the drive's size in the rack, the key turns it.
    cell = default_cell()
    key = next(n for n, h in cell.hands.items() if h.kind is ToolKind.HEX_KEY)
    racked = Cell({**cell.hands, key: replace(cell.hands[key], sizes=cell.hands[key].sizes + (6.5,))})
    hold = Holder(shallow, racked, world).hold(["screw"], [0, 0, 1], shallow.names, twist=True)
    assert hold.grasp is not None and hold.grasp.kind is ToolKind.HEX_KEY and hold.grasp.width == pytest.approx(6.5)


def test_pads_across_a_faceted_shaft_rest_on_its_ridges_not_inside_them():
    """A shaft meshed with ten facets: the jaw axis meets a facet off its middle, and the
    ridges under the 20 mm pad stand further out than that facet. Each pad must rest on the
    outermost point under it (its contact on the surface), so the closed pads enter nothing."""
    mesh = trimesh.creation.cylinder(radius=10.0, height=60.0, sections=10)
    rod = Part("rod", mesh.vertices, mesh.faces)
    world = CollisionWorld(Assembly("t", (rod,)))
    gripper = default_cell().hands["gripper"]
    found = [g for g in grasp_candidates(rod, default_cell()).grasps if g.kind is ToolKind.PARALLEL]
    across = [g for g in found if abs(float(g.pose[:3, 1] @ [0.0, 0.0, 1.0])) < 1e-6]
    assert across
    for g in across:
        pads = [b.corners(g.pose) for b in gripper.boxes(g.width)[:2]]
        assert world.convex_hits(pads, ["rod"]) == []
        _, distance, _ = rod.mesh.nearest.on_surface(g.contacts)
        assert float(np.max(distance)) < 1e-6


def test_pads_on_a_shaft_shorter_than_them_touch_its_side_not_its_rim():
    """The ridges of a faceted shaft shorter than the pads reach its end rims, where the
    nearest facet is the end face: a contact put there is 90 degrees off the jaw axis and
    the checker calls the grasp slipping. Each contact must sit on the side, so every grasp
    across the shaft is one the checker accepts."""
    mesh = trimesh.creation.cylinder(radius=6.0, height=12.0, sections=10)
    peg = Part("peg", mesh.vertices, mesh.faces)
    assembly = Assembly("t", (peg,))
    gripper = default_cell().hands["gripper"]
    found = [g for g in grasp_candidates(peg, default_cell()).grasps if g.kind is ToolKind.PARALLEL]
    across = [g for g in found if abs(float(g.pose[:3, 1] @ [0.0, 0.0, 1.0])) < 1e-6]
    assert across
    for g in across:
        assert np.all(np.abs(g.contacts[:, 2]) < 6.0 - 1e-3)  # off the rims at z = -6 and 6
        step = Step(index=0, part="peg", level=0, sdof="free", direction=tuple(-g.approach), distance=50.0, grasp=g)
        forced = Plan("t", "", ("peg",), True, (step,), hands=(gripper,))
        assert [f.detail for f in validate(assembly, forced).failures] == []


def test_no_cup_pulls_a_plug_its_hexagon_drive_turns_in():
    # The flush plug's top ring (6 mm drive in an 18 mm plug) holds the 3.5 mm micro cup's
    # disc, but the drive says it is screwed in: no cup takes it. A round bore says nothing.
    drilled = _plug_in_counterbore()
    found = Holder(drilled, default_cell(), CollisionWorld(drilled)).candidates("plug")
    assert not [g for g in found.grasps if g.kind is ToolKind.SUCTION]
    assert any("hexagon drive" in r for r in found.reasons)
    round_bore = _plug_in_counterbore(sections=64)
    world = CollisionWorld(round_bore)
    found = Holder(round_bore, default_cell(), world).candidates("plug")
    assert {g.tool for g in found.grasps if g.kind is ToolKind.SUCTION} == {"microcup"}


def test_a_last_resort_hand_holds_only_what_no_other_hand_holds():
    """The peg of peg_in_hole: the micro cup's small disc seals wholly on its end, a grasp of
    higher quality than the gripper's, but it is the cell's last resort: the gripper takes it.
    Without the gripper, the micro cup does."""
    from dataclasses import replace

    from glare import examples

    assembly = examples.load("peg_in_hole")
    cell = default_cell()
    world = CollisionWorld(assembly)
    found = Holder(assembly, cell, world).candidates("peg").grasps
    assert found[0].tool == "microcup"  # best on quality alone
    assert Holder(assembly, cell, world).hold(["peg"], [0, 0, 1], assembly.names).grasp.tool == "gripper"
    no_gripper = Cell({n: h for n, h in cell.hands.items() if n != "gripper"}, cell.density_kg_m3, cell.regrasp_s)
    assert Holder(assembly, no_gripper, world).hold(["peg"], [0, 0, 1], assembly.names).grasp.tool == "microcup"
    # The same cup, no longer a last resort, wins as its quality says.
    eager = Cell({**cell.hands, "microcup": replace(cell.hands["microcup"], last_resort=False)},
                 cell.density_kg_m3, cell.regrasp_s)
    assert Holder(assembly, eager, world).hold(["peg"], [0, 0, 1], assembly.names).grasp.tool == "microcup"


def test_a_cup_on_a_ring_deep_in_its_bore_sits_where_its_holder_clears_the_wall():
    """A ring 6-15 mm in radius at the bottom of a 15.2 mm bore, 20 mm deep. The micro cup's
    3.5 mm disc seals anywhere on the ring, but at the ring's middle (the pole of
    inaccessibility, 10.5 mm out) the corner of its 10 mm square holder stands 17.6 mm out,
    in the bore's wall. Nearest the axis (7.8 mm out) the holder clears the wall by 0.3 mm."""
    ring = trimesh.creation.annulus(r_min=6.0, r_max=15.0, height=5.0, sections=64)
    ring.apply_translation((0, 0, 2.5))
    housing = trimesh.creation.box((60.0, 60.0, 20.0))
    housing.apply_translation((0, 0, 10.0))
    bore = trimesh.creation.cylinder(radius=15.2, height=30.0, sections=64)
    bore.apply_translation((0, 0, 15.0))
    housing = housing.difference(bore, engine="manifold")
    assembly = Assembly("t", (Part("ring", ring.vertices, ring.faces), Part("housing", housing.vertices,
                                                                            housing.faces)))
    cell = default_cell()
    micro = Cell({"microcup": cell.hands["microcup"]}, cell.density_kg_m3, cell.regrasp_s)
    held = Holder(assembly, micro, CollisionWorld(assembly)).hold(["ring"], [0, 0, 1], assembly.names)
    assert held.grasp is not None, held.reason
    off_axis = np.linalg.norm(held.grasp.contacts[0][:2])
    assert 6.0 + 1.75 <= off_axis <= 15.2 - 5.0 * np.sqrt(2.0)


def test_fastener_shapes_come_from_the_relations_only_for_the_same_faces(monkeypatch):
    import glare.cell.grasps as grasps
    from glare import examples
    from glare.relations import extract_relations, with_patches

    assembly = with_patches(examples.load("bolted_plate"))
    cues: dict = {}
    extract_relations(assembly, cues=cues)
    assert set(cues) == set(assembly.names) and any(c.fasteners for _, c in cues.values())
    world = CollisionWorld(assembly)
    alone = Holder(assembly, default_cell(), world)
    expected = {name: alone.candidates(name) for name in assembly.names}
    found = []
    real = grasps.fastener_shapes
    monkeypatch.setattr(grasps, "fastener_shapes", lambda part, tol: found.append(part.name) or real(part, tol))
    shared = Holder(assembly, default_cell(), world, cues=cues)
    assert {name: shared.candidates(name) for name in assembly.names} == expected
    assert found == []
    # A cue found on other faces than the grasps see is not taken, even one that calls the
    # part a fastener (a bolt's cue handed to a plain part would keep the cup off it).
    bolt = next(name for name, (_, c) in cues.items() if c.fasteners)
    plain = next(name for name, (_, c) in cues.items() if not c.fasteners)
    stale = Holder(assembly, default_cell(), world, cues={plain: (cues[bolt][0], cues[bolt][1])})
    assert stale.candidates(plain) == expected[plain] and found == [plain]


def test_a_hold_does_not_depend_on_the_states_asked_before():
    # The witness of a smaller state (the cap alone beside the bearing) does not answer for
    # the whole assembly, as it would never come back in one plan (but does in the second
    # plan of --up auto, in the task's order, or in a worker that was asked other states).
    from glare import examples

    assembly = examples.load("shaft_bearings")
    world = CollisionWorld(assembly)
    everything = frozenset(assembly.names)
    fresh = Holder(assembly, default_cell(), world).hold(("bearing",), [1.0, 0.0, 0.0], everything)
    primed = Holder(assembly, default_cell(), world)
    primed.hold(("bearing",), [0.0, 0.0, 1.0], frozenset({"bearing", "cap"}))
    assert fresh.grasp is None and "housing" in fresh.blockers
    assert primed.hold(("bearing",), [1.0, 0.0, 0.0], everything) == fresh
