"""The cell file's [cell], [arm], [putdown] and [fixture] tables."""

from __future__ import annotations

import tomllib
from importlib import resources

import numpy as np
import pytest

from glare.cell.layout import default_layout, layout_from_dict, load_layout
from glare.errors import ConfigError


def _shipped() -> dict:
    return tomllib.loads(resources.files("glare").joinpath("optimization", "robot.toml").read_text())


def test_shipped_cell_is_a_panda_beside_the_assembly():
    layout = default_layout()
    assert layout.arm.model == "panda" and layout.frame == "bounds"
    assert layout.arm.max_velocity is None and layout.arm.max_acceleration is None  # the manufacturer's


def test_bounds_frame_follows_the_assembly_and_its_units():
    layout = default_layout()
    bounds = np.array([[10.0, 20.0, 5.0], [30.0, 40.0, 9.0]])  # in cm
    placed = layout.placed(bounds, "cm")
    assert placed.frame == "assembly" and placed.units == "cm"
    # The shipped standoff from the near side, which lies 10 cm from the bottom centre.
    assert placed.arm.base == pytest.approx((20.0 - 10.0 - layout.arm_standoff / 10, 30.0, 5.0))
    assert placed.putdown.size == pytest.approx(tuple(x / 10 for x in layout.putdown.size))
    absolute = layout_from_dict({**_shipped(), "cell": {"frame": "assembly"}})
    assert absolute.placed(bounds, "mm").arm.base == absolute.arm.base


def test_long_side_turns_the_cell_to_face_a_long_assembly():
    layout = default_layout()
    assert layout.long_side
    long_x = np.array([[0.0, -10.0, 0.0], [200.0, 10.0, 20.0]])
    placed = layout.placed(long_x, "mm")
    # The arm written at -x facing +x stands at -y facing +y; the table's size turns with it.
    # The standoff from the long side, which lies 10 mm from the centre line.
    near = -10.0 - layout.arm_standoff
    assert placed.arm.base == pytest.approx((100.0, near, 0.0))
    assert placed.arm.base_pose[:3, 0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)
    (sx, sy, sz), (_, py, _) = layout.putdown.size, layout.putdown.position
    assert placed.putdown.size == pytest.approx((sy, sx, sz))
    # Beside the arm, its edge towards the assembly no further than the near side (y = -10).
    assert placed.putdown.position[0] == pytest.approx(100.0 - py)
    assert placed.putdown.position[1] + placed.putdown.size[1] / 2 <= -10.0 + 1e-9
    long_y = long_x[:, [1, 0, 2]]
    assert layout.placed(long_y, "mm").arm.base == pytest.approx((near, 100.0, 0.0))  # already faces it
    assert placed.fixture.size[:2] == pytest.approx((160.0, 20.0))  # no wider than the 200 x 20 bounds
    fixed = layout_from_dict({**_shipped(), "cell": {"frame": "bounds", "long_side": False}})
    assert fixed.placed(long_x, "mm").arm.base == pytest.approx((100.0 - 100.0 - layout.arm_standoff, 0.0, 0.0))


def test_the_arm_stands_off_the_near_side_whatever_the_depth():
    layout = layout_from_dict({**_shipped(), "cell": {"frame": "bounds", "long_side": False}})
    for depth in (40.0, 300.0, 600.0):
        bounds = np.array([[0.0, -50.0, 0.0], [depth, 50.0, 80.0]])
        placed = layout.placed(bounds, "mm")
        assert placed.arm.base[0] == pytest.approx(-layout.arm_standoff)
        # The table moves with the arm and stays its clearance behind the near side (x = 0),
        # not beside the assembly where the links reach low for it.
        assert layout.putdown_clearance > 0
        assert placed.putdown.position[0] + placed.putdown.size[0] / 2 == pytest.approx(-layout.putdown_clearance)
        assert placed.putdown.position[0] - placed.arm.base[0] == pytest.approx(
            layout.arm_standoff - layout.putdown.size[0] / 2 - layout.putdown_clearance)
    # Without a standoff the base stays where arm.base puts it, from the bottom centre.
    data = _shipped()
    del data["arm"]["standoff"]
    plain = layout_from_dict({**data, "cell": {"frame": "bounds", "long_side": False}})
    assert plain.placed(np.array([[0.0, -50.0, 0.0], [600.0, 50.0, 80.0]]), "mm").arm.base[0] == pytest.approx(
        300.0 + plain.arm.base[0])


