"""Assemblies as a folder of per-part STEP files, every part already in its assembled pose.

This is how many data sets and CAD exports ("save each component as STEP") hand out an
assembly: ``base.step``, ``bolt.stp``, ... Each file is read with
:func:`glare.io.step.read_step` and its solids become parts named by the file's stem; a file
that holds several solids gives ``name``, ``name_s1``, ``name_s2``, ... Files in other units
are converted to mm by the STEP reader, which notes it.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

from ..errors import DuplicatePartError, EmptyAssemblyError
from ..model.assembly import Assembly
from .formats import STEP_SUFFIXES

__all__ = ["read_step_folder", "step_files", "merge_notes"]


def step_files(folder) -> list[Path]:
    """The ``*.step``/``*.stp`` files directly in `folder`, sorted by name (any case of suffix)."""
    return sorted(p for p in Path(folder).iterdir() if p.is_file() and p.suffix.lower() in STEP_SUFFIXES)


def merge_notes(notes: list[tuple[str, str]], what: str = "files") -> tuple[str, ...]:
    """One line per distinct note, saying which file(s) it came from.

    Parameters
    ----------
    notes : list of (str, str)
        (file name, note) pairs, in reading order.
    what : str
        What the files are, for a note shared by several ("files", "body files").

    Returns
    -------
    tuple of str
        ``"a.step: file unit is inch; converted to mm"``, or ``"3 files (a.step, b.step, ...):
        ..."`` for a note that several files share, in order of first appearance.

    Examples
    --------
    >>> merge_notes([("a.step", "x"), ("b.step", "x"), ("b.step", "y")])
    ('2 files (a.step, b.step): x', 'b.step: y')
    """
    sources: dict[str, list[str]] = {}
    for name, note in notes:
        sources.setdefault(note, [])
        if name not in sources[note]:
            sources[note].append(name)
    out = []
    for note, names in sources.items():
        if len(names) == 1:
            out.append(f"{names[0]}: {note}")
        else:
            shown = ", ".join(names[:3]) + (", ..." if len(names) > 3 else "")
            out.append(f"{len(names)} {what} ({shown}): {note}")
    return tuple(out)


def read_step_folder(folder, *, deflection: float = 0.002, angular_deflection: float = 0.3) -> Assembly:
    """Read a folder of per-part STEP files, already in the assembled pose.

    Parameters
    ----------
    folder : str or Path
        Holds one ``*.step``/``*.stp`` per part; other files are ignored (``load_assembly``
        refuses folders that mix STEP files and meshes).
    deflection, angular_deflection : float
        Tessellation deflections, as for :func:`glare.io.step.read_step`.

    Returns
    -------
    Assembly
        Parts in file-name order, each file's solids in the file's order, in mm. Its
        ``warnings`` hold each file's warnings, prefixed with the file name (a note several
        files share is given once, with their count).

    Raises
    ------
    EmptyAssemblyError
        If the folder holds no STEP file, or a file holds no solid.
    DuplicatePartError
        If two files share a stem (``a.step`` and ``a.stp``), or a stem collides with the
        ``_s<k>`` name of another file's extra solid.
    CorruptCadError, MissingPathError
        From :func:`~glare.io.step.read_step`, naming the file.
    """
    from .step import read_step

    folder = Path(folder)
    files = step_files(folder)
    if not files:
        raise EmptyAssemblyError(
            f"folder {folder} holds no STEP files ({', '.join(STEP_SUFFIXES)}); put one STEP file per part in it, "
            "named after the part"
        )
    stems = Counter(f.stem for f in files)
    twice = sorted(stem for stem, n in stems.items() if n > 1)
    if twice:
        names = [f.name for f in files if f.stem == twice[0]]
        raise DuplicatePartError(
            f"folder {folder} has {len(names)} STEP files for part {twice[0]!r}: {', '.join(names)}; "
            "keep one file per part"
        )
    parts, notes = [], []
    owner: dict[str, Path] = {}
    for path in files:
        assembly = read_step(path, deflection=deflection, angular_deflection=angular_deflection)
        notes += [(path.name, w) for w in assembly.warnings]
        for k, part in enumerate(assembly.parts):
            name = path.stem if k == 0 else f"{path.stem}_s{k}"
            if name in owner:
                raise DuplicatePartError(
                    f"folder {folder}: {owner[name].name} and {path.name} both give a part named {name!r} "
                    f"({path.stem!r}'s extra solids are named {path.stem}_s1, {path.stem}_s2, ...); rename one file"
                )
            owner[name] = path
            parts.append(replace(part, name=name))
    return Assembly(name=folder.name, parts=tuple(parts), units="mm", source=str(folder), warnings=merge_notes(notes))

