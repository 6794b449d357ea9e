"""Parts and assemblies: triangle meshes in the world frame plus their B-rep faces.

Dataclasses only, no I/O. Readers in :mod:`glare.io` build these.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from ..errors import DuplicatePartError, EmptyAssemblyError, InvalidMeshError, UnknownPartError

if TYPE_CHECKING:
    import trimesh

__all__ = ["SurfaceType", "Face", "Part", "Assembly", "readonly"]


class SurfaceType(enum.StrEnum):
    PLANE = "plane"
    CYLINDER = "cylinder"
    CONE = "cone"
    SPHERE = "sphere"
    TORUS = "torus"
    BSPLINE = "bspline"
    OTHER = "other"


def readonly(array, dtype) -> np.ndarray:
    """A C-contiguous copy of `array` that cannot be written, so no derived cache goes stale."""
    out = np.array(array, dtype=dtype, copy=True, order="C")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class Face:
    """One B-rep face (or one planar/cylindrical patch found on a mesh).

    Attributes
    ----------
    index : int
        Face id; equals the values in ``Part.face_ids`` for its triangles.
    surface : SurfaceType
    area : float
        Surface area in units².
    triangles : (int, int)
        ``[start, stop)`` range of this face's triangles in ``Part.triangles``.
    origin : (3,) float
        Plane: a point on the plane. Cylinder/cone: a point on the axis. Sphere/torus: centre.
        Other surfaces: the centroid of the face.
    direction : (3,) float
        Plane: unit normal pointing out of the material. Cylinder/cone/torus: unit axis.
        Zero vector where undefined.
    radius : float
        Cylinder/sphere radius (cone: radius at `origin`; torus: major radius). NaN otherwise.
    is_hole : bool or None
        Cylinder/cone: True when the material lies outside the surface (a bore), False for
        a shaft. None for other surfaces.
    helical : bool
        True when the face looks like a modelled thread (helical B-spline sweep).
    """

    index: int
    surface: SurfaceType
    area: float
    triangles: tuple[int, int]
    origin: np.ndarray
    direction: np.ndarray
    radius: float = float("nan")
    is_hole: bool | None = None
    helical: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "surface", SurfaceType(self.surface))
        object.__setattr__(self, "origin", readonly(self.origin, np.float64).reshape(3))
        object.__setattr__(self, "direction", readonly(self.direction, np.float64).reshape(3))
        object.__setattr__(self, "triangles", (int(self.triangles[0]), int(self.triangles[1])))


@dataclass(frozen=True)
class Part:
    """A rigid part: a triangle mesh in the world frame and the faces it came from.

    Attributes
    ----------
    name : str
        Unique within its assembly (STEP label, mesh file stem, ``bolt#2`` for instances).
    vertices : (n, 3) float64
        World-frame coordinates in assembly units.
    triangles : (m, 3) int64
        Vertex indices, counter-clockwise seen from outside.
    face_ids : (m,) int64
        Face id of each triangle; -1 where unknown.
    faces : tuple of Face
        B-rep faces (or mesh patches); empty for meshes that were not segmented.
    source : str
        Where the part came from (file path, STEP label path).
    """

    name: str
    vertices: np.ndarray
    triangles: np.ndarray
    face_ids: np.ndarray | None = None
    faces: tuple[Face, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        vertices = np.asarray(self.vertices, dtype=np.float64)
        triangles = np.asarray(self.triangles, dtype=np.int64)
        if vertices.ndim != 2 or vertices.shape[1:] != (3,):
            raise InvalidMeshError(f"part {self.name!r}: vertices must have shape (n, 3), got {vertices.shape}")
        if triangles.ndim != 2 or triangles.shape[1:] != (3,) or len(triangles) == 0:
            raise InvalidMeshError(
                f"part {self.name!r} has no triangles (shape {triangles.shape}); "
                "export it again as a closed surface mesh"
            )
        if not np.isfinite(vertices.sum()) and not np.isfinite(vertices).all():
            rows = np.flatnonzero(~np.isfinite(vertices).all(axis=1))[:5].tolist()
            raise InvalidMeshError(
                f"part {self.name!r} has NaN or infinite coordinates in vertices {rows}; repair the mesh and reload"
            )
        if triangles.min() < 0 or triangles.max() >= len(vertices):
            raise InvalidMeshError(
                f"part {self.name!r} has triangle indices outside 0..{len(vertices) - 1}; the mesh file is corrupt"
            )
        face_ids = np.full(len(triangles), -1, np.int64) if self.face_ids is None else self.face_ids
        face_ids = np.asarray(face_ids, dtype=np.int64)
        if face_ids.shape != (len(triangles),):
            raise InvalidMeshError(f"part {self.name!r}: face_ids has shape {face_ids.shape}, expected ({len(triangles)},)")
        object.__setattr__(self, "vertices", readonly(vertices, np.float64))
        object.__setattr__(self, "triangles", readonly(triangles, np.int64))
        object.__setattr__(self, "face_ids", readonly(face_ids, np.int64))
        object.__setattr__(self, "faces", tuple(self.faces))

    @cached_property
    def mesh(self) -> trimesh.Trimesh:
        """The part as a :class:`trimesh.Trimesh` (built once, not processed, so indices stay)."""
        import trimesh  # on use: `import glare` and the CLI's start do without it

        return trimesh.Trimesh(self.vertices, self.triangles, process=False, validate=False)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: axis-aligned min and max corners."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    @property
    def diagonal(self) -> float:
        """Bounding-box diagonal: the characteristic length for ISO 2768 tolerances."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    def face(self, index: int) -> Face:
        for face in self.faces:
            if face.index == index:
                return face
        raise UnknownPartError(f"part {self.name!r} has no face {index}")

    def transformed(self, matrix: np.ndarray, name: str | None = None) -> "Part":
        """A copy moved by the homogeneous (4, 4) `matrix`; face parameters move with it."""
        matrix = np.asarray(matrix, dtype=np.float64)
        rotation, offset = matrix[:3, :3], matrix[:3, 3]
        faces = tuple(
            Face(
                index=f.index, surface=f.surface, area=f.area, triangles=f.triangles,
                origin=rotation @ f.origin + offset, direction=rotation @ f.direction,
                radius=f.radius, is_hole=f.is_hole, helical=f.helical,
            )
            for f in self.faces
        )
        return Part(
            name=self.name if name is None else name,
            vertices=self.vertices @ rotation.T + offset,
            triangles=self.triangles,
            face_ids=self.face_ids,
            faces=faces,
            source=self.source,
        )

    def translated(self, offset) -> "Part":
        matrix = np.eye(4)
        matrix[:3, 3] = np.asarray(offset, dtype=np.float64)
        return self.transformed(matrix)


@dataclass(frozen=True)
class Assembly:
    """Named parts in one world frame.

    Attributes
    ----------
    name : str
    parts : tuple of Part
        Unique names; order is the source's order.
    units : str
        Length unit of every coordinate (``"mm"`` for STEP).
    source : str
        Path the assembly was read from, or ``"example:<name>"``.
    warnings : tuple of str
        Human-readable notes on what loading found but got past (parser warnings, skipped
        shapes, unit conversion), one line each; empty when there were none. Kept by
        :meth:`transformed`, :meth:`subset` and :meth:`replace_part`.
    """

    name: str
    parts: tuple[Part, ...]
    units: str = "mm"
    source: str = ""
    warnings: tuple[str, ...] = ()
    _index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        parts = tuple(self.parts)
        if not parts:
            raise EmptyAssemblyError(f"assembly {self.name!r} from {self.source or 'memory'} has no parts")
        index: dict[str, int] = {}
        for i, part in enumerate(parts):
            if part.name in index:
                raise DuplicatePartError(
                    f"assembly {self.name!r} has two parts named {part.name!r}; part names must be unique"
                )
            index[part.name] = i
        object.__setattr__(self, "parts", parts)
        warnings = (self.warnings,) if isinstance(self.warnings, str) else tuple(str(w) for w in self.warnings)
        object.__setattr__(self, "warnings", warnings)
        object.__setattr__(self, "_index", index)

    def __len__(self) -> int:
        return len(self.parts)

    def __iter__(self):
        return iter(self.parts)

    def __contains__(self, name: str) -> bool:
        return name in self._index

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parts]

    def part(self, name: str) -> Part:
        try:
            return self.parts[self._index[name]]
        except KeyError:
            close = [n for n in self._index if name.lower() in n.lower()][:5]
            hint = f"; did you mean {', '.join(close)}?" if close else f"; parts are {', '.join(list(self._index)[:10])}"
            raise UnknownPartError(f"assembly {self.name!r} has no part {name!r}{hint}") from None

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: axis-aligned bounds of all parts."""
        b = np.array([p.bounds for p in self.parts])
        return np.array([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])

    @property
    def diagonal(self) -> float:
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    def transformed(self, matrix: np.ndarray) -> "Assembly":
        """The whole assembly moved rigidly by a (4, 4) matrix."""
        return replace(self, parts=tuple(p.transformed(matrix) for p in self.parts))

    def rotated(self, rotation: np.ndarray) -> "Assembly":
        matrix = np.eye(4)
        matrix[:3, :3] = rotation
        return self.transformed(matrix)

    def subset(self, names) -> "Assembly":
        """The assembly restricted to `names` (kept in source order)."""
        wanted = set(names)
        for name in wanted:
            self.part(name)
        return replace(self, parts=tuple(p for p in self.parts if p.name in wanted))

    def replace_part(self, part: Part) -> "Assembly":
        self.part(part.name)
        return replace(self, parts=tuple(part if p.name == part.name else p for p in self.parts))