def test_the_fixture_stands_under_what_the_assembly_stands_on():
    from glare.cell.layout import footprint

    # An L: a foot 40 x 20 on the floor at x 60..100, an arm above reaching back to x = 0.
    vertices = np.array([[60, -10, 0], [100, 10, 0], [60, 10, 0], [100, -10, 0],
                         [0, -10, 50], [100, 10, 60]], dtype=float)
    box = footprint(vertices, 0.0, 0.5)
    assert box == pytest.approx(np.array([[60.0, -10.0], [100.0, 10.0]]))
    assert footprint(vertices[4:], 0.0, 0.5) is None  # the arm alone stands on nothing
    bounds = np.array([vertices.min(axis=0), vertices.max(axis=0)])
    placed = default_layout().placed(bounds, "mm", box)
    assert placed.fixture.position[:2] == pytest.approx((80.0, 0.0))
    assert placed.fixture.size[:2] == pytest.approx((40.0, 20.0))
    # Under the overhang (x < 60) the fixture leaves room for a hand below the assembly's bottom.
    lo = np.asarray(placed.fixture.position) - np.asarray(placed.fixture.size) / 2
    assert lo[0] == pytest.approx(60.0)


@pytest.mark.parametrize("change, match", [
    ({"arm": {"model": "kuka", "base": [0, 0, 0]}}, "arm.model 'kuka' is not one of"),
    ({"arm": {"model": "panda"}}, "missing field arm.base"),
    ({"arm": {"model": "ur5", "base": [0, 0, 0], "max_velocity": [1.0] * 7}}, "the ur5 has 6 joints"),
    ({"arm": {"model": "panda", "base": [0, 0, 0], "max_acceleration": [1.0] * 6 + [0.0]}}, "> 0"),
    ({"putdown": {"position": [0, 0, 0], "size": [1, -1, 1]}}, "putdown.size"),
    ({"fixture": None}, r"missing table \[fixture\]"),
    ({"cell": {"frame": "world"}}, "cell.frame 'world'"),
    ({"arm": {"model": "panda", "base": [0, 0, 0], "standoff": -1}}, "arm.standoff must be a number >= 0"),
    ({"putdown": {"position": [0, 0, 0], "size": [1, 1, 1], "clearance": -5}}, "putdown.clearance must be a number >= 0"),
    ({"fixture": {"position": [0, 0, 0], "size": [1, 1, 1], "on_footprint": "yes"}}, "fixture.on_footprint"),
])
def test_bad_cell_files_say_which_field(change, match):
    data = _shipped()
    for key, value in change.items():
        if value is None:
            del data[key]
        else:
            data[key] = value
    with pytest.raises(ConfigError, match=match):
        layout_from_dict(data, "cell.toml")


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_layout(tmp_path / "none.toml")
    (tmp_path / "bad.toml").write_text("[arm\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_layout(tmp_path / "bad.toml")


def test_sides_turn_the_whole_cell_about_the_bottom_centre():
    layout = layout_from_dict({**_shipped(), "cell": {"frame": "bounds", "long_side": False}})
    bounds = np.array([[0.0, -50.0, 0.0], [100.0, 50.0, 80.0]])
    sides = layout.sides()
    assert [s.turns for s in sides] == [0, 1, 2, 3] and sides[0] == layout
    near = 50.0 + layout.arm_standoff  # from the bottom centre (50, 0, 0)
    bases = [s.placed(bounds, "mm").arm.base for s in sides]
    assert bases[0] == pytest.approx((50.0 - near, 0.0, 0.0))
    assert bases[1] == pytest.approx((50.0, -near, 0.0))
    assert bases[2] == pytest.approx((50.0 + near, 0.0, 0.0))
    assert bases[3] == pytest.approx((50.0, near, 0.0))
    far = sides[2].placed(bounds, "mm")
    # Facing back at the assembly, the table on its left still (mirrored through the centre).
    assert far.arm.base_pose[:3, 0] == pytest.approx([-1.0, 0.0, 0.0], abs=1e-12)
    written = sides[0].placed(bounds, "mm")
    assert far.putdown.position[:2] == pytest.approx((100.0 - written.putdown.position[0],
                                                      -written.putdown.position[1]))
    assert far.putdown.size == pytest.approx(written.putdown.size)
    assert far.fixture == written.fixture  # under the assembly, whichever side the arm takes
    assert far.turns == 0 and not far.choose_side  # placed: nothing left to turn
    # In the assembly's frame there is no bounds to turn about: one side.
    assert layout_from_dict({**_shipped(), "cell": {"frame": "assembly"}}).sides() == (
        layout_from_dict({**_shipped(), "cell": {"frame": "assembly"}}),)


def test_the_shipped_cell_chooses_the_side():
    assert default_layout().choose_side
    assert not layout_from_dict({**_shipped(), "cell": {"frame": "bounds"}}).choose_side
    with pytest.raises(ConfigError, match="cell.choose_side must be true or false"):
        layout_from_dict({**_shipped(), "cell": {"frame": "bounds", "choose_side": "yes"}}, "cell.toml")
