"""Geometric extraction on the built-in examples: the relations the issue asks for."""

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from glare import examples
from glare.errors import UnknownPartError
from glare.model import Assembly, Part, RelationType
from glare.relations import compare, extract_relations
from glare.relations.candidates import candidate_pairs, part_tolerances
from glare.tolerances import TOLERANCES

from .helpers import pair_types

CONG, CONC, SCREW = RelationType.CONGRUENT, RelationType.CONCENTRIC, RelationType.SCREWED
Z = np.array([0.0, 0.0, 1.0])


def _of(model, kind, a, b):
    return [r for r in model.between(a, b) if r.type is kind]


class TestBoltedPlate:
    def test_plate_rests_on_base(self, extracted):
        _, model = extracted("bolted_plate")
        (contact,) = _of(model, CONG, "plate", "base")
        assert abs(contact.direction_for("plate") @ Z) == pytest.approx(1.0)
        assert contact.direction_for("plate") @ Z > 0  # the plate may leave upwards
        assert contact.origin[2] == pytest.approx(20.0)
        # 80 x 60 minus four clearance holes of radius 2.7
        assert contact.region.area == pytest.approx(80 * 60 - 4 * np.pi * 2.7**2, rel=0.01)

    @pytest.mark.parametrize("screw", ["screw", "screw#2", "screw#3", "screw#4"])
    def test_each_screw_screwed_into_base_and_concentric_with_plate(self, extracted, screw):
        _, model = extracted("bolted_plate")
        (screwed,) = _of(model, SCREW, screw, "base")
        (loose,) = _of(model, CONC, screw, "plate")
        assert not _of(model, SCREW, screw, "plate") and not _of(model, CONC, screw, "base")
        for r in (screwed, loose):
            assert r.parts[0] == screw  # the shaft's part comes first
            assert r.direction @ Z == pytest.approx(1.0)  # and leaves upwards, head first
        assert loose.clearance == pytest.approx(0.2, abs=1e-6)
        assert screwed.region.radius == pytest.approx(2.5)
        # shank z 12..28: through the plate (20..28), into the threaded hole (8..20)
        for r, centre in ((loose, 24.0), (screwed, 16.0)):
            assert r.region.interval == pytest.approx((-4.0, 4.0))
            assert r.origin[2] == pytest.approx(centre)
            assert r.region.area == pytest.approx(2 * np.pi * 2.5 * 8.0)
        assert screwed.confidence == 1.0  # declared by the user
        # axes of the two relations coincide
        rel = screwed.origin - loose.origin
        assert np.linalg.norm(rel - (rel @ Z) * Z) < 1e-6

    def test_no_relation_between_screws(self, extracted):
        _, model = extracted("bolted_plate")
        for r in model:
            assert not all(p.startswith("screw") for p in r.parts), r

    def test_matches_truth_exactly(self, extracted):
        _, model = extracted("bolted_plate")
        scores = compare(model, examples.truth("bolted_plate"), max_distance=0.1, max_angle_deg=1.0)
        assert scores["all"]["precision"] == 1.0 and scores["all"]["recall"] == 1.0


class TestShaftBearings:
    def test_coaxial_relations_share_the_z_axis(self, extracted):
        _, model = extracted("shaft_bearings")
        axial = [r for r in model if r.is_axial]
        pairs = {frozenset(r.parts) for r in axial}
        assert pairs == {frozenset(p) for p in [("shaft", "bearing"), ("shaft", "spacer"), ("shaft", "bearing#2"),
                                                  ("bearing", "housing"), ("bearing#2", "housing")]}
        for r in axial:
            assert r.type is CONC
            assert abs(r.direction @ Z) == pytest.approx(1.0, abs=1e-9)
            assert np.linalg.norm(r.origin[:2]) < 1e-6

    def test_loose_shaft_has_no_relation_with_housing_or_cap(self, extracted):
        _, model = extracted("shaft_bearings")
        assert not model.between("shaft", "housing") and not model.between("shaft", "cap")

    def test_congruent_shoulders(self, extracted):
        _, model = extracted("shaft_bearings")
        heights = {}
        for r in model:
            if r.type is CONG:
                assert abs(r.direction @ Z) == pytest.approx(1.0)
                heights[frozenset(r.parts)] = round(float(r.origin[2]), 6)
        assert heights == {
            frozenset(("bearing", "housing")): 5.0, frozenset(("spacer", "bearing")): 15.0,
            frozenset(("bearing#2", "spacer")): 35.0, frozenset(("cap", "housing")): 45.0,
            frozenset(("cap", "bearing#2")): 45.0,
        }


