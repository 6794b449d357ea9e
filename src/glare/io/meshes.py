"""Assemblies from triangle meshes: part folders, ASAP folders, multi-object scene files.

* A folder of per-part ``*.obj``/``*.stl``/``*.ply`` already in the assembled pose; each file
  is one part named by its stem.
* An ASAP folder: part meshes in their own frames plus ``config.json`` mapping each part id to
  ``final_state = [x, y, z, rx, ry, rz]``, the assembled pose with scipy Euler ``'xyz'``
  angles in radians.
* One ``*.glb``/``*.gltf``/``*.obj`` holding several objects, one part each (node or object
  name); a single ``*.stl``/``*.ply`` is a one-part assembly.

trimesh parses the files; none of its exceptions leave this module, bad input becomes an
:class:`~glare.errors.InputError` naming the file. Meshes get ``faces=()``: patch detection
belongs to :mod:`glare.relations`.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from ..errors import (
    ConfigError,
    CorruptCadError,
    DuplicatePartError,
    EmptyAssemblyError,
    InputError,
    InvalidMeshError,
    UnknownPartError,
)
from ..model.assembly import Assembly, Part
from .atomic import atomic_write_bytes
from .formats import MESH_SUFFIXES, SCENE_SUFFIXES

__all__ = [
    "MESH_SUFFIXES", "SCENE_SUFFIXES",
    "read_mesh_folder", "read_asap_folder", "read_scene_file",
    "pose_matrix", "write_glb", "write_mesh_folder",
]

log = logging.getLogger(__name__)



def _load_scene(path: Path) -> trimesh.Scene:
    """Parse `path` into a scene, keeping vertex order and one geometry per object."""
    try:
        if path.suffix.lower() == ".obj":
            # trimesh groups OBJ faces by material by default; we want one geometry per object.
            loaded = trimesh.load_scene(path, process=False, split_objects=True, group_material=False)
        else:
            loaded = trimesh.load_scene(path, process=False)
    except Exception as exc:  # trimesh raises anything from ValueError to struct.error on bad files
        raise CorruptCadError(
            f"{path} could not be read as a {path.suffix.lstrip('.').upper()} mesh ({type(exc).__name__}: {exc}); "
            "the file is corrupt, truncated or not what its extension says"
        ) from None
    return loaded


def _scene_meshes(path: Path, scene: trimesh.Scene) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, vertices (n, 3), triangles (m, 3)) per geometry node, in the scene's world frame."""
    out = []
    # Keep the file's order (trimesh's node set is unordered): by geometry, then node name.
    rank = {name: i for i, name in enumerate(scene.geometry)}
    nodes = sorted(scene.graph.nodes_geometry, key=lambda n: (rank.get(scene.graph[n][1], len(rank)), str(n)))
    for node in nodes:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry.get(geometry_name)
        if not isinstance(geometry, trimesh.Trimesh):
            log.warning("%s: object %r is not a triangle mesh (%s); skipped", path, node, type(geometry).__name__)
            continue
        vertices = np.asarray(geometry.vertices, dtype=np.float64)
        if not np.allclose(transform, np.eye(4)):
            vertices = vertices @ transform[:3, :3].T + transform[:3, 3]
        out.append((str(node), vertices, np.asarray(geometry.faces, dtype=np.int64)))
    return out


def _part(name: str, vertices: np.ndarray, triangles: np.ndarray, source: Path) -> Part:
    if len(triangles) == 0:
        raise InvalidMeshError(
            f"{source}: part {name!r} has no triangles; export it again as a surface mesh, not points or lines"
        )
    try:
        return Part(name=name, vertices=vertices, triangles=triangles, source=str(source))
    except InputError as exc:
        raise type(exc)(f"{source}: {exc}") from None


def _one_mesh(path: Path, name: str) -> Part:
    """All objects of one mesh file merged into one part."""
    pieces = _scene_meshes(path, _load_scene(path))
    if not pieces:
        raise InvalidMeshError(f"{path} holds no triangles; export the part again as a surface mesh")
    offsets = np.cumsum([0] + [len(v) for _, v, _ in pieces[:-1]])
    vertices = np.concatenate([v for _, v, _ in pieces])
    triangles = np.concatenate([t + o for (_, _, t), o in zip(pieces, offsets)])
    return _part(name, vertices, triangles, path)


