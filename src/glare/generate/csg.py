"""A small constructive solid geometry tree, evaluated twice: to a mesh and to a B-rep.

Generated parts are described once as boxes, cylinders and prisms combined by union and
difference and placed by rigid transforms. :func:`to_manifold` turns a tree into a
manifold3d solid (fast booleans, the per-part meshes and the overlap self-check);
:func:`to_occ` turns the same tree into an OCP solid (the STEP file, exact cylinders).

Tessellation is conservative so that meshes never overlap where the exact solids only
touch: a cylinder of material is an inscribed polygon, a cylindrical hole a circumscribed
one. Every mesh therefore lies inside its exact solid, and disjoint exact solids give
disjoint meshes; a zero-clearance fit shows up as a gap of about ``r (pi / n)^2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np

__all__ = [
    "Shape", "Box", "Cylinder", "Prism", "Union", "Difference", "Placed",
    "rigid", "rotation_to", "segments_for", "to_manifold", "to_occ", "manifold_arrays",
]


def rigid(rotation=None, translation=None) -> np.ndarray:
    """(4, 4) homogeneous matrix from a (3, 3) rotation and a (3,) translation."""
    matrix = np.eye(4)
    if rotation is not None:
        matrix[:3, :3] = np.asarray(rotation, dtype=np.float64)
    if translation is not None:
        matrix[:3, 3] = np.asarray(translation, dtype=np.float64)
    return matrix


def rotation_to(axis) -> np.ndarray:
    """(3, 3) rotation taking +z onto the unit vector `axis` (shortest arc)."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ a)
    if c > 1.0 - 1e-12:
        return np.eye(3)
    if c < -1.0 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    v = np.cross(z, a)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def segments_for(radius: float) -> int:
    """Polygon segments for a circle of `radius` (mm): 24 for small pins up to 64 for bores."""
    return int(np.clip(8 * np.ceil(np.sqrt(max(radius, 0.1)) * 1.6), 24, 64))


class Shape:
    """Base of the tree. Shapes are immutable; :meth:`moved` returns a placed copy."""

    def moved(self, matrix) -> "Placed":
        return Placed(self, np.asarray(matrix, dtype=np.float64))

    def at(self, translation, rotation=None) -> "Placed":
        return self.moved(rigid(rotation, translation))


