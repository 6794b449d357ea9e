"""Assemblies in the layout of the Fusion 360 Gallery assembly data set.

One folder per assembly (AutodeskAILab/Fusion360GalleryDataset, ``docs/assembly.md``):
``assembly.json`` plus one geometry file per body, named by the body's id
(``<body_id>.step``, ``.obj``, ``.smt``; also ``.png`` pictures). The parts of
``assembly.json`` this reader uses::

    {
      "root": {"component": "<component id>", "bodies": {"<body id>": {"is_visible": true}}},
      "components": {"<component id>": {"name": "...", "bodies": ["<body id>", ...]}},
      "bodies": {"<body id>": {"name": "Body1", "step": "<body id>.step", "obj": "<body id>.obj"}},
      "occurrences": {"<occurrence id>": {"name": "...", "component": "<component id>",
                      "is_visible": true, "bodies": {"<body id>": {"is_visible": true}},
                      "transform": {"origin": {"x":, "y":, "z":}, "x_axis": {...},
                                    "y_axis": {...}, "z_axis": {...}}}},
      "tree": {"root": {"<occurrence id>": {"<child occurrence id>": {}}}}
    }

The root component's bodies sit in the world frame. Every occurrence in ``tree`` places its
bodies with its ``transform`` (columns x, y, z axis and origin) relative to its parent
occurrence, so a body's world pose is the product of the transforms down its path in the
tree, as the data set's ``tools/assembly_graph`` composes them. Hidden occurrences and bodies
(``is_visible`` false) are skipped, as those tools do. Joints, contacts and holes are not read.

Lengths in the data set are centimetres: origins and OBJ vertices are scaled to mm. A body's
STEP file declares its own unit, which :func:`~glare.io.step.read_step` converts to mm. Body
files are read in their own frame once, however many occurrences place them: STEP when the
folder has it (B-rep faces), else OBJ; a body with only ``.smt`` (the Autodesk kernel's own
format) is skipped with a warning. Parts are named by the body's name, made unique with
``#2``, ``#3``, ... (a body file with several solids gives ``name``, ``name_s1``, ...).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import ConfigError, EmptyAssemblyError, MissingPathError
from ..model.assembly import Assembly, Part
from ..tolerances import mm_per_unit
from .formats import GALLERY_FILE
from .meshes import read_scene_file
from .step import read_step, unique_name
from .step_folder import merge_notes

__all__ = ["read_gallery_assembly", "transform_matrix", "GALLERY_FILE"]

#: Lengths of the data set (assembly.json and OBJ files) are centimetres: mm per cm.
_MM_PER_CM = mm_per_unit("cm")

# How far the axes of a transform may be from orthonormal and still count as a rotation.
# The data set writes them with about 1e-15 relative error (lengths of 1.0000000000000024);
# 1e-6 is far above that and far below any intended scale (a mm/cm mix-up is 10x).
_ROTATION_TOLERANCE = 1e-6


def _vector(value, where: str) -> np.ndarray:
    """(3,) float from ``{"x": .., "y": .., "z": ..}``."""
    try:
        out = np.array([float(value[k]) for k in ("x", "y", "z")])
    except (TypeError, KeyError, ValueError):
        raise ConfigError(f"{where} must be an object with numbers x, y and z, got {value!r}") from None
    if not np.isfinite(out).all():
        raise ConfigError(f"{where} has a NaN or infinite component: {value!r}")
    return out


def transform_matrix(transform, where: str = "transform", scale: float = 1.0) -> np.ndarray:
    """(4, 4) float rigid matrix of a data-set transform, its origin multiplied by `scale`.

    Parameters
    ----------
    transform : dict
        ``{"origin", "x_axis", "y_axis", "z_axis"}``, each ``{"x", "y", "z"}``: the axes are
        the matrix's first three columns, the origin its last.
    where : str
        Names the transform in error messages.
    scale : float
        Length of the origin's unit in the output unit (10 for cm to mm).

    Returns
    -------
    (4, 4) float
        The axes made exactly orthonormal (they are written with rounding error).

    Raises
    ------
    ConfigError
        If a field is missing or not numeric, or the axes are not a rotation (scaled, sheared
        or mirrored).

    Examples
    --------
    >>> turn = {"origin": {"x": 1, "y": 0, "z": 0}, "x_axis": {"x": 0, "y": 1, "z": 0},
    ...         "y_axis": {"x": -1, "y": 0, "z": 0}, "z_axis": {"x": 0, "y": 0, "z": 1}}
    >>> (transform_matrix(turn, scale=10.0) @ [1.0, 0.0, 0.0, 1.0]).round(9).tolist()
    [10.0, 1.0, 0.0, 1.0]
    """
    if not isinstance(transform, dict):
        raise ConfigError(f"{where} must be an object with origin, x_axis, y_axis and z_axis, got {transform!r}")
    missing = [k for k in ("origin", "x_axis", "y_axis", "z_axis") if k not in transform]
    if missing:
        raise ConfigError(f"{where} lacks {', '.join(missing)}; a transform needs origin, x_axis, y_axis and z_axis")
    axes = np.column_stack([_vector(transform[k], f"{where}.{k}") for k in ("x_axis", "y_axis", "z_axis")])
    gram_error = float(np.abs(axes.T @ axes - np.eye(3)).max())
    determinant = float(np.linalg.det(axes))
    if gram_error > _ROTATION_TOLERANCE or determinant < 0:
        kind = "mirrored" if determinant < 0 and gram_error <= _ROTATION_TOLERANCE else "scaled or sheared"
        lengths = ", ".join(f"{x:.6g}" for x in np.linalg.norm(axes, axis=0))
        raise ConfigError(
            f"{where} is not a rotation: its axes are {kind} (lengths {lengths}, determinant {determinant:.6g}); "
            "glare needs rigid placements: give unit, perpendicular, right-handed x/y/z axes"
        )
    u, _, vt = np.linalg.svd(axes)
    matrix = np.eye(4)
    matrix[:3, :3] = u @ vt
    matrix[:3, 3] = _vector(transform["origin"], f"{where}.origin") * scale
    return matrix


def _load_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path} is not valid JSON ({exc}); download or export it again") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must hold a JSON object with root, components and bodies, got {type(data).__name__}")
    return data


def _field(mapping, key: str, kind: type, where: str, hint: str):
    value = mapping.get(key) if isinstance(mapping, dict) else None
    if not isinstance(value, kind):
        got = "nothing" if value is None else type(value).__name__
        raise ConfigError(f"{where} needs {key!r} ({kind.__name__}), got {got}; {hint}")
    return value


def _visible(entry) -> bool:
    return not isinstance(entry, dict) or entry.get("is_visible", True) is not False


class _Bodies:
    """Body files of one folder, each read once in its own frame (mm)."""

    def __init__(self, folder: Path, bodies: dict, where: Path, deflection: float, angular_deflection: float):
        self.folder, self.bodies, self.where = folder, bodies, where
        self.deflection, self.angular_deflection = deflection, angular_deflection
        self.cache: dict[str, tuple[Part, ...]] = {}
        self.notes: list[tuple[str, str]] = []
        self.smt_only: list[str] = []

    def _candidates(self, body_id: str, body: dict, kinds: tuple[str, ...]) -> list[Path]:
        out = []
        for kind in kinds:
            named = body.get(kind)
            if isinstance(named, str) and named:
                out.append(self.folder / Path(named).name)
            out.append(self.folder / f"{body_id}.{kind}")
            if kind == "step":
                out.append(self.folder / f"{body_id}.stp")
        return list(dict.fromkeys(out))

    def _body(self, body_id) -> dict:
        if not isinstance(body_id, str) or body_id not in self.bodies:
            raise ConfigError(
                f"{self.where} refers to body {body_id!r}, which is not in its 'bodies'; the file is incomplete: "
                "download the assembly again"
            )
        body = self.bodies[body_id]
        return body if isinstance(body, dict) else {}

    def name(self, body_id: str) -> str:
        name = self._body(body_id).get("name")
        return name.strip() if isinstance(name, str) and name.strip() else body_id

    def parts(self, body_id: str) -> tuple[Part, ...]:
        """The body's solids (STEP) or its mesh (OBJ, scaled to mm), in its own frame; () if skipped."""
        if body_id in self.cache:
            return self.cache[body_id]
        body = self._body(body_id)
        step = next((p for p in self._candidates(body_id, body, ("step",)) if p.is_file()), None)
        obj = next((p for p in self._candidates(body_id, body, ("obj",)) if p.is_file()), None)
        if step is not None:
            assembly = read_step(step, deflection=self.deflection, angular_deflection=self.angular_deflection)
            self.notes += [(step.name, w) for w in assembly.warnings]
            parts = assembly.parts
        elif obj is not None:
            mesh = read_scene_file(obj)
            vertices = np.concatenate([p.vertices for p in mesh.parts]) * _MM_PER_CM
            offsets = np.cumsum([0] + [len(p.vertices) for p in mesh.parts[:-1]])
            triangles = np.concatenate([p.triangles + o for p, o in zip(mesh.parts, offsets)])
            parts = (Part(name=self.name(body_id), vertices=vertices, triangles=triangles, source=str(obj)),)
        elif any(p.is_file() for p in self._candidates(body_id, body, ("smt",))):
            self.smt_only.append(self.name(body_id))
            parts = ()
        else:
            looked = ", ".join(p.name for p in self._candidates(body_id, body, ("step", "obj", "smt")))
            raise MissingPathError(
                f"{self.folder}: body {self.name(body_id)!r} ({body_id}) has no geometry file (looked for {looked}); "
                "put the assembly's STEP or OBJ files next to assembly.json"
            )
        self.cache[body_id] = parts
        return parts


