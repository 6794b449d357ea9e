"""Meshes without B-rep: patches, and the same relations as from the B-rep."""

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from glare import examples
from glare.io import load_assembly
from glare.io.meshes import write_mesh_folder
from glare.model import Part, SurfaceType
from glare.relations import compare, extract_relations, segment_patches

from .helpers import declared_threads, pair_types


@pytest.mark.parametrize("name", ["bolted_plate", "shaft_bearings", "angled_slot", "peg_in_hole", "stack",
                                  "interlocked", "pen"])
def test_obj_export_gives_same_relations_as_brep(extracted, tmp_path, name):
    assembly, brep = extracted(name)
    write_mesh_folder(assembly, tmp_path)
    meshes = load_assembly(tmp_path)
    assert all(not p.faces for p in meshes.parts)
    mesh = extract_relations(meshes, threaded=declared_threads(name))
    assert pair_types(mesh) == pair_types(brep)
    scores = compare(mesh, brep, max_distance=0.05, max_angle_deg=0.5)
    assert scores["all"]["recall"] == 1.0 and scores["all"]["precision"] == 1.0


def _patched(mesh, name="x"):
    return segment_patches(Part(name, mesh.vertices, mesh.faces))


class TestSegmentPatches:
    def test_tube_gives_two_cylinders_and_two_annuli(self):
        patched = _patched(trimesh.creation.annulus(r_min=2.0, r_max=3.0, height=4.0, sections=24))
        cylinders = sorted((f for f in patched.faces if f.surface is SurfaceType.CYLINDER), key=lambda f: f.radius)
        assert [f.surface for f in patched.faces].count(SurfaceType.PLANE) == 2
        assert [round(f.radius, 9) for f in cylinders] == [2.0, 3.0]
        assert [f.is_hole for f in cylinders] == [True, False]
        for f in cylinders:
            assert abs(f.direction[2]) == pytest.approx(1.0)
            assert np.linalg.norm(f.origin[:2]) < 1e-9

    def test_faces_are_contiguous_ranges_matching_face_ids(self):
        mesh = trimesh.creation.annulus(r_min=1.0, r_max=2.5, height=3.0, sections=16)
        part = Part("tube", mesh.vertices, mesh.faces)
        patched = segment_patches(part)
        stops = 0
        for face in patched.faces:
            start, stop = face.triangles
            assert start == stops and stop > start
            assert (patched.face_ids[start:stop] == face.index).all()
            stops = stop
        assert stops == len(part.triangles)
        # the same triangles, only reordered; vertices untouched
        assert np.array_equal(patched.vertices, part.vertices)
        key = lambda t: sorted(map(tuple, np.sort(t, axis=1)))
        assert key(patched.triangles) == key(part.triangles)
        assert (part.face_ids == -1).all()  # input not modified

    def test_areas_add_up(self):
        mesh = trimesh.creation.cylinder(radius=1.5, height=2.0, sections=20)
        patched = _patched(mesh)
        assert sum(f.area for f in patched.faces) == pytest.approx(mesh.area)

    def test_sphere_is_neither_plane_nor_cylinder(self):
        patched = _patched(trimesh.creation.icosphere(subdivisions=2))
        assert {f.surface for f in patched.faces} == {SurfaceType.OTHER}

    def test_cone_is_not_a_cylinder(self):
        patched = _patched(trimesh.creation.cone(radius=2.0, height=5.0, sections=24))
        assert SurfaceType.CYLINDER not in {f.surface for f in patched.faces}

    def test_rounded_box_gives_planes_and_fillet_cylinders(self):
        # A 2D rounded rectangle extruded: four flat sides tangent to four quarter cylinders.
        import shapely

        outline = shapely.box(-10, -5, 10, 5).buffer(2.0, quad_segs=6)
        mesh = trimesh.creation.extrude_polygon(outline, height=4.0)
        patched = _patched(mesh)
        fillets = [f for f in patched.faces if f.surface is SurfaceType.CYLINDER]
        assert len(fillets) == 4
        assert all(f.radius == pytest.approx(2.0, rel=1e-6) and f.is_hole is False for f in fillets)
        assert [f.surface for f in patched.faces].count(SurfaceType.PLANE) == 6

    @pytest.mark.parametrize("seed", [0, 1, 2])
    def test_cylinder_found_in_any_pose(self, seed):
        rotation = Rotation.random(random_state=seed).as_matrix()
        mesh = trimesh.creation.cylinder(radius=0.8, height=6.0, sections=18)
        mesh.apply_transform(np.block([[rotation, np.array([[3.0], [-2.0], [7.0]])], [np.zeros((1, 3)), np.ones((1, 1))]]))
        (cylinder,) = [f for f in _patched(mesh).faces if f.surface is SurfaceType.CYLINDER]
        assert cylinder.radius == pytest.approx(0.8)
        assert abs(cylinder.direction @ rotation[:, 2]) == pytest.approx(1.0)

    def test_parts_without_faces_are_segmented_by_extract(self):
        assembly = examples.load("beam")
        assert all(not p.faces for p in assembly.parts)
        model = extract_relations(assembly)
        assert len(model) and all(r.faces[0] and r.faces[1] for r in model)
