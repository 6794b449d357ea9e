"""Pick a reader by what a path is, and write assemblies back out.

=========================================  =====================================
path                                       reader
=========================================  =====================================
``*.step``, ``*.stp``                      :func:`glare.io.step.read_step`
folder with ``config.json`` and meshes     :func:`glare.io.meshes.read_asap_folder`
folder with ``assembly.json`` (Fusion 360  :func:`glare.io.gallery.read_gallery_assembly`
Gallery) and one file per body
folder of ``*.step``/``*.stp``             :func:`glare.io.step_folder.read_step_folder`
folder of ``*.obj``/``*.stl``/``*.ply``    :func:`glare.io.meshes.read_mesh_folder`
``*.glb``, ``*.gltf``, ``*.obj``           :func:`glare.io.meshes.read_scene_file`
single ``*.stl``/``*.ply``                 :func:`glare.io.meshes.read_scene_file`
=========================================  =====================================

A plain folder is read by what it holds: STEP files or meshes, not both.
"""

from __future__ import annotations

import os
from pathlib import Path

from typing import TYPE_CHECKING

from ..errors import MissingPathError, UnsupportedFormatError
from .formats import GALLERY_FILE, MESH_SUFFIXES, SCENE_SUFFIXES, STEP_SUFFIXES

if TYPE_CHECKING:
    from ..model.assembly import Assembly

__all__ = ["load_assembly", "export_glb", "SUPPORTED"]

#: Suffixes :func:`load_assembly` reads as single files.
SUPPORTED = STEP_SUFFIXES + SCENE_SUFFIXES

# The readers are imported when their format turns up: the STEP ones load OpenCascade
# (most of a second), which a mesh folder never needs.


def load_assembly(path, *, deflection: float = 0.002, angular_deflection: float = 0.3) -> Assembly:
    """Load an assembly from a STEP file, a folder (STEP files, meshes, ASAP, Fusion 360 Gallery) or a scene file.

    Parameters
    ----------
    path : str or Path
        A file or folder, or ``example:NAME`` for a built-in example (``glare examples``).
    deflection : float
        STEP only (files, folders, gallery bodies): chordal tessellation deflection as a
        fraction of each part's bounding-box diagonal.
    angular_deflection : float
        STEP only: angular tessellation deflection in radians.

    Returns
    -------
    Assembly
        In the source's units (STEP and Fusion 360 Gallery: mm; meshes: as stored, recorded
        as ``"mm"``); ``warnings`` says what the reader got past.

    Raises
    ------
    MissingPathError
        If `path` does not exist.
    UnsupportedFormatError
        If no reader understands the suffix or folder layout, or a folder mixes STEP files
        and meshes.
    CorruptCadError, EmptyAssemblyError, InvalidMeshError, DuplicatePartError, ConfigError
        From the reader, naming the file.
    """
    text = os.fspath(path)
    if text.startswith("example:") and not Path(text).exists():
        from .. import examples

        return examples.load(text.removeprefix("example:"))
    path = Path(path)
    if not path.exists():
        raise MissingPathError(f"{path} does not exist; give a STEP file, a mesh file or a folder of part files")
    if path.is_dir():
        return _read_folder(path, deflection=deflection, angular_deflection=angular_deflection)
    suffix = path.suffix.lower()
    if suffix in STEP_SUFFIXES:
        from .step import read_step

        return read_step(path, deflection=deflection, angular_deflection=angular_deflection)
    if suffix in SCENE_SUFFIXES:
        from .meshes import read_scene_file

        return read_scene_file(path)
    raise UnsupportedFormatError(
        f"{path} has the extension {suffix or '(none)'!r}, which glare cannot read; "
        f"use one of {', '.join(SUPPORTED)} or a folder of per-part STEP or mesh files"
    )


def _read_folder(path: Path, *, deflection: float, angular_deflection: float) -> Assembly:
    """Pick the folder reader by a marker file (ASAP's config.json, the gallery's assembly.json),
    else by the suffixes of the files in it."""
    from . import meshes, step_folder

    if (path / "config.json").is_file():
        return meshes.read_asap_folder(path)
    if (path / GALLERY_FILE).is_file():
        from .gallery import read_gallery_assembly

        return read_gallery_assembly(path, deflection=deflection, angular_deflection=angular_deflection)
    steps = step_folder.step_files(path)
    mesh_files = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    if steps and mesh_files:
        raise UnsupportedFormatError(
            f"folder {path} mixes STEP files ({_some(steps)}) and meshes ({_some(mesh_files)}); glare reads a folder "
            "of one kind: move the meshes or the STEP files into a folder of their own"
        )
    if steps:
        return step_folder.read_step_folder(path, deflection=deflection, angular_deflection=angular_deflection)
    return meshes.read_mesh_folder(path)


def _some(files: list[Path]) -> str:
    return ", ".join(f.name for f in files[:3]) + (f" and {len(files) - 3} more" if len(files) > 3 else "")


def export_glb(assembly: Assembly, path) -> Path:
    """Write `assembly` as a binary glTF with one named node per part (world frame)."""
    from .meshes import write_glb

    return write_glb(assembly, path)
