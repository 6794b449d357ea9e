"""Small assemblies built from trimesh primitives, and hand-made relations."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from glare.model import Assembly, Part, Relation, RelationalModel


def part(name: str, mesh: trimesh.Trimesh) -> Part:
    return Part(name, mesh.vertices, mesh.faces)


def box(name: str, lo, hi) -> Part:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    mesh = trimesh.creation.box(extents=hi - lo)
    mesh.apply_translation((lo + hi) / 2)
    return part(name, mesh)


def relation(kind: str, a: str, b: str, origin, direction) -> Relation:
    return Relation(kind, (a, b), origin, direction)


@pytest.fixture
def two_boxes() -> Assembly:
    """Box ``b`` resting on box ``a`` (touching on z = 10), with box ``c`` beside ``a``."""
    return Assembly("boxes", (box("a", (0, 0, 0), (10, 10, 10)), box("b", (0, 0, 10), (10, 10, 20)),
                              box("c", (10, 0, 0), (20, 10, 10))))


@pytest.fixture
def screw_in_block() -> tuple[Assembly, RelationalModel]:
    """A cylinder r 2.5 (a screw at nominal size) in a hole r 2.2 of a block, head on top.

    The shank overlaps the hole wall by 0.3 mm, as modelled threads do in real CAD.
    """
    block = trimesh.creation.box(extents=(30, 30, 20))
    block.apply_translation((0, 0, 10))
    hole = trimesh.creation.cylinder(radius=2.2, height=16, sections=48)
    hole.apply_translation((0, 0, 12))
    block = block.difference(hole, engine="manifold")
    shank = trimesh.creation.cylinder(radius=2.5, height=12, sections=48)
    shank.apply_translation((0, 0, 14))
    head = trimesh.creation.cylinder(radius=4.5, height=3, sections=48)
    head.apply_translation((0, 0, 21.5))
    screw = shank.union(head, engine="manifold")
    assembly = Assembly("screwed", (part("block", block), part("screw", screw)))
    relations = RelationalModel((relation("screwed", "screw", "block", (0, 0, 14), (0, 0, 1)),
                                 relation("congruent", "screw", "block", (0, 0, 20), (0, 0, 1))),
                                threaded=frozenset({"screw"}))
    return assembly, relations
