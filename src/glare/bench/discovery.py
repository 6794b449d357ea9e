"""Which assemblies a ``glare bench`` folder holds: :func:`discover` and :func:`discover_all`.

A folder is one assembly when it holds a STEP file, an ASAP ``config.json`` with meshes, or
per-part meshes; a generated folder's ``index.csv`` lists its own. True relations and
FreeCAD-APLAN blocking graphs found beside an assembly go with its :class:`Case`.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError, MissingPathError
from ..io.formats import MESH_SUFFIXES, STEP_SUFFIXES

__all__ = ["Case", "discover", "discover_all", "case_filename", "STEP_SUFFIXES", "MESH_SUFFIXES"]

# Folders inside an assembly's folder that hold other views of the same parts.
_NOT_ASSEMBLIES = {"ground_truth", "compound_members", "meshes", "pictures", "plans"}


@dataclass(frozen=True, slots=True)
class Case:
    """One assembly to benchmark.

    Attributes
    ----------
    name : str
        Unique within the run: the path relative to the benchmarked folder.
    path : str
        What :func:`glare.io.load_assembly` reads (a STEP file or a mesh folder).
    kind : str
        ``step``, ``asap``, ``meshes`` or ``scene``.
    relations : str or None
        A ``glare.relations/1`` file of true relations, when the dataset has one.
    blocking : str or None
        A folder of FreeCAD-APLAN blocking graphs (``GeomConstraints_POS_X.json`` ...).
    """

    name: str
    path: str
    kind: str
    relations: str | None = None
    blocking: str | None = None


def case_filename(name: str) -> str:
    """A flat file stem for a case name (``freecad/001_pen`` -> ``freecad__001_pen``)."""
    return name.replace("/", "__").replace("\\", "__").replace(" ", "_")


# ---------------------------------------------------------------------------------- discovery

def _truth_for(folder: Path) -> dict:
    out = {}
    for candidate in (folder / "relations.json", folder / "truth" / "relations.json"):
        if candidate.is_file() and _is_relations_file(candidate):
            out["relations"] = str(candidate)
            break
    if (folder / "ground_truth").is_dir() and any((folder / "ground_truth").glob("GeomConstraints_*.json")):
        out["blocking"] = str(folder / "ground_truth")
    return out


def _is_relations_file(path: Path) -> bool:
    try:
        with open(path, encoding="utf-8") as f:
            head = f.read(4096)
    except OSError:
        return False
    return "glare.relations/1" in head


def _from_index(root: Path) -> list[Case] | None:
    """Cases listed by a generated folder's ``index.csv`` (a ``path``/``folder``/``name`` column)."""
    index = root / "index.csv"
    if not index.is_file():
        return None
    with open(index, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    cases = []
    for row in rows:
        key = next((k for k in ("step", "path", "folder", "dir", "name") if row.get(k)), None)
        if key is None:
            continue
        target = root / row[key]
        if not target.exists():
            continue
        found = discover(target)
        if len(found) == 1:
            name = str(row.get("name") or target.relative_to(root).with_suffix("")).replace(os.sep, "/")
            cases.append(replace(found[0], name=name))
        else:
            for c in found:
                cases.append(replace(c, name=f"{row[key]}/{c.name}".strip("/")))
    return cases or None


def discover(root) -> list[Case]:
    """Find the assemblies under `root`.

    A folder is one assembly when it holds a STEP file (each STEP file is one; a
    ``meshes/`` folder beside it is the same assembly and is not run again), a
    ``config.json`` with meshes (ASAP), or per-part mesh files and no sub-assemblies.
    Other folders are searched recursively. A generated folder's ``index.csv`` lists its
    assemblies. True relations (``relations.json`` in ``glare.relations/1``) and
    FreeCAD-APLAN blocking graphs (``ground_truth/``) beside an assembly are attached.

    Parameters
    ----------
    root : path
        A folder, or a single STEP/mesh file.

    Returns
    -------
    list of Case
        Sorted by name.

    Raises
    ------
    MissingPathError
        If `root` does not exist.
    """
    root = Path(root)
    if not root.exists():
        raise MissingPathError(f"{root} does not exist; give a folder of assemblies or a STEP file")
    if root.is_file():
        kind = "step" if root.suffix.lower() in STEP_SUFFIXES else "scene"
        return [Case(root.stem, str(root), kind, **_truth_for(root.parent))]
    indexed = _from_index(root)
    if indexed is not None:
        return sorted(indexed, key=lambda c: c.name)
    cases: list[Case] = []

    def name_of(path: Path) -> str:
        rel = path.relative_to(root)
        if str(rel) == ".":
            return root.parent.name if root.name == "meshes" else root.name
        return str(rel).replace(os.sep, "/")

    def walk(folder: Path) -> None:
        entries = sorted(folder.iterdir())
        files = [p for p in entries if p.is_file()]
        dirs = [p for p in entries if p.is_dir() and not p.name.startswith(".")]
        steps = [p for p in files if p.suffix.lower() in STEP_SUFFIXES]
        meshes = [p for p in files if p.suffix.lower() in MESH_SUFFIXES]
        truth = _truth_for(folder)
        if steps:
            for s in steps:
                name = name_of(folder) if len(steps) == 1 and folder != root else name_of(s.with_suffix(""))
                cases.append(Case(name, str(s), "step", **truth))
            for d in dirs:
                if d.name not in _NOT_ASSEMBLIES:
                    walk(d)
            return
        if (folder / "config.json").is_file() and meshes:
            cases.append(Case(name_of(folder), str(folder), "asap", **truth))
            return
        subs = [d for d in dirs if d.name not in _NOT_ASSEMBLIES or d.name == "meshes"]
        if meshes and not subs:
            target = folder.parent if folder.name == "meshes" and folder != root else folder
            cases.append(Case(name_of(target), str(folder), "meshes", **_truth_for(target)))
            return
        for d in subs:
            walk(d)
        # A folder of meshes with nothing else that counts as an assembly.
        if meshes and not any(c.path.startswith(str(folder)) for c in cases):
            cases.append(Case(name_of(folder), str(folder), "meshes", **truth))

    walk(root)
    names = [c.name for c in cases]
    dupes = {n for n in names if names.count(n) > 1}
    if dupes:
        cases = [replace(c, name=f"{c.name}/{Path(c.path).stem}") if c.name in dupes else c for c in cases]
    return sorted(cases, key=lambda c: c.name)


def discover_all(sources) -> list[Case]:
    """:func:`discover` over one folder, or over several with each name prefixed by its folder's name.

    Raises
    ------
    InputError
        If two folders have the same name (their cases could not be told apart).
    """
    if isinstance(sources, (str, os.PathLike)):
        return discover(sources)
    sources = [Path(s) for s in sources]
    if len(sources) == 1:
        return discover(sources[0])
    labels = [s.resolve().name for s in sources]
    if len(set(labels)) != len(labels):
        raise InputError(f"benchmark folders must have different names, got {', '.join(labels)}")
    return [replace(c, name=f"{label}/{c.name}") for label, s in zip(labels, sources) for c in discover(s)]
