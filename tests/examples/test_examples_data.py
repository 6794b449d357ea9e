"""Built-in examples: names, STEP round trip, true relations that match the geometry."""

import numpy as np
import pytest

from glare import examples
from glare.errors import InputError, UnknownPartError
from glare.io.relations_json import relations_to_dict
from glare.io.step import read_step, write_step
from glare.model import RelationType, SurfaceType

NAMES = {
    "bolted_plate": ["base", "plate", "screw", "screw#2", "screw#3", "screw#4"],
    "shaft_bearings": ["housing", "bearing", "spacer", "bearing#2", "cap", "shaft"],
    "angled_slot": ["block", "slider"],
    "peg_in_hole": ["block", "peg"],
    "stack": ["bottom", "middle", "top"],
    "interlocked": ["link_a", "link_b"],
    "pen": ["head_001", "cartridge_001", "body_001", "button_001", "cap_001", "ink_001"],
    "beam": ["0", "1", "2", "3", "6"],
}
BREP = [n for n in NAMES if n != "beam"]


def test_names_and_parts():
    assert examples.names() == list(NAMES)
    for name, parts in NAMES.items():
        assembly = examples.load(name)
        assert assembly.names == parts
        assert assembly.source == f"example:{name}"


def test_unknown_example_lists_the_names():
    with pytest.raises(UnknownPartError, match="bolted_plate"):
        examples.load("teapot")


def test_pen_is_the_real_pen():
    body = examples.load("pen").part("body_001")
    np.testing.assert_allclose(body.bounds[:, 0], [16.68455, 186.68455], atol=1e-5)
    assert sorted(round(f.radius, 6) for f in body.faces if f.surface is SurfaceType.CYLINDER) == [12.0, 15.0]


@pytest.fixture(scope="module")
def build():
    from glare.examples import build

    return build


def _bounds(shape) -> np.ndarray:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(shape, box, False, False)
    lo, hi = box.CornerMin(), box.CornerMax()
    return np.array([[lo.X(), lo.Y(), lo.Z()], [hi.X(), hi.Y(), hi.Z()]])


@pytest.mark.parametrize("name", [n for n in NAMES if n not in ("pen", "beam")])
def test_step_round_trip_keeps_names_count_and_positions(tmp_path, build, name):
    parts, truth = build.build(name)
    path = write_step(parts, tmp_path / f"{name}.step", name=name)
    back = read_step(path)
    committed = examples.load(name)
    assert back.names == committed.names == NAMES[name]
    for (_, shape), part, stored in zip(parts, back.parts, committed.parts):
        # within the chordal deflection of the tessellation
        tol = 0.002 * part.diagonal + 1e-6
        np.testing.assert_allclose(part.bounds, _bounds(shape), atol=tol)
        # the committed STEP is what the builder makes now (not stale)
        np.testing.assert_allclose(stored.bounds, part.bounds, atol=1e-6)
    assert relations_to_dict(examples.truth(name)) == relations_to_dict(truth)


def _plane(part, normal, point, tol):
    """Whether `part` has a planar face with outward `normal` through `point`."""
    return any(
        f.surface is SurfaceType.PLANE and f.direction @ normal > 1 - 1e-9 and abs((point - f.origin) @ normal) < tol
        for f in part.faces
    )


def _cylinders(part, axis, point, tol):
    """Radii of `part`'s cylinders whose axis is parallel to `axis` and passes through `point`."""
    out = []
    for f in part.faces:
        if f.surface is SurfaceType.CYLINDER and abs(f.direction @ axis) > 1 - 1e-9:
            offset = point - f.origin
            if np.linalg.norm(offset - (offset @ axis) * axis) < tol:
                out.append(f.radius)
    return out


@pytest.mark.parametrize("name", BREP)
def test_truth_matches_the_brep_faces(name):
    assembly, truth = examples.load(name), examples.truth(name)
    assert len(truth) > 0
    tol = 1e-3 if name == "pen" else 1e-6  # real CAD: the pen's axes wander by up to 6e-4 mm
    for r in truth:
        a, b = (assembly.part(p) for p in r.parts)
        if r.type is RelationType.CONGRUENT:
            # the direction points from b into a: a's face looks along -d, b's along +d
            assert _plane(a, -r.direction, r.origin, tol), (name, r.parts, "a")
            assert _plane(b, r.direction, r.origin, tol), (name, r.parts, "b")
        else:
            ra, rb = _cylinders(a, r.direction, r.origin, tol), _cylinders(b, r.direction, r.origin, tol)
            assert any(abs(abs(x - y) - r.clearance) < tol for x in ra for y in rb), (name, r.parts, ra, rb)
        if r.type is RelationType.SCREWED:
            assert set(r.parts) & truth.threaded


def test_every_example_has_truth():
    for name in NAMES:
        assert isinstance(examples.truth(name).threaded, frozenset)
    with pytest.raises(InputError):
        examples.truth("nothing")


def _sweep_hits(assembly, moving: str, direction, length: float) -> bool:
    """Whether translating part `moving` along `direction` by `length` hits the other part of
    the two-part `assembly`, as the independent checker (exact booleans) judges a plan that
    does just that and then lifts the other part away."""
    from glare.model import Plan, Primitive, Step
    from glare.verify import validate

    direction = tuple(float(x) for x in np.asarray(direction) / np.linalg.norm(direction))
    (fixed,) = [n for n in assembly.names if n != moving]
    steps = (Step(index=0, part=moving, level=0, sdof="lin", direction=direction, distance=length,
                  primitives=(Primitive("pull", direction, length), Primitive("put"))),
             Step(index=1, part=fixed, level=1, sdof="free", direction=(0.0, 0.0, 1.0), distance=1.0,
                  primitives=(Primitive("move", (0.0, 0.0, 1.0), 1.0), Primitive("put"))))
    return not validate(assembly, Plan(assembly.name, "test", tuple(assembly.names), True, steps)).valid


def _sphere(n):
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def test_interlocked_links_cannot_be_translated_apart():
    assembly = examples.load("interlocked")
    directions = np.vstack([np.eye(3), -np.eye(3), _sphere(60)])
    assert all(_sweep_hits(assembly, "link_a", d, 120.0) for d in directions)


def test_angled_slider_leaves_only_along_the_slot():
    assembly = examples.load("angled_slot")
    u = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6), 0.0])
    assert not _sweep_hits(assembly, "slider", u, 150.0)
    v = np.array([-u[1], u[0], 0.0])
    for d in (-u, v, -v, np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])):
        assert _sweep_hits(assembly, "slider", d, 150.0), d
