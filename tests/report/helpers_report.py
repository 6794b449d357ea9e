"""Helpers of tests/report: small assemblies built from trimesh primitives, and the pens of FreeCAD-APLAN."""

from pathlib import Path

import numpy as np
import trimesh

from glare.model import Assembly, Part, Plan, Primitive, Step

DATA = Path(__file__).parent / "data"


def box_part(name, size, center) -> Part:
    mesh = trimesh.creation.box(size)
    mesh.apply_translation(center)
    return Part(name, mesh.vertices, mesh.faces)


def make_row() -> Assembly:
    """Three unit cubes along x with gaps: left, middle, right."""
    return Assembly("row", tuple(box_part(n, (1, 1, 1), (2.0 * i, 0, 0)) for i, n in enumerate(["left", "middle", "right"])))


def lift_plan(assembly: Assembly, order, direction=(0, 0, 1), success=True, unremoved=()) -> Plan:
    steps = tuple(
        Step(index=i, part=name, level=i, sdof="fits", direction=direction, distance=2.0,
             primitives=(Primitive("pull", direction, 2.0), Primitive("put")))
        for i, name in enumerate(order)
    )
    return Plan(assembly.name, "test", tuple(assembly.names), success, steps, unremoved=tuple(unremoved))


def red_mask(image: np.ndarray) -> np.ndarray:
    """Pixels of the highlight colour (any shade of it)."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return (r > 110) & (r > 2.2 * g) & (r > 1.6 * b)
