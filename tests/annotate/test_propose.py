"""Two picked faces -> a proposed relation (the annotator's "add relation")."""

from __future__ import annotations

import numpy as np
import pytest

from glare.annotate import propose_relation
from glare.errors import InputError, UnknownPartError
from glare.model import SurfaceType

from .helpers import BORE, face_where


def _faces(assembly):
    block, plate, peg = (assembly.part(n) for n in ("block", "plate", "peg"))
    return {
        "block_bottom": (block, face_where(block, SurfaceType.PLANE, (0, 0, -1))),
        "block_top": (block, face_where(block, SurfaceType.PLANE, (0, 0, 1))),
        "block_side": (block, face_where(block, SurfaceType.PLANE, (1, 0, 0))),
        "plate_top": (plate, face_where(plate, SurfaceType.PLANE, (0, 0, 1))),
        "plate_bore": (plate, face_where(plate, SurfaceType.CYLINDER)),
        "peg_wall": (peg, face_where(peg, SurfaceType.CYLINDER)),
        "peg_top": (peg, face_where(peg, SurfaceType.PLANE, (0, 0, 1))),
    }


def test_touching_planes_become_congruent_with_their_overlap(assembly):
    f = _faces(assembly)
    proposal = propose_relation(*f["block_bottom"], *f["plate_top"])
    r = proposal.relation
    assert r.type == "congruent" and r.parts == ("block", "plate") and r.source == "user"
    # The contact normal points from b (plate) into a (block): the block may leave along +z.
    np.testing.assert_allclose(r.direction, [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(r.origin, [7, 7, 10], atol=1e-6)
    assert r.region.area == pytest.approx(100.0, rel=1e-6)
    assert sorted(map(tuple, np.round(r.region.polygon, 6))) == [(2, 2, 10), (2, 12, 10), (12, 2, 10), (12, 12, 10)]


def test_swapping_the_picks_flips_the_normal(assembly):
    f = _faces(assembly)
    r = propose_relation(*f["plate_top"], *f["block_bottom"]).relation
    assert r.parts == ("plate", "block")
    np.testing.assert_allclose(r.direction, [0, 0, -1], atol=1e-9)


def test_coaxial_cylinders_become_concentric_and_screwed_when_threaded(assembly):
    f = _faces(assembly)
    r = propose_relation(*f["peg_wall"], *f["plate_bore"]).relation
    assert r.type == "concentric"
    assert abs(r.direction @ [0, 0, 1]) == pytest.approx(1.0)
    # The peg sticks out above the plate, so it leaves along +z.
    assert r.direction[2] > 0
    np.testing.assert_allclose(r.origin[:2], BORE[:2], atol=1e-6)
    assert r.region.interval[1] - r.region.interval[0] == pytest.approx(10.0, abs=1e-6)
    assert r.region.radius == pytest.approx(4.8) and r.clearance == pytest.approx(0.2)
    assert propose_relation(*f["peg_wall"], *f["plate_bore"], threaded={"peg"}).relation.type == "screwed"


@pytest.mark.parametrize(
    ("a", "b", "match"),
    [
        ("block_top", "plate_top", "not opposite"),
        ("peg_top", "block_bottom", "apart"),
        ("block_side", "plate_bore", "cannot relate a plane face to a cylinder face"),
    ],
)
def test_faces_that_cannot_relate_say_why(assembly, a, b, match):
    f = _faces(assembly)
    with pytest.raises(InputError, match=match):
        propose_relation(*f[a], *f[b])


def test_same_part_and_unknown_face_are_refused(assembly):
    block, face = _faces(assembly)["block_top"]
    with pytest.raises(InputError, match="two parts"):
        propose_relation(block, face, block, face)
    with pytest.raises(UnknownPartError, match="no face 99"):
        propose_relation(block, 99, *_faces(assembly)["plate_top"])
    with pytest.raises(InputError, match="no face data"):
        propose_relation(block, -1, *_faces(assembly)["plate_top"])
