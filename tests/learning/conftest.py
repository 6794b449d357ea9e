"""Tiny hand-made pairs with known relations for the learning tests."""

import numpy as np
import pytest
import trimesh

from glare.model import Assembly, Part, Region, Relation, RelationalModel



def _part(name: str, mesh: trimesh.Trimesh) -> Part:
    return Part(name=name, vertices=mesh.vertices, triangles=mesh.faces)


@pytest.fixture(scope="session")
def stacked_boxes():
    """A 6x6x3 block resting centred on a 10x10x5 base: one congruent contact at z = 5."""
    base = trimesh.creation.box(extents=(10, 10, 5))
    base.apply_translation((5, 5, 2.5))
    top = trimesh.creation.box(extents=(6, 6, 3))
    top.apply_translation((5, 5, 6.5))
    assembly = Assembly("stack", (_part("base", base), _part("top", top)))
    square = np.array([[2, 2, 5], [8, 2, 5], [8, 8, 5], [2, 8, 5]], float)
    relation = Relation("congruent", ("top", "base"), origin=(5, 5, 5), direction=(0, 0, 1),
                        region=Region(polygon=square, area=36.0))
    return assembly, RelationalModel((relation,))


@pytest.fixture(scope="session")
def pin_in_plate():
    """A radius-2 pin through a radius-2 hole of a 20x20x5 plate: one concentric relation."""
    plate = trimesh.creation.box(extents=(20, 20, 5))
    plate.apply_translation((0, 0, 2.5))
    hole = trimesh.creation.cylinder(radius=2.0, height=12, sections=48)
    hole.apply_translation((0, 0, 2.5))
    plate = plate.difference(hole)
    pin = trimesh.creation.cylinder(radius=2.0, height=15, sections=48)
    pin.apply_translation((0, 0, 5.0))                       # z from -2.5 to 12.5
    assembly = Assembly("pin", (_part("plate", plate), _part("pin", pin)))
    relation = Relation("concentric", ("pin", "plate"), origin=(0, 0, 2.5), direction=(0, 0, 1),
                        region=Region(interval=(-2.5, 2.5), radius=2.0, area=2 * np.pi * 2 * 5))
    return assembly, RelationalModel((relation,))