def _mesh_files(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise EmptyAssemblyError(
            f"folder {folder} holds no part meshes ({', '.join(MESH_SUFFIXES)}); "
            "put one mesh file per part in it, named after the part"
        )
    stems: dict[str, Path] = {}
    for f in files:
        if f.stem in stems:
            raise DuplicatePartError(
                f"folder {folder} has two meshes for part {f.stem!r}: {stems[f.stem].name} and {f.name}; "
                "keep one file per part"
            )
        stems[f.stem] = f
    return files


def read_mesh_folder(folder) -> Assembly:
    """Read a folder of per-part meshes, already in the assembled pose.

    Parameters
    ----------
    folder : str or Path
        Holds one ``*.obj``/``*.stl``/``*.ply`` per part; other files are ignored.

    Returns
    -------
    Assembly
        Parts named by file stem, sorted by name; ``faces=()``.

    Raises
    ------
    EmptyAssemblyError
        If the folder has no mesh file.
    DuplicatePartError
        If two files share a stem (``a.obj`` and ``a.stl``).
    CorruptCadError, InvalidMeshError
        For an unreadable file, NaN/inf coordinates or a mesh without triangles.
    """
    folder = Path(folder)
    parts = tuple(_one_mesh(f, f.stem) for f in _mesh_files(folder))
    return Assembly(name=folder.name, parts=parts, units="mm", source=str(folder))


def pose_matrix(state) -> np.ndarray:
    """(4, 4) float matrix of an ASAP state ``[x, y, z, rx, ry, rz]`` (scipy Euler 'xyz', radians).

    Examples
    --------
    >>> pose_matrix([1, 2, 3, 0, 0, 0])[:3, 3].tolist()
    [1.0, 2.0, 3.0]
    """
    state = np.asarray(state, dtype=np.float64).reshape(-1)
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_euler("xyz", state[3:6]).as_matrix()
    matrix[:3, 3] = state[:3]
    return matrix


def read_asap_folder(folder) -> Assembly:
    """Read an ASAP assembly folder: part meshes plus ``config.json`` with assembled poses.

    Parameters
    ----------
    folder : str or Path
        Holds ``config.json`` (``{"<id>": {"final_state": [x, y, z, rx, ry, rz], ...}}``) and
        one mesh ``<id>.obj`` (or ``.stl``/``.ply``) per id, in the part's own frame.

    Returns
    -------
    Assembly
        Parts named by id, in config order, moved to their ``final_state``.

    Raises
    ------
    ConfigError
        If ``config.json`` is not valid JSON, lacks ``final_state``, has a malformed state, or a
        mesh has no entry in it.
    UnknownPartError
        If ``config.json`` names a part that has no mesh file.
    """
    folder = Path(folder)
    config_path = folder / "config.json"
    try:
        config = json.loads(config_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{config_path} is not valid JSON ({exc}); fix or regenerate it") from None
    if not isinstance(config, dict) or not config:
        raise ConfigError(f"{config_path} must map part ids to {{'final_state': [x, y, z, rx, ry, rz]}}")
    files = {f.stem: f for f in _mesh_files(folder)}
    missing = [str(k) for k in config if str(k) not in files]
    if missing:
        raise UnknownPartError(
            f"{config_path} names parts {missing} that have no mesh in {folder} "
            f"(found {sorted(files)}); add the meshes or remove the entries"
        )
    extra = sorted(set(files) - {str(k) for k in config})
    if extra:
        raise ConfigError(
            f"{config_path} has no pose for the meshes {extra} in {folder}; add their final_state or remove the files"
        )
    parts = []
    for key, entry in config.items():
        state = entry.get("final_state") if isinstance(entry, dict) else None
        try:
            values = [float(x) for x in state]
        except (TypeError, ValueError):
            values = []
        if len(values) != 6 or not all(math.isfinite(x) for x in values):
            raise ConfigError(
                f"{config_path}: part {key!r} needs 'final_state' = [x, y, z, rx, ry, rz] (6 finite numbers), got {state!r}"
            )
        part = _one_mesh(files[str(key)], str(key))
        parts.append(part.transformed(pose_matrix(values)))
    return Assembly(name=folder.name, parts=tuple(parts), units="mm", source=str(folder))


def read_scene_file(path) -> Assembly:
    """Read one GLB/GLTF/OBJ (one part per object or node) or one STL/PLY (one part).

    Raises
    ------
    CorruptCadError
        If the file cannot be parsed.
    InvalidMeshError
        If it holds no triangles or has NaN/inf coordinates.
    DuplicatePartError
        If two objects share one name.
    """
    path = Path(path)
    pieces = _scene_meshes(path, _load_scene(path))
    if not pieces:
        raise InvalidMeshError(f"{path} holds no triangle meshes; export the parts as surface meshes")
    if len(pieces) == 1:
        pieces = [(path.stem, pieces[0][1], pieces[0][2])]
    seen: set[str] = set()
    for name, _, _ in pieces:
        if name in seen:
            raise DuplicatePartError(f"{path} has two objects named {name!r}; part names must be unique")
        seen.add(name)
    parts = tuple(_part(name, v, t, path) for name, v, t in pieces)
    return Assembly(name=path.stem, parts=parts, units="mm", source=str(path))


def write_glb(assembly: Assembly, path) -> Path:
    """Write `assembly` as binary glTF: one node per part, named like the part, world frame."""
    scene = trimesh.Scene()
    for part in assembly.parts:
        scene.add_geometry(part.mesh, node_name=part.name, geom_name=part.name)
    return atomic_write_bytes(Path(path), scene.export(file_type="glb"))


def write_mesh_folder(assembly: Assembly, folder, suffix: str = ".obj") -> list[Path]:
    """Write one mesh file per part (``<name><suffix>``, world frame) into `folder`."""
    if suffix not in MESH_SUFFIXES:
        raise InputError(f"cannot write {suffix!r} meshes; use one of {', '.join(MESH_SUFFIXES)}")
    folder = Path(folder)
    out = []
    for part in assembly.parts:
        data = part.mesh.export(file_type=suffix.lstrip("."))
        out.append(atomic_write_bytes(folder / f"{part.name}{suffix}", data.encode() if isinstance(data, str) else data))
    return out