class TestPen:
    TUBES = [("ink_001", "cartridge_001"), ("body_001", "cap_001"), ("button_001", "body_001"),
             ("head_001", "body_001"), ("head_001", "cartridge_001")]

    @pytest.mark.parametrize("pair", TUBES)
    def test_tubes_concentric_along_pen_axis(self, extracted, pair):
        assembly, model = extracted("pen")
        (r,) = _of(model, CONC, *pair)
        # The pen's axis: the long axis of its bounding box, through the body's centre line.
        lo, hi = assembly.bounds
        axis = np.eye(3)[int(np.argmax(hi - lo))]
        assert abs(r.direction @ axis) == pytest.approx(1.0, abs=1e-6)
        body = assembly.part("body_001")
        centre = body.vertices.mean(axis=0)
        rel = r.origin - centre
        assert np.linalg.norm(rel - (rel @ axis) * axis) < 0.05

    def test_head_seats_against_body_and_cartridge(self, extracted):
        _, model = extracted("pen")
        assert _of(model, CONG, "head_001", "body_001") and _of(model, CONG, "head_001", "cartridge_001")


def test_angled_slot_finds_each_ledge_apart(extracted):
    _, model = extracted("angled_slot")
    scores = compare(model, examples.truth("angled_slot"), max_distance=0.1, max_angle_deg=1.0)
    assert scores["congruent"]["recall"] == 1.0 and scores["congruent"]["precision"] == 1.0


@pytest.mark.parametrize("name", ["bolted_plate", "shaft_bearings", "angled_slot", "peg_in_hole", "stack",
                                  "interlocked"])
def test_every_generated_example_matches_truth(extracted, name):
    _, model = extracted(name)
    scores = compare(model, examples.truth(name))
    assert (scores["all"]["precision"], scores["all"]["recall"]) == (1.0, 1.0), (scores["missed"], scores["extra"])


def test_threaded_name_must_exist():
    with pytest.raises(UnknownPartError, match="screw9"):
        extract_relations(examples.load("bolted_plate"), threaded=["screw9"])


def test_relation_records_faces_and_source(extracted):
    assembly, model = extracted("bolted_plate")
    for r in model:
        assert r.source.value == "geometric"
        for name, faces in zip(r.parts, r.faces):
            part = assembly.part(name)
            assert faces and all(part.face(f) for f in faces)


def _box(name, size, at):
    mesh = trimesh.creation.box(size)
    mesh.apply_translation(at)
    return Part(name, mesh.vertices, mesh.faces)


class TestCandidates:
    def test_far_parts_are_no_candidates_touching_ones_are(self):
        parts = [_box("a", (10, 10, 10), (0, 0, 0)), _box("b", (10, 10, 10), (10, 0, 0)),
                 _box("c", (10, 10, 10), (40, 0, 0))]
        assert candidate_pairs(parts, part_tolerances(parts, TOLERANCES)) == [(0, 1)]

    def test_gap_within_margins_is_a_candidate(self):
        parts = [_box("a", (10, 10, 10), (0, 0, 0)), _box("b", (10, 10, 10), (10.5, 0, 0))]
        assert candidate_pairs(parts, np.array([0.1, 0.1]), exact=True) == []
        assert candidate_pairs(parts, np.array([0.3, 0.3]), exact=True) == [(0, 1)]

    def test_boxes_overlap_but_surfaces_far(self):
        # A small cube floating inside a hollow frame's bounding box without touching it.
        ring = trimesh.creation.annulus(r_min=20, r_max=25, height=5)
        parts = [Part("ring", ring.vertices, ring.faces), _box("cube", (2, 2, 2), (0, 0, 0))]
        assert candidate_pairs(parts, np.array([0.2, 0.2])) == [(0, 1)]  # the boxes overlap
        assert candidate_pairs(parts, np.array([0.2, 0.2]), exact=True) == []