def read_gallery_assembly(folder, *, deflection: float = 0.002, angular_deflection: float = 0.3) -> Assembly:
    """Read a Fusion 360 Gallery assembly folder: ``assembly.json`` and one file per body.

    Parameters
    ----------
    folder : str or Path
        Holds ``assembly.json`` and ``<body_id>.step`` / ``.obj`` (``.smt`` alone is skipped).
    deflection, angular_deflection : float
        Tessellation deflections of STEP bodies, as for :func:`glare.io.step.read_step`.

    Returns
    -------
    Assembly
        In mm: first the root component's bodies, then each occurrence's bodies in tree order.
        Its ``warnings`` note skipped hidden or ``.smt``-only bodies and the body files' own
        warnings.

    Raises
    ------
    ConfigError
        If ``assembly.json`` is not JSON, lacks ``root``/``components``/``bodies`` (or
        ``tree`` while it has occurrences), names an occurrence, component or body it does
        not define, or has a transform that is not a rotation.
    MissingPathError
        If a body has no geometry file in the folder.
    EmptyAssemblyError
        If no visible body has readable geometry.
    CorruptCadError, InvalidMeshError
        From the body files, naming the file.
    """
    folder = Path(folder)
    path = folder / GALLERY_FILE
    if not path.is_file():
        raise MissingPathError(f"{path} does not exist; a Fusion 360 Gallery assembly folder holds assembly.json")
    data = _load_json(path)
    hint = "it is not a Fusion 360 Gallery assembly.json, or is incomplete: download the assembly again"
    root = _field(data, "root", dict, str(path), hint)
    components = _field(data, "components", dict, str(path), hint)
    bodies = _Bodies(folder, _field(data, "bodies", dict, str(path), hint), path, deflection, angular_deflection)
    occurrences = data.get("occurrences") or {}
    if not isinstance(occurrences, dict):
        raise ConfigError(f"{path}: 'occurrences' must be an object of occurrence id to occurrence; {hint}")
    tree = data.get("tree")
    if tree is None and occurrences:
        raise ConfigError(f"{path} has occurrences but no 'tree' to place them in; {hint}")
    tree_root = _field(tree, "root", dict, f"{path}: 'tree'", hint) if tree is not None else {}
    scale = _MM_PER_CM
    used: dict[str, int] = {}
    parts: list[Part] = []
    hidden = 0

    def place(body_id: str, matrix: np.ndarray) -> None:
        base = bodies.name(body_id)
        for k, part in enumerate(bodies.parts(body_id)):
            name = unique_name(base if k == 0 else f"{base}_s{k}", used)
            parts.append(replace(part.transformed(matrix), name=name))

    def component_bodies(component_id, where: str) -> list:
        if not isinstance(component_id, str) or component_id not in components:
            raise ConfigError(f"{where} names component {component_id!r}, which is not in 'components'; {hint}")
        listed = components[component_id].get("bodies", []) if isinstance(components[component_id], dict) else []
        if not isinstance(listed, (list, dict)):
            raise ConfigError(f"{path}: component {component_id!r} has 'bodies' that is not a list; {hint}")
        return list(listed)

    def body_entries(owner: dict, component_id, where: str) -> list[str]:
        nonlocal hidden
        if isinstance(owner.get("bodies"), dict):
            entries = owner["bodies"]
            shown = [b for b, entry in entries.items() if _visible(entry)]
            hidden += len(entries) - len(shown)
            return shown
        return component_bodies(component_id, where) if component_id is not None else []

    def walk(subtree: dict, parent: np.ndarray, trail: str) -> None:
        nonlocal hidden
        for occurrence_id, children in subtree.items():
            where = f"{path}: occurrence {occurrence_id!r}{trail}"
            occurrence = occurrences.get(occurrence_id)
            if not isinstance(occurrence, dict):
                raise ConfigError(
                    f"{path}: 'tree' names occurrence {occurrence_id!r}, which is not in 'occurrences'; {hint}"
                )
            label = occurrence.get("name", occurrence_id)
            if not _visible(occurrence):
                hidden += 1
                continue
            if "transform" not in occurrence:
                raise ConfigError(f"{where} ({label}) lacks 'transform', which places it in its parent; {hint}")
            world = parent @ transform_matrix(occurrence["transform"], f"{where} ({label}) transform", scale)
            for body_id in body_entries(occurrence, occurrence.get("component"), where):
                place(body_id, world)
            if not isinstance(children, dict):
                raise ConfigError(
                    f"{path}: 'tree' entry of {occurrence_id!r} must be an object of child occurrences; {hint}"
                )
            walk(children, world, f" in {label}")

    for body_id in body_entries(root, root.get("component"), f"{path}: 'root'"):
        place(body_id, np.eye(4))
    walk(tree_root, np.eye(4), "")

    notes = list(merge_notes(bodies.notes, "body files"))
    if bodies.smt_only:
        names = ", ".join(dict.fromkeys(bodies.smt_only))
        notes.append(
            f"skipped {len(bodies.smt_only)} bod(ies) that have only an .smt file, which glare cannot read: {names}; "
            "download the STEP or OBJ files of the assembly to include them"
        )
    if hidden:
        notes.append(f"skipped {hidden} hidden occurrence(s) or bod(ies) (is_visible false in assembly.json)")
    if not parts:
        raise EmptyAssemblyError(f"{folder} gave no parts: {'; '.join(notes) or 'assembly.json places no bodies'}")
    return Assembly(name=folder.name, parts=tuple(parts), units="mm", source=str(folder), warnings=tuple(notes))

