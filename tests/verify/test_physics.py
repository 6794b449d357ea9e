"""glare.verify.physics.settle: MuJoCo's opinion on which parts stay put under gravity (extra [sim]).

Each simulated case has a twin that differs in one thing (support offset, a second post, the
incline), so a settle that always answers "moves" or always "stays" fails one of the two.
"""

from __future__ import annotations

import subprocess
import sys
import types

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from glare.errors import InputError, MissingDependencyError, UnknownPartError
from glare.model import Assembly, Part
from glare.verify.physics import settle

from .shapes import box, box_mesh, part

STILL_MM = 1.0  # "stays within 1 mm over 1 s"


@pytest.fixture
def mujoco():
    return pytest.importorskip("mujoco", reason="glare.verify.physics needs mujoco: pip install 'glare-planner[sim]'")


def _floor() -> Part:
    return box("floor", (-200, -200, -60), (200, 200, -50))


def box_on_plate(units: str = "mm") -> Assembly:
    """A 40×40×20 box resting centred on a 200×200×10 plate whose top face is z = 0."""
    return Assembly("box_on_plate", (box("plate", (-100, -100, -10), (100, 100, 0)),
                                     box("box", (-20, -20, 0), (20, 20, 20))), units=units)


def box_on_post(overhang: float) -> Assembly:
    """The box on a 20×20 post (top z = 0, on a floor), its centre `overhang` beyond the post's edge at x = 10."""
    centre = 10.0 + overhang
    return Assembly("box_on_post", (_floor(), box("post", (-10, -10, -50), (10, 10, 0)),
                                    box("box", (centre - 20, -20, 0), (centre + 20, 20, 20))))


def plank_on_posts(both: bool) -> Assembly:
    """A 200×20×10 plank on 20×20 posts under its ends (or under its -x end only), on a floor."""
    posts = [box("post_a", (-100, -10, -50), (-80, 10, 0))]
    if both:
        posts.append(box("post_b", (80, -10, -50), (100, 10, 0)))
    return Assembly("plank", (_floor(), *posts, box("plank", (-100, -10, 0), (100, 10, 10))))


class TestSettle:
    def test_box_resting_flat_on_a_plate_stays(self, mujoco):
        moved = settle(box_on_plate(), fixed=["plate"], moving=["box"])
        assert set(moved) == {"box"}
        assert moved["box"] < STILL_MM

    def test_box_centred_on_a_narrow_post_stays(self, mujoco):
        # The twin of the overhang below: centre of mass over the 20×20 top.
        assert settle(box_on_post(overhang=-10.0), fixed=["floor", "post"], moving=["box"])["box"] < STILL_MM

    def test_box_with_its_centre_of_mass_beyond_the_post_edge_tips(self, mujoco):
        moved = settle(box_on_post(overhang=15.0), fixed=["floor", "post"], moving=["box"])["box"]
        assert moved > 10 * STILL_MM  # tips over onto the floor: tens of mm

    def test_plank_on_two_posts_stays(self, mujoco):
        fixed = ["floor", "post_a", "post_b"]
        assert settle(plank_on_posts(both=True), fixed=fixed, moving=["plank"])["plank"] < STILL_MM

    def test_plank_on_one_post_at_one_end_falls(self, mujoco):
        moved = settle(plank_on_posts(both=False), fixed=["floor", "post_a"], moving=["plank"])["plank"]
        assert moved > 10 * STILL_MM

    @pytest.mark.parametrize(("degrees", "slides"), [(20.0, False), (35.0, True)])
    def test_friction_holds_a_box_on_an_incline_below_its_angle(self, mujoco, degrees, slides):
        # friction 0.6 holds up to atan(0.6) = 31°; noslip keeps the creep at 20° far below 1 mm.
        tilted = box_on_plate().rotated(Rotation.from_euler("x", degrees, degrees=True).as_matrix())
        moved = settle(tilted, fixed=["plate"], moving=["box"], friction=0.6)["box"]
        assert (moved > STILL_MM) == slides, moved

    def test_up_turns_with_the_assembly(self, mujoco):
        rotation = Rotation.random(random_state=3).as_matrix()
        turned = box_on_plate().rotated(rotation)
        assert settle(turned, ["plate"], ["box"], up=rotation @ (0.0, 0.0, 1.0))["box"] < STILL_MM
        assert settle(turned, ["plate"], ["box"], up=rotation @ (0.0, 0.0, -1.0))["box"] > 100 * STILL_MM

    @pytest.mark.parametrize(("units", "per_metre"), [("mm", 1000.0), ("cm", 100.0), ("m", 1.0)])
    def test_a_lone_box_falls_half_g_t_squared_in_assembly_units(self, mujoco, units, per_metre):
        size = 0.04 * per_metre
        lone = Assembly("lone", (box("box", (0, 0, 0), (size, size, size)),), units=units)
        moved = settle(lone, fixed=[], moving=["box"], seconds=0.5, timestep=0.0005)["box"]
        # Semi-implicit Euler after n steps of h: g h² n (n + 1) / 2 = g (T² + T h) / 2.
        expected_m = 9.81 * (0.5**2 + 0.5 * 0.0005) / 2
        assert moved == pytest.approx(expected_m * per_metre, rel=1e-6)

    def test_parts_named_in_neither_list_are_left_out(self, mujoco):
        # Without the plate (not named), the box has nothing to rest on.
        assert settle(box_on_plate(), fixed=[], moving=["box"])["box"] > 1000 * STILL_MM


