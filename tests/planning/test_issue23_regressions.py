"""Issue 23's two real-CAD regressions, rebuilt from their descriptions.

* A magnetic probe: a magnet in a pocket of its holder and a 0.3 mm switch leaf in a slot
  beside it, the two overlapping at rest by 0.18 mm³, too deep for an inset of the leaf
  (a deep pair, judged on exact volumes). The magnet and the leaf each leave up out of the
  holder, the holder last; the independent checker (manifold3d booleans) accepts it.
* M3×30 socket screws, one shape placed four times (two flipped) as Fusion 360 writes
  instances, in a file in metres, through two plates into a middle part whose tapped holes
  are drawn at the minor diameter: each screw is twisted out along its own axis, outward,
  and the checker accepts it.

Neither original file is public in a form we could load, so these pin the behaviour the
issue asks for; both plans were complete here before and after this branch.
"""

import numpy as np
import trimesh
import pytest
from build123d import Align, Box, Cylinder, Pos

import glare
from glare.io import load_assembly
from glare.io.step import write_step

_BASE = (Align.CENTER, Align.CENTER, Align.MIN)
_SIDE = (Align.MIN, Align.CENTER, Align.MIN)


def test_probe_magnet_and_switch_leaf_overlapping_at_rest_leave_before_the_holder(tmp_path):
    depth, leaf_t = 0.07, 0.3
    magnet = Pos(0, 0, 7) * Cylinder(3, 3, align=_BASE)
    leaf = Pos(3 - depth, 0, 2) * Box(leaf_t, 6, 8, align=_SIDE)
    holder = Box(30, 16, 10, align=_BASE) - magnet - leaf
    assert (magnet & leaf).volume == pytest.approx(0.18, abs=0.01)  # mm³, the 0.17
    path = write_step([("holder", holder.solid().wrapped), ("magnet", magnet.solid().wrapped),
                       ("switch_leaf", leaf.solid().wrapped)], tmp_path / "probe.step")
    # Without grasps: no hand pinches the magnet, flush in its pocket, or the 0.3 mm leaf, so
    # with them the holder is lifted off both first (a geometry-correct order, not this test's).
    result = glare.run(load_assembly(path), glare.RunOptions(validate=True, grasps=False))
    plan = result.final
    assert plan.success, plan.unremoved
    order = [s.part for s in result.plan.steps]
    assert order[-1] == "holder" and set(order[:2]) == {"magnet", "switch_leaf"}
    assert all(s.direction[2] > 0.99 for s in result.plan.steps[:2])
    assert any("magnet and switch_leaf overlap at rest deeper" in w for w in plan.warnings)
    assert result.valid


def _metre_screws(path):
    from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
    from OCP.TopLoc import TopLoc_Location

    m = 1e-3  # the file is in metres, as Fusion 360 writes it
    middle = Box(20, 20, 30, align=_BASE)
    top = Pos(0, 0, 30) * Box(20, 20, 3, align=_BASE)
    bottom = Pos(0, 0, -3) * Box(20, 20, 3, align=_BASE)
    for x in (-6, 6):
        middle -= Pos(x, 0, 3) * Cylinder(1.23, 27, align=_BASE)  # M3 tapped: minor diameter 2.46
        middle -= Pos(-x, 5, 0) * Cylinder(1.23, 27, align=_BASE)
        top -= Pos(x, 0, 30) * Cylinder(1.7, 3, align=_BASE)
        bottom -= Pos(-x, 5, -3) * Cylinder(1.7, 3, align=_BASE)
    head = Cylinder(2.75, 3, align=_BASE) - Pos(0, 0, 1.5) * Cylinder(1.25, 1.5, align=_BASE)  # socket
    screw = (head + Pos(0, 0, -30) * Cylinder(1.5, 30, align=_BASE)).scale(m).solid().wrapped

    def placed(at, flipped):
        turn, move = gp_Trsf(), gp_Trsf()
        if flipped:
            turn.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(1, 0, 0)), np.pi)
        move.SetTranslation(gp_Vec(*(np.asarray(at, dtype=float) * m)))
        return screw.Moved(TopLoc_Location(move.Multiplied(turn)))

    parts = [("M3x30", placed((x, 0, 33), False)) for x in (-6, 6)]
    parts += [("M3x30", placed((-x, 5, -3), True)) for x in (-6, 6)]
    parts += [(n, s.scale(m).solid().wrapped) for n, s in (("middle", middle), ("top", top), ("bottom", bottom))]
    write_step(parts, path)
    text = path.read_text()
    assert "SI_UNIT(.MILLI.,.METRE.)" in text
    path.write_text(text.replace("SI_UNIT(.MILLI.,.METRE.)", "SI_UNIT($,.METRE.)"))
    return path


def test_metre_m3x30_screws_are_twisted_out_along_their_own_axes(tmp_path):
    assembly = load_assembly(_metre_screws(tmp_path / "screws.step"))
    assert "file unit is metre; converted to mm" in assembly.warnings
    result = glare.run(assembly, glare.RunOptions(validate=True))
    plan = result.plan
    assert plan.success, plan.unremoved
    for name in ("M3x30", "M3x30#2", "M3x30#3", "M3x30#4"):
        step = plan.step(name)
        head_up = assembly.part(name).bounds[1, 2] > 30  # the two from the top have their heads above z = 30
        assert step.sdof.value == "rot"
        assert np.asarray(step.direction)[2] == pytest.approx(1.0 if head_up else -1.0, abs=1e-6)
        assert [p.type.value for p in step.primitives][:2] == ["twist", "pull"]
        assert not step.blocked_by, step.blocked_by  # the first direction tried, its axis, was free
    assert result.valid


def test_a_stuck_part_is_swept_along_its_own_axis_where_no_ray_escapes(monkeypatch):
    """A pin shut in a cavity whose axis lies along no world axis: no ray escapes and its
    relations allow no translation, so only the whole-sphere round can try it; that round
    must sweep both ways along the pin's axis (how a screw of a rotated assembly leaves).
    The axis comes from the part's own directions (its end faces' normals and the cross
    products of its side faces'), which that round sweeps whatever the rays say."""
    from glare.geometry.sweep import CollisionWorld
    from glare.model import Assembly, Part, Relation, RelationalModel

    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    turn = trimesh.geometry.align_vectors([0, 0, 1], axis)
    pin = trimesh.creation.cylinder(radius=2.0, height=20, sections=32)
    cavity = trimesh.creation.cylinder(radius=2.0, height=20, sections=32)
    box = trimesh.creation.box(extents=(40, 40, 40)).difference(cavity, engine="manifold")
    for mesh in (pin, box):
        mesh.apply_transform(turn)
    assembly = Assembly("shut", (Part("box", box.vertices, box.faces), Part("pin", pin.vertices, pin.faces)))
    ends = [Relation("congruent", ("pin", "box"), s * 10 * axis, -s * axis) for s in (1, -1)]
    relations = RelationalModel((Relation("concentric", ("pin", "box"), (0, 0, 0), axis), *ends))
    swept = []
    sweep = CollisionWorld.sweep

    def spy(self, part, direction, obstacles, **kw):
        if part == "pin":
            swept.append(np.asarray(direction, float))
        return sweep(self, part, direction, obstacles, **kw)

    monkeypatch.setattr(CollisionWorld, "sweep", spy)
    plan = glare.plan(assembly, relations, workers=1)  # the spy sees only this process's sweeps
    assert not plan.success  # shut in: nothing can leave
    for way in (axis, -axis):
        assert any(np.allclose(d, way, atol=1e-9) for d in swept), f"{way} never swept"
