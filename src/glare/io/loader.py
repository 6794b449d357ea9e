"""Pick a reader by what a path is, and write assemblies back out.

=========================================  =====================================
path                                       reader
=========================================  =====================================
``*.step``, ``*.stp``                      :func:`glare.io.step.read_step`
folder with ``config.json`` and meshes     :func:`glare.io.meshes.read_asap_folder`
folder of ``*.obj``/``*.stl``/``*.ply``    :func:`glare.io.meshes.read_mesh_folder`
``*.glb``, ``*.gltf``, ``*.obj``           :func:`glare.io.meshes.read_scene_file`
single ``*.stl``/``*.ply``                 :func:`glare.io.meshes.read_scene_file`
=========================================  =====================================
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import MissingPathError, UnsupportedFormatError
from ..model.assembly import Assembly
from . import meshes, step

__all__ = ["load_assembly", "export_glb", "SUPPORTED"]

#: Suffixes :func:`load_assembly` reads as single files.
SUPPORTED = step.STEP_SUFFIXES + meshes.SCENE_SUFFIXES


def load_assembly(path, *, deflection: float = 0.002, angular_deflection: float = 0.3) -> Assembly:
    """Load an assembly from a STEP file, a mesh folder, an ASAP folder or a scene file.

    Parameters
    ----------
    path : str or Path
        A file or folder, or ``example:NAME`` for a built-in example (``glare examples``).
    deflection : float
        STEP only: chordal tessellation deflection as a fraction of each part's bounding-box
        diagonal.
    angular_deflection : float
        STEP only: angular tessellation deflection in radians.

    Returns
    -------
    Assembly
        In the source's units (STEP: mm; meshes: as stored, recorded as ``"mm"``).

    Raises
    ------
    MissingPathError
        If `path` does not exist.
    UnsupportedFormatError
        If no reader understands the suffix or folder layout.
    CorruptCadError, EmptyAssemblyError, InvalidMeshError, DuplicatePartError
        From the reader, naming the file.
    """
    text = os.fspath(path)
    if text.startswith("example:") and not Path(text).exists():
        from .. import examples

        return examples.load(text.removeprefix("example:"))
    path = Path(path)
    if not path.exists():
        raise MissingPathError(f"{path} does not exist; give a STEP file, a mesh file or a folder of part meshes")
    if path.is_dir():
        if (path / "config.json").is_file():
            return meshes.read_asap_folder(path)
        return meshes.read_mesh_folder(path)
    suffix = path.suffix.lower()
    if suffix in step.STEP_SUFFIXES:
        return step.read_step(path, deflection=deflection, angular_deflection=angular_deflection)
    if suffix in meshes.SCENE_SUFFIXES:
        return meshes.read_scene_file(path)
    raise UnsupportedFormatError(
        f"{path} has the extension {suffix or '(none)'!r}, which glare cannot read; "
        f"use one of {', '.join(SUPPORTED)} or a folder of per-part meshes"
    )


def export_glb(assembly: Assembly, path) -> Path:
    """Write `assembly` as a binary glTF with one named node per part (world frame)."""
    return meshes.write_glb(assembly, path)
