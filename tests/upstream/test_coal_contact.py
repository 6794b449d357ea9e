"""Upstream behaviour we work around: coal reports touching faces as a collision.

The planner shrinks every mesh by half the contact tolerance because of this. When coal
stops reporting touch as collision, this test starts passing, xfail(strict) turns that into a
failure, and the workaround can be reviewed.
"""

import coal
import numpy as np
import pytest
import trimesh


def _bvh(mesh):
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(mesh.faces), len(mesh.vertices))
    model.addVertices(np.asarray(mesh.vertices, dtype=np.float64))
    model.addTriangles(np.asarray(mesh.faces, dtype=np.int32))
    model.endModel()
    return model


@pytest.mark.xfail(strict=True, reason="coal 3.0.3: mesh-mesh collide reports touching faces as colliding")
def test_touching_faces_do_not_collide():
    a = _bvh(trimesh.creation.box(extents=(1, 1, 1)))
    b = _bvh(trimesh.creation.box(extents=(1, 1, 1)))
    here, there = coal.Transform3s(), coal.Transform3s()
    there.setTranslation(np.array([1.0, 0.0, 0.0]))
    request = coal.CollisionRequest()
    request.security_margin = -1e-6
    assert not coal.collide(a, here, b, there, request, coal.CollisionResult())
