"""STEP reading: face classification, instances, nested placements, tessellation."""

from pathlib import Path

import numpy as np
import pytest

from glare.io import load_assembly
from glare.io.step import read_step
from glare.model import SurfaceType

DATA = Path(__file__).parents[1] / "data"


@pytest.fixture(scope="module")
def block_assembly():
    return load_assembly(DATA / "block_with_hole.step")


def _faces(part, surface):
    return [f for f in part.faces if f.surface is SurfaceType(surface)]


class TestFaceClassification:
    """``block``: 40 x 30 x 10 centred at 0, hole r 3 along z at (5, 0), hole r 2 along y at x -10."""

    def test_exact_counts(self, block_assembly):
        block = block_assembly.part("block")
        counts = {s.value: len(_faces(block, s)) for s in SurfaceType}
        assert counts == {"plane": 6, "cylinder": 2, "cone": 0, "sphere": 0, "torus": 0, "bspline": 0, "other": 0}

    def test_planes_have_outward_normals_at_the_faces(self, block_assembly):
        block = block_assembly.part("block")
        got = sorted((tuple(np.round(f.direction, 9) + 0.0), float(f.origin @ f.direction)) for f in _faces(block, "plane"))
        half = {0: 20.0, 1: 15.0, 2: 5.0}
        want = sorted((tuple(float(s) * np.eye(3)[k]), half[k]) for k in range(3) for s in (-1, 1))
        assert [g[0] for g in got] == [w[0] for w in want]
        np.testing.assert_allclose([g[1] for g in got], [w[1] for w in want], atol=1e-9)

    def test_cylinders_radius_axis_and_hole(self, block_assembly):
        block = block_assembly.part("block")
        by_radius = {round(f.radius, 9): f for f in _faces(block, "cylinder")}
        assert set(by_radius) == {2.0, 3.0}
        z_hole, y_hole = by_radius[3.0], by_radius[2.0]
        assert abs(z_hole.direction @ [0, 0, 1]) == pytest.approx(1.0, abs=1e-12)
        assert abs(y_hole.direction @ [0, 1, 0]) == pytest.approx(1.0, abs=1e-12)
        # the axis passes through the hole centre lines
        np.testing.assert_allclose(z_hole.origin[:2], [5.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(y_hole.origin[[0, 2]], [-10.0, 0.0], atol=1e-9)
        assert z_hole.is_hole and y_hole.is_hole
        pin = _faces(block_assembly.part("pin"), "cylinder")
        assert len(pin) == 1 and pin[0].radius == pytest.approx(2.5) and pin[0].is_hole is False

    def test_areas_from_the_mesh(self, block_assembly):
        block = block_assembly.part("block")
        z_hole = next(f for f in _faces(block, "cylinder") if f.radius == pytest.approx(3.0))
        assert z_hole.area == pytest.approx(2 * np.pi * 3 * 10, rel=2e-3)
        top = next(f for f in _faces(block, "plane") if f.direction[2] > 0.5)
        assert top.area == pytest.approx(40 * 30 - np.pi * 9, rel=2e-3)

    def test_triangle_ranges_partition_the_mesh(self, block_assembly):
        for part in block_assembly:
            ranges = sorted(f.triangles for f in part.faces)
            assert ranges[0][0] == 0 and ranges[-1][1] == len(part.triangles)
            assert all(a[1] == b[0] for a, b in zip(ranges, ranges[1:]))
            for f in part.faces:
                assert (part.face_ids[f.triangles[0]:f.triangles[1]] == f.index).all()

    def test_winding_is_outward_and_mesh_closed(self, block_assembly):
        block = block_assembly.part("block")
        mesh = block.mesh
        assert mesh.is_watertight
        exact = 40 * 30 * 10 - np.pi * 9 * 10 - np.pi * 4 * 30
        assert mesh.volume == pytest.approx(exact, rel=2e-3)
        normals = mesh.face_normals
        for f in _faces(block, "plane"):
            assert normals[f.triangles[0]:f.triangles[1]] @ f.direction == pytest.approx(1.0, abs=1e-9)

    @pytest.mark.parametrize("deflection", [0.01, 0.0005])
    def test_chordal_error_is_relative_to_part_size(self, deflection):
        # a loose angular limit, so the relative chordal deflection decides the mesh density
        pin = read_step(DATA / "block_with_hole.step", deflection=deflection, angular_deflection=3.0).part("pin")
        side = next(f for f in pin.faces if f.surface == "cylinder")
        tris = pin.triangles[side.triangles[0]:side.triangles[1]]
        v = pin.vertices
        # every vertex lies on the analytic cylinder r 2.5 about (5, 0)
        np.testing.assert_allclose(np.hypot(v[tris, 0] - 5, v[tris, 1]), 2.5, atol=1e-9)
        mids = (v[tris] + v[np.roll(tris, 1, axis=1)]) / 2
        sag = 2.5 - np.hypot(mids[..., 0] - 5, mids[..., 1]).min()
        assert 0.2 * deflection * pin.diagonal < sag <= deflection * pin.diagonal * (1 + 1e-6)


class TestAssemblyStructure:
    def test_instances_are_separate_parts_in_place(self):
        assembly = load_assembly(DATA / "instanced.step")
        assert assembly.names == ["base", "peg", "peg#2"]
        peg, peg2 = assembly.part("peg"), assembly.part("peg#2")
        # (y extent: the polygon of the circle sits inside it by at most the chordal deflection)
        np.testing.assert_allclose(peg.bounds, [[-12, -2, 5], [-8, 2, 15]], atol=0.01)
        np.testing.assert_allclose(peg2.bounds, [[8, -2, 5], [12, 2, 15]], atol=0.01)
        # one tessellation, moved: the same triangles 20 mm apart
        np.testing.assert_array_equal(peg.triangles, peg2.triangles)
        np.testing.assert_allclose(peg2.vertices - peg.vertices, np.tile([20.0, 0, 0], (len(peg.vertices), 1)), atol=1e-9)
        # faces move with their instance
        axis_points = sorted(round(float(f.origin[0]), 6) for p in (peg, peg2) for f in p.faces if f.surface == "cylinder")
        assert axis_points == [-10.0, 10.0]

    def test_nested_locations_compose(self):
        cube = load_assembly(DATA / "nested.step").part("cube")
        np.testing.assert_allclose(cube.bounds.mean(axis=0), [100.0, 10.0, 0.0], atol=1e-6)
        np.testing.assert_allclose(cube.bounds[1] - cube.bounds[0], [2, 2, 2], atol=1e-6)

    def test_several_solids_in_one_shape_get_suffixes(self, tmp_path):
        from OCP.BRep import BRep_Builder
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        from OCP.gp import gp_Pnt
        from OCP.TopoDS import TopoDS_Compound

        from glare.io.step import write_step

        pair, builder = TopoDS_Compound(), BRep_Builder()
        builder.MakeCompound(pair)
        for x in (0.0, 3.0):
            builder.Add(pair, BRepPrimAPI_MakeBox(gp_Pnt(x - 0.5, -0.5, -0.5), 1.0, 1.0, 1.0).Shape())
        write_step([("pair", pair)], tmp_path / "pair.step")
        assembly = read_step(tmp_path / "pair.step")
        assert assembly.names == ["pair", "pair_s1"]
        assert sorted(round(p.bounds.mean(axis=0)[0]) for p in assembly) == [0, 3]


def test_helical_faces_are_flagged_and_lofts_are_not():
    import build123d as b3d

    from glare.io.step import shape_to_part

    helix = b3d.Helix(pitch=1.0, height=6.0, radius=3.0)
    profile = b3d.Plane(origin=helix @ 0, z_dir=helix % 0) * b3d.RegularPolygon(radius=0.3, side_count=3)
    thread = shape_to_part(b3d.sweep(profile, path=helix, is_frenet=True).solids()[0].wrapped, "thread")
    flanks = [f for f in thread.faces if f.surface is SurfaceType.BSPLINE]
    assert len(flanks) == 3 and all(f.helical for f in flanks)
    loft = b3d.loft([b3d.Circle(3), b3d.Pos(0, 0, 5) * b3d.Ellipse(4, 2)])
    side = [f for f in shape_to_part(loft.solids()[0].wrapped, "loft").faces if f.surface is SurfaceType.BSPLINE]
    assert len(side) == 1 and not side[0].helical