class TestRefusals:
    def test_non_convex_part_is_refused_naming_it_and_its_fill(self):
        ell = trimesh.boolean.union([box_mesh((-20, -20, 0), (20, 20, 10)), box_mesh((-20, -20, 10), (-10, 20, 40))],
                                    engine="manifold")
        assembly = Assembly("ell", (box("plate", (-100, -100, -10), (100, 100, 0)), part("bracket", ell)))
        # volume 16000 + 12000 = 28000 mm³; hull 40 × (40·40 − ½·30·30) = 46000 mm³.
        with pytest.raises(InputError, match=r"part 'bracket' fills only 0\.609 of its convex hull"):
            settle(assembly, fixed=["plate"], moving=["bracket"])

    def test_non_convex_fixed_part_is_refused_too(self):
        ell = trimesh.boolean.union([box_mesh((-20, -20, -10), (20, 20, 0)), box_mesh((-20, -20, 0), (-10, 20, 40))],
                                    engine="manifold")
        assembly = Assembly("ell", (part("bracket", ell), box("box", (0, -5, 0), (10, 5, 10))))
        with pytest.raises(InputError, match="'bracket'"):
            settle(assembly, fixed=["bracket"], moving=["box"])

    @pytest.mark.parametrize(("fixed", "moving", "unknown"), [(["plate"], ["boxx"], "boxx"),
                                                             (["plates"], ["box"], "plates")])
    def test_unknown_part_name(self, fixed, moving, unknown):
        with pytest.raises(UnknownPartError, match=f"has no part '{unknown}'"):
            settle(box_on_plate(), fixed=fixed, moving=moving)

    @pytest.mark.parametrize(("kwargs", "match"), [
        ({"fixed": ["plate", "box"], "moving": ["box"]}, "both fixed and moving"),
        ({"fixed": ["plate"], "moving": []}, "no moving parts"),
        ({"fixed": ["plate"], "moving": ["box"], "seconds": 0.0}, "seconds"),
        ({"fixed": ["plate"], "moving": ["box"], "timestep": 0.01}, "timestep"),
        ({"fixed": ["plate"], "moving": ["box"], "density": -1.0}, "density"),
        ({"fixed": ["plate"], "moving": ["box"], "friction": float("nan")}, "friction"),
        ({"fixed": ["plate"], "moving": ["box"], "up": (0, 0, 0)}, "up must be"),
    ])
    def test_bad_arguments(self, kwargs, match):
        with pytest.raises(InputError, match=match):
            settle(box_on_plate(), **kwargs)

    def test_missing_mujoco_names_the_extra(self, monkeypatch):
        monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` now raises ImportError
        with pytest.raises(MissingDependencyError, match=r"pip install 'glare-planner\[sim\]'"):
            settle(box_on_plate(), fixed=["plate"], moving=["box"])


    def test_mujoco_without_its_compiled_modules_names_the_extra(self, monkeypatch):
        # The mujoco 4.0.0 wheel on PyPI: mujoco/__init__.py only.
        monkeypatch.setitem(sys.modules, "mujoco", types.ModuleType("mujoco"))
        monkeypatch.setitem(sys.modules, "mujoco._specs", None)
        with pytest.raises(MissingDependencyError, match=r"without its compiled modules.*glare-planner\[sim\]"):
            settle(box_on_plate(), fixed=["plate"], moving=["box"])

    def test_a_name_string_instead_of_a_list(self):
        with pytest.raises(InputError, match=r"write \['box'\]"):
            settle(box_on_plate(), fixed=["plate"], moving="box")


def test_importing_verify_and_physics_loads_no_mujoco():
    code = "import sys, glare.verify, glare.verify.physics; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_hull_vertices_bound_every_vertex_displacement():
    # settle tracks hull vertices only: a rigid motion's displacement is convex in the point,
    # so no point of the part moves farther than the farthest hull vertex.
    rng = np.random.default_rng(0)
    points = rng.normal(size=(200, 3))
    hull = trimesh.convex.convex_hull(points)
    rotation, shift = Rotation.random(random_state=1).as_matrix(), rng.normal(size=3)
    moved = lambda p: np.linalg.norm(p @ rotation.T + shift - p, axis=1)  # noqa: E731
    assert moved(points).max() == pytest.approx(moved(hull.vertices).max())
