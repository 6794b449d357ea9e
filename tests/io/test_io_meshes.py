"""Mesh input and output: part folders, ASAP poses, scene files, GLB export."""

import itertools

import manifold3d
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from glare import examples
from glare.io import export_glb, load_assembly
from glare.io.meshes import pose_matrix, write_mesh_folder


def _solid(part):
    mesh = manifold3d.Mesh(vert_properties=part.vertices.astype(np.float32), tri_verts=part.triangles.astype(np.uint32))
    return manifold3d.Manifold(mesh)


class TestAsap:
    def test_pose_matrix_is_scipy_xyz_radians(self):
        state = [1.0, -2.0, 3.0, 0.3, -1.1, 2.0]
        matrix = pose_matrix(state)
        np.testing.assert_allclose(matrix[:3, :3], Rotation.from_euler("xyz", state[3:]).as_matrix())
        np.testing.assert_allclose(matrix[:3, 3], state[:3])

    def test_beam_poses_make_parts_touch_without_overlap(self):
        beam = examples.load("beam")
        assert beam.names == ["0", "1", "2", "3", "6"]
        solids = {p.name: _solid(p) for p in beam}
        for a, b in itertools.combinations(beam.names, 2):
            overlap = (solids[a] ^ solids[b]).volume()
            assert overlap < 1e-4 * min(solids[a].volume(), solids[b].volume()), (a, b, overlap)
        # the four joints touch: some vertices of one part lie on the other's surface
        for a, b in [("0", "2"), ("1", "3"), ("2", "6"), ("3", "6")]:
            lo, hi = beam.part(b).bounds
            near = beam.part(a).vertices
            near = near[((near > lo - 0.01) & (near < hi + 0.01)).all(axis=1)]
            _, distance, _ = trimesh.proximity.closest_point(beam.part(b).mesh, near)
            assert (distance < 2e-3).sum() >= 8, (a, b, distance.min())

    def test_raw_meshes_would_overlap(self, tmp_path):
        # without the config.json poses the parts lie on top of each other at the origin
        folder = tmp_path / "raw"
        folder.mkdir()
        for mesh in examples.path("beam").glob("*.obj"):
            (folder / mesh.name).write_bytes(mesh.read_bytes())
        raw = load_assembly(folder)
        assert (_solid(raw.part("0")) ^ _solid(raw.part("1"))).volume() > 1.0


class TestFoldersAndScenes:
    def test_obj_folder_round_trip(self, tmp_path):
        plate = examples.load("bolted_plate")
        write_mesh_folder(plate, tmp_path / "parts")
        back = load_assembly(tmp_path / "parts")
        assert sorted(back.names) == sorted(plate.names)
        for part in plate:
            other = back.part(part.name)
            assert other.faces == ()
            assert len(other.triangles) == len(part.triangles)
            np.testing.assert_allclose(other.bounds, part.bounds, atol=1e-6)

    def test_glb_export_one_node_per_part(self, tmp_path):
        pen = examples.load("pen")
        path = export_glb(pen, tmp_path / "pen.glb")
        scene = trimesh.load_scene(path)
        assert sorted(scene.graph.nodes_geometry) == sorted(pen.names)
        back = load_assembly(path)
        for part in pen:
            np.testing.assert_allclose(back.part(part.name).bounds, part.bounds, atol=1e-4)

    def test_obj_with_several_objects(self, tmp_path):
        text = (
            "o left\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
            "o right\nv 5 0 0\nv 6 0 0\nv 5 1 0\nv 5 0 1\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n"
        )
        path = tmp_path / "two.obj"
        path.write_text(text)
        assembly = load_assembly(path)
        assert sorted(assembly.names) == ["left", "right"]
        np.testing.assert_allclose(assembly.part("right").bounds, [[5, 0, 0], [6, 1, 1]])
        assert all(len(p.triangles) == 4 for p in assembly)

    def test_single_stl_is_one_part(self, tmp_path):
        path = tmp_path / "bracket.stl"
        path.write_bytes(trimesh.creation.box((1, 2, 3)).export(file_type="stl"))
        assembly = load_assembly(path)
        assert assembly.names == ["bracket"]
        assert assembly.parts[0].mesh.volume == pytest.approx(6.0)