def test_stacked_boxes_give_one_congruent_with_overlap_area():
    parts = (_box("base", (40, 40, 10), (0, 0, 0)), _box("top", (20, 30, 10), (15, 0, 10)))
    model = extract_relations(Assembly("stack", parts))
    (r,) = model.relations
    assert r.type is CONG and r.parts == ("base", "top")
    assert r.direction == pytest.approx([0, 0, -1])  # from top into base
    assert r.region.area == pytest.approx(15 * 30)  # the top (x 5..25) overhangs the base (x -20..20)
    assert r.origin == pytest.approx([12.5, 0, 5])


def _rotated_stack(rotation):
    parts = (_box("base", (40, 40, 10), (0, 0, 0)), _box("top", (20, 30, 10), (15, 0, 10)))
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    return Assembly("stack", parts).transformed(matrix)


@pytest.mark.parametrize("rotation", [
    # contact normals exactly on ties of the largest component: (1, -1, 0)/√2 and (1, 1, 1)/√3
    Rotation.from_rotvec([np.pi / 2, 0, 0]) * Rotation.from_rotvec([0, 0, np.pi / 4]),
    Rotation.align_vectors([[1, 1, 1]], [[0, 0, 1]])[0],
    Rotation.from_rotvec([0, np.pi / 2, 0]) * Rotation.from_rotvec([np.pi / 4, 0, 0]),
    *[Rotation.random(random_state=seed) for seed in range(3)],
], ids=["tie-xy", "tie-xyz", "tie-yz", "random0", "random1", "random2"])
def test_contact_found_in_any_pose(rotation):
    matrix = rotation.as_matrix()
    (r,) = extract_relations(_rotated_stack(matrix)).relations
    assert r.region.area == pytest.approx(15 * 30)
    assert r.direction == pytest.approx(matrix @ [0, 0, -1], abs=1e-9)
    assert r.origin == pytest.approx(matrix @ [12.5, 0, 5], abs=1e-9)


def _rotated_truth(truth, rotation):
    from dataclasses import replace

    return truth.with_relations(
        replace(r, origin=rotation @ r.origin, direction=rotation @ r.direction, region=None) for r in truth)


@pytest.mark.parametrize("seed", [3, 4])
@pytest.mark.parametrize("name", ["bolted_plate", "shaft_bearings"])
def test_relations_follow_the_assembly_in_any_pose(name, seed):
    rotation = Rotation.random(random_state=seed).as_matrix()
    assembly = examples.load(name).rotated(rotation)
    truth = examples.truth(name)
    model = extract_relations(assembly, threaded=truth.threaded)
    scores = compare(model, _rotated_truth(truth, rotation), max_distance=0.1, max_angle_deg=1.0)
    assert (scores["all"]["precision"], scores["all"]["recall"]) == (1.0, 1.0), (scores["missed"], scores["extra"])


def test_cylinder_records_without_hole_side_get_it_from_their_triangles():
    from dataclasses import replace

    assembly = examples.load("peg_in_hole")
    open_sides = Assembly(assembly.name, tuple(
        replace(p, faces=tuple(replace(f, is_hole=None) for f in p.faces)) for p in assembly.parts))
    assert pair_types(extract_relations(open_sides)) == pair_types(extract_relations(assembly))