@dataclass(frozen=True, eq=False)
class Box(Shape):
    """Axis-aligned box with edge lengths `size` (3,) centred at `center` (3,), mm."""

    size: tuple
    center: tuple = (0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class Cylinder(Shape):
    """Cylinder of `radius` along +z from ``base`` (3,) to ``base + height * z``."""

    radius: float
    height: float
    base: tuple = (0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class Prism(Shape):
    """Extrusion of the counter-clockwise polygon `outline` (k, 2) along +z by `height`, from `z0`."""

    outline: tuple
    height: float
    z0: float = 0.0


@dataclass(frozen=True, eq=False)
class Union(Shape):
    children: tuple


@dataclass(frozen=True, eq=False)
class Difference(Shape):
    """`base` minus every shape in `tools`."""

    base: Shape
    tools: tuple


@dataclass(frozen=True, eq=False)
class Placed(Shape):
    shape: Shape
    matrix: np.ndarray


# --------------------------------------------------------------------------- manifold3d


def to_manifold(shape: Shape, matrix: np.ndarray | None = None, *, cutting: bool = False) -> manifold3d.Manifold:
    """Evaluate `shape` to a manifold3d solid (mm).

    `cutting` is True inside a difference's tools: cylinders are then circumscribed, so a
    hole's polygon contains the exact circle (see the module docstring).
    """
    matrix = np.eye(4) if matrix is None else matrix
    if isinstance(shape, Placed):
        return to_manifold(shape.shape, matrix @ shape.matrix, cutting=cutting)
    if isinstance(shape, Union):
        parts = [to_manifold(c, matrix, cutting=cutting) for c in shape.children]
        return manifold3d.Manifold.batch_boolean(parts, manifold3d.OpType.Add)
    if isinstance(shape, Difference):
        base = to_manifold(shape.base, matrix, cutting=cutting)
        tools = [to_manifold(t, matrix, cutting=not cutting) for t in shape.tools]
        return manifold3d.Manifold.batch_boolean([base, *tools], manifold3d.OpType.Subtract)
    if isinstance(shape, Box):
        solid = manifold3d.Manifold.cube(tuple(float(s) for s in shape.size), center=True).translate(
            tuple(float(c) for c in shape.center))
    elif isinstance(shape, Cylinder):
        n = segments_for(shape.radius)
        radius = shape.radius / np.cos(np.pi / n) if cutting else shape.radius
        solid = manifold3d.Manifold.cylinder(float(shape.height), float(radius), float(radius), n).translate(
            tuple(float(c) for c in shape.base))
    elif isinstance(shape, Prism):
        section = manifold3d.CrossSection([np.asarray(shape.outline, dtype=np.float64)])
        solid = manifold3d.Manifold.extrude(section, float(shape.height)).translate((0.0, 0.0, float(shape.z0)))
    else:
        raise TypeError(f"unknown shape {type(shape).__name__}")
    if np.allclose(matrix, np.eye(4)):
        return solid
    return solid.transform(matrix[:3, :4])


def manifold_arrays(solid: manifold3d.Manifold) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) float64 and triangles (m, 3) int64 of a manifold solid."""
    mesh = solid.to_mesh()
    return np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3], np.asarray(mesh.tri_verts, dtype=np.int64)


# --------------------------------------------------------------------------- OCP


def _trsf(matrix: np.ndarray):
    from OCP.gp import gp_Trsf

    trsf = gp_Trsf()
    m = matrix
    trsf.SetValues(m[0, 0], m[0, 1], m[0, 2], m[0, 3],
                   m[1, 0], m[1, 1], m[1, 2], m[1, 3],
                   m[2, 0], m[2, 1], m[2, 2], m[2, 3])
    return trsf


def _transformed(shape, matrix: np.ndarray):
    if np.allclose(matrix, np.eye(4)):
        return shape
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform

    return BRepBuilderAPI_Transform(shape, _trsf(matrix), True).Shape()


def _shape_list(shapes):
    from OCP.collections import List_TopoDS_Shape

    out = List_TopoDS_Shape()
    for s in shapes:
        out.Append(s)
    return out


def _boolean(op, arguments, tools):
    builder = op()
    builder.SetArguments(_shape_list(arguments))
    builder.SetTools(_shape_list(tools))
    builder.SetRunParallel(False)
    builder.Build()
    if not builder.IsDone():
        raise RuntimeError("OCCT boolean failed")
    return builder.Shape()


def to_occ(shape: Shape, matrix: np.ndarray | None = None):
    """Evaluate `shape` to an OCP ``TopoDS_Shape`` (mm), exact cylinders, unified faces."""
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain

    result = _occ(shape, np.eye(4) if matrix is None else matrix)
    inner = shape
    while isinstance(inner, Placed):
        inner = inner.shape
    if isinstance(inner, (Union, Difference)):
        # Booleans split coplanar faces; merge them so one design face is one B-rep face.
        unify = ShapeUpgrade_UnifySameDomain(result, True, True, False)
        unify.Build()
        result = unify.Shape()
    return result


def _occ(shape: Shape, matrix: np.ndarray):
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakePrism
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Vec

    if isinstance(shape, Placed):
        return _occ(shape.shape, matrix @ shape.matrix)
    if isinstance(shape, Union):
        children = [_occ(c, matrix) for c in shape.children]
        return children[0] if len(children) == 1 else _boolean(BRepAlgoAPI_Fuse, children[:1], children[1:])
    if isinstance(shape, Difference):
        return _boolean(BRepAlgoAPI_Cut, [_occ(shape.base, matrix)], [_occ(t, matrix) for t in shape.tools])
    if isinstance(shape, Box):
        size = np.asarray(shape.size, dtype=np.float64)
        corner = np.asarray(shape.center, dtype=np.float64) - size / 2
        solid = BRepPrimAPI_MakeBox(gp_Pnt(*corner), *size).Shape()
    elif isinstance(shape, Cylinder):
        axes = gp_Ax2(gp_Pnt(*(float(c) for c in shape.base)), gp_Dir(0.0, 0.0, 1.0))
        solid = BRepPrimAPI_MakeCylinder(axes, float(shape.radius), float(shape.height)).Shape()
    elif isinstance(shape, Prism):
        polygon = BRepBuilderAPI_MakePolygon()
        for x, y in np.asarray(shape.outline, dtype=np.float64):
            polygon.Add(gp_Pnt(x, y, float(shape.z0)))
        polygon.Close()
        face = BRepBuilderAPI_MakeFace(polygon.Wire(), True).Face()
        solid = BRepPrimAPI_MakePrism(face, gp_Vec(0.0, 0.0, float(shape.height))).Shape()
    else:
        raise TypeError(f"unknown shape {type(shape).__name__}")
    return _transformed(solid, matrix)
