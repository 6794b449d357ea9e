"""Fasteners by their shape, whatever their names (issue 23, item 2)."""

import numpy as np
import pytest

import glare
from glare.model import Assembly, Evidence, RelationType
from glare.relations import extract_relations
from glare.relations.fasteners import FastenerKind, fastener_shapes, thread_cue
from glare.tolerances import TOLERANCES

b3d = pytest.importorskip("build123d")


def _part(shape, name):
    from glare.io.step import shape_to_part

    return shape_to_part(shape.wrapped, name)


def _hex_prism(across_flats, height, z0):
    hexagon = b3d.RegularPolygon(across_flats / 2.0, 6, major_radius=False)
    return b3d.Pos(0, 0, z0) * b3d.extrude(hexagon, height)


def _bolt(d=8.0, s=13.0, k=5.3, length=30.0):
    """An M8 hex bolt: head on top (z in [0, k]), shaft down to z = -length."""
    return _hex_prism(s, k, 0.0) + b3d.Pos(0, 0, -length) * b3d.Cylinder(d / 2.0, length, align=(
        b3d.Align.CENTER, b3d.Align.CENTER, b3d.Align.MIN))


def _nut(bore, s=13.0, m=6.8, z0=-20.0 - 6.8):
    return _hex_prism(s, m, z0) - b3d.Pos(0, 0, z0 - 1) * b3d.Cylinder(bore / 2.0, m + 2, align=(
        b3d.Align.CENTER, b3d.Align.CENTER, b3d.Align.MIN))


def _plates(hole=9.0):
    """Two 10 mm plates from z = -20 to 0, with ISO 273 medium clearance holes for M8."""
    out = []
    for z0 in (-10.0, -20.0):
        plate = b3d.Pos(0, 0, z0) * b3d.Box(40, 40, 10, align=(b3d.Align.CENTER, b3d.Align.CENTER, b3d.Align.MIN))
        out.append(plate - b3d.Pos(0, 0, z0 - 1) * b3d.Cylinder(hole / 2.0, 12, align=(
            b3d.Align.CENTER, b3d.Align.CENTER, b3d.Align.MIN)))
    return out


@pytest.fixture(scope="module")
def bolted():
    """Bolt, two plates and a nut, all named as FreeCAD names bodies."""
    shapes = [_bolt(), *_plates(), _nut(bore=8.0)]
    parts = tuple(_part(s, "Body" if i == 0 else f"Body#{i + 1}") for i, s in enumerate(shapes))
    return Assembly("flange", parts)


def test_shapes_say_bolt_and_nut(bolted):
    (bolt,) = fastener_shapes(bolted.part("Body"), TOLERANCES)
    assert (bolt.kind, bolt.feature, bolt.diameter) == (FastenerKind.BOLT, "hexagon", 8.0)
    (nut,) = fastener_shapes(bolted.part("Body#4"), TOLERANCES)
    assert (nut.kind, nut.feature, nut.diameter) == (FastenerKind.NUT, "hexagon", 8.0)
    np.testing.assert_allclose(np.abs(nut.axis), [0, 0, 1], atol=1e-9)
    assert fastener_shapes(bolted.part("Body#2"), TOLERANCES) == ()   # a plate with a hole is none


def test_hex_nut_on_a_bolt_named_body_is_screwed_by_shape_and_twisted_off(bolted):
    model = extract_relations(bolted)
    axial = {tuple(sorted(r.parts)): r for r in model if r.is_axial}
    nut = axial[("Body", "Body#4")]
    assert nut.type is RelationType.SCREWED and nut.evidence is Evidence.SHAPE
    assert 0 < nut.confidence < 1
    # The clearance holes stay concentric: the bolt's thread grips only the nut.
    assert {axial[("Body", p)].type for p in ("Body#2", "Body#3")} == {RelationType.CONCENTRIC}
    # Whichever of the two leaves first is unscrewed: twisted along the bolt's axis.
    result = glare.run(bolted, relations=model)
    step = next(s for s in result.plan.steps if s.part in ("Body", "Body#4"))
    twist = step.primitives[0]
    assert twist.type.value == "twist" and abs(twist.axis[2]) == pytest.approx(1.0)


def test_without_the_hexagon_the_same_fit_is_no_thread():
    # A round collar of the nut's size on the same bolt: a pin in a bore, concentric.
    collar = b3d.Pos(0, 0, -26.8) * b3d.Cylinder(6.5, 6.8, align=(b3d.Align.CENTER, b3d.Align.CENTER,
                                                                     b3d.Align.MIN))
    collar -= b3d.Pos(0, 0, -28) * b3d.Cylinder(4.0, 9, align=(b3d.Align.CENTER, b3d.Align.CENTER, b3d.Align.MIN))
    shank = b3d.Pos(0, 0, -30) * b3d.Cylinder(4.0, 30, align=(b3d.Align.CENTER, b3d.Align.CENTER, b3d.Align.MIN))
    parts = (_part(shank, "Body"), _part(collar, "Body#2"))
    (r,) = [r for r in extract_relations(Assembly("pin", parts)) if r.is_axial]
    assert r.type is RelationType.CONCENTRIC and r.evidence is None


