"""Where two parts can meet along a motion: the convex hulls narrow what their boxes allow.

A plate leaving a large base obliquely (the generator turns whole assemblies by a random
rotation) has a box that meets the base's box over hundreds of millimetres, while their
convex hulls part after a few. The checker only samples where the hulls can meet; that
must never leave out a travel at which the two really overlap.
"""

import numpy as np
import trimesh

from glare.tolerances import TOLERANCES
from glare.verify.solids import solid
from glare.verify.validate import _box_interval, _hull_interval

from .shapes import box_mesh, part


TURN = trimesh.transformations.rotation_matrix(0.6, (1.0, 1.0, 0.0))


def _turned(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    return mesh.apply_transform(TURN)


def test_an_oblique_lift_is_judged_only_while_the_hulls_can_meet():
    base = solid(part("base", _turned(box_mesh((-300, -300, -20), (300, 300, 0)))))
    plate = solid(part("plate", _turned(box_mesh((-40, -40, 0), (40, 40, 8)))))
    up = TURN[:3, :3] @ np.array([0.0, 0.0, 1.0])
    d = up + np.array([0.6, 0.0, 0.0])  # 30-odd degrees off the contact normal
    d /= np.linalg.norm(d)
    q_lo, q_hi = base.span(d)
    m_lo, m_hi = plate.span(d)
    gap = TOLERANCES.contact
    box = _box_interval(plate, base, d, q_lo - m_hi, q_hi - m_lo, gap)
    hull = _hull_interval(plate, base, d, *box, gap)
    assert box[0] <= hull[0] <= hull[1] <= box[1]
    assert hull[1] < 0.05 * box[1]
    # Exact booleans: no overlap anywhere the interval leaves out.
    for t in np.linspace(max(hull[1], 0.0) + 1e-6, box[1], 40):
        assert (plate.manifold.translate(tuple(t * d)) ^ base.manifold).volume() < 1e-6


def test_a_motion_into_the_base_keeps_its_interval():
    base = solid(part("base", box_mesh((-300, -300, -20), (300, 300, 0))))
    plate = solid(part("plate", box_mesh((-40, -40, 0), (40, 40, 8))))
    d = np.array([0.0, 0.6, -0.8])
    q_lo, q_hi = base.span(d)
    m_lo, m_hi = plate.span(d)
    box = _box_interval(plate, base, d, q_lo - m_hi, q_hi - m_lo, 1e-3)
    hull = _hull_interval(plate, base, d, *box, 1e-3)
    assert hull[0] <= 0.0 < 10.0 < hull[1]
    assert (plate.manifold.translate(tuple(5.0 * d)) ^ base.manifold).volume() > 1.0