def test_a_name_still_counts_but_the_shape_decides_first(bolted):
    shaft, nut = bolted.part("Body"), bolted.part("Body#4")
    axis, point = np.array([0.0, 0, 1]), np.zeros(3)
    assert thread_cue(shaft, nut, point, axis, 4.0, 4.0, TOLERANCES) is Evidence.SHAPE
    plain = [_part(b3d.Cylinder(4.0, 30), "screw"), _part(b3d.Cylinder(10, 10) - b3d.Cylinder(4.0, 10), "Body#9")]
    assert thread_cue(*plain, point, axis, 4.0, 4.0, TOLERANCES) is Evidence.NAME
    assert thread_cue(plain[1], plain[1], point, axis, 4.0, 4.0, TOLERANCES) is None


def test_a_tapped_hole_at_the_minor_diameter_is_a_thread():
    # M8: D1 = 8 - 1.0825 * 1.25 = 6.647 mm; the shaft is drawn at 8 mm through it.
    shank = b3d.Cylinder(4.0, 30)
    block = b3d.Box(30, 30, 10) - b3d.Cylinder(6.647 / 2.0, 10)
    parts = (_part(shank, "Body"), _part(block, "Body#2"))
    (r,) = [r for r in extract_relations(Assembly("tapped", parts)) if r.is_axial]
    assert r.type is RelationType.SCREWED and r.evidence is Evidence.SHAPE


def _up(shape_cls, *args):
    return shape_cls(*args, align=(b3d.Align.CENTER, b3d.Align.CENTER, b3d.Align.MIN))


def test_a_self_tapping_screw_in_a_boss_is_screwed():
    # ST6.3 pan head screw (ISO 7049: dk 12, k 4.6) with a cross recess, in a plastic
    # boss whose 4.6 mm pilot hole (0.74 d) its shaft overlaps by 0.83 mm: more than a
    # thread drawn over a tapped hole would (0.2 r plus the class deviation).
    head = _up(b3d.Cylinder, 6.0, 4.6)
    for angle in (0, 90):
        head -= b3d.Pos(0, 0, 2.1) * b3d.Rot(0, 0, angle) * _up(b3d.Box, 5.5, 1.2, 3.0)
    screw = head + b3d.Pos(0, 0, -16) * _up(b3d.Cylinder, 6.25 / 2.0, 16)
    boss = b3d.Pos(0, 0, -18) * _up(b3d.Cylinder, 6.0, 18) - b3d.Pos(0, 0, -17) * _up(b3d.Cylinder, 2.3, 18)
    parts = (_part(screw, "Body"), _part(boss, "Body#2"))
    (reading,) = fastener_shapes(parts[0], TOLERANCES)
    assert (reading.kind, reading.feature, reading.diameter) == (FastenerKind.BOLT, "round head", 6.25)
    (r,) = [r for r in extract_relations(Assembly("boss", parts)) if r.is_axial]
    assert r.type is RelationType.SCREWED and r.parts == ("Body", "Body#2")
    assert r.evidence is Evidence.SHAPE and r.clearance == pytest.approx(-0.825, abs=1e-3)
    # The same shaft without its head is no screw: that deep an overlap is no fit at all.
    pin = _part(b3d.Pos(0, 0, -16) * _up(b3d.Cylinder, 6.25 / 2.0, 16), "Body")
    assert fastener_shapes(pin, TOLERANCES) == ()
    assert not [r for r in extract_relations(Assembly("pin", (pin, parts[1]))) if r.is_axial]
    # Nor is a plain head without a drive recess: a pin's or a button's.
    plain = _part(_up(b3d.Cylinder, 6.0, 4.6) + b3d.Pos(0, 0, -16) * _up(b3d.Cylinder, 6.25 / 2.0, 16), "Body")
    assert fastener_shapes(plain, TOLERANCES) == ()


def _button_head(s, shaft=True):
    """An M8 button head screw as the diaphragm pump draws it: a 16 mm head, 0.75 mm of it a
    cylindrical rim and the rest a dome (a sphere of 11.97 mm radius) to 3.8 mm, round a
    hexagon socket `s` across flats, 3.1 mm deep; a 29 mm shaft below (or none)."""
    dome = b3d.Pos(0, 0, 0.75 + 3.06 - 11.97) * b3d.Sphere(11.97)
    head = _up(b3d.Cylinder, 8.0, 0.75) + (dome & (b3d.Pos(0, 0, 0.75) * _up(b3d.Cylinder, 8.0, 20)))
    socket = b3d.Pos(0, 0, 0.71) * b3d.extrude(b3d.RegularPolygon(s / 2.0, 6, major_radius=False), 10)
    if shaft:
        head += b3d.Pos(0, 0, -29) * _up(b3d.Cylinder, 4.0, 29)
    return _part(head - socket, "Body")


def test_a_button_head_is_measured_over_its_dome_not_read_as_a_set_screw_of_its_rim():
    # An ISO 7380 drive (5 mm) takes the socket table's reading; a 6.6 mm one (no standard
    # key's) leaves the round head: the head's height counts its dome's crown inside the
    # shaft's radius (3.3 mm, not the 3.0 mm of the points outside it, under 0.4 d).
    (iso,) = fastener_shapes(_button_head(5.0), TOLERANCES)
    assert (iso.kind, iso.feature, iso.diameter) == (FastenerKind.BOLT, "socket", 8.0)
    (odd,) = fastener_shapes(_button_head(6.6), TOLERANCES)
    assert (odd.kind, odd.feature, odd.diameter) == (FastenerKind.BOLT, "round head", 8.0)
    # The head alone: its 0.75 mm rim is no M16 set screw, its socket lies beyond the rim.
    assert fastener_shapes(_button_head(6.6, shaft=False), TOLERANCES) == ()
