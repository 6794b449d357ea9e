"""The assembly as the page draws it: one binary buffer of typed arrays plus a JSON index.

Per part the buffer holds ``vertices`` (n, 3) float32, ``triangles`` (m, 3) uint32 and
``face_ids`` (m,) int32, little-endian and 4-byte aligned, so the page wraps them in
``Float32Array``/``Uint32Array``/``Int32Array`` views without copying or parsing, and a
picked triangle maps straight to its B-rep face.

The index also gives each part its place in the STEP's product tree (``path``), read from
the ``file:/root/sub-assembly/part`` label path the STEP reader keeps in ``Part.source``,
so the page can show the sub-assemblies as a tree.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..model.assembly import Assembly

__all__ = ["encode_scene", "part_groups"]

# The STEP reader's Part.source: "<file>.step:/<product>/.../<part>" (a Windows path may hold
# a drive colon, so the split is at the first STEP suffix followed by ":/").
_LABEL_PATH = re.compile(r"^.*?\.(?:step|stp|p21):(/.*)$", re.IGNORECASE)


def _face_summary(part) -> list[dict]:
    out = []
    for f in part.faces:
        item = {"index": f.index, "surface": f.surface.value, "area": round(float(f.area), 6)}
        if math.isfinite(f.radius):
            item["radius"] = round(float(f.radius), 6)
        if f.is_hole is not None:
            item["is_hole"] = bool(f.is_hole)
        if f.helical:
            item["helical"] = True
        out.append(item)
    return out


def part_groups(assembly: Assembly) -> dict[str, list[str]]:
    """Each part's sub-assemblies in the STEP product tree, outermost first.

    A product that holds every part (the file's root) is left out, and so is everything
    for parts not read from STEP (meshes): their list is empty.

    Examples
    --------
    >>> from glare.model import Assembly, Part
    >>> tri = dict(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], triangles=[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> a = Assembly("as1", (Part("nut", source="as1.stp:/as1/rod-assembly/nut", **tri),
    ...                      Part("plate", source="as1.stp:/as1/plate", **tri)))
    >>> part_groups(a)
    {'nut': ['rod-assembly'], 'plate': []}
    """
    trails = {}
    for part in assembly.parts:
        found = _LABEL_PATH.match(part.source)
        trails[part.name] = [g for g in found.group(1).split("/") if g][:-1] if found else []
    while trails and all(t for t in trails.values()) and len({t[0] for t in trails.values()}) == 1:
        trails = {name: t[1:] for name, t in trails.items()}
    return trails


def encode_scene(assembly: Assembly) -> tuple[dict, bytes]:
    """Pack every part's mesh for the browser.

    Parameters
    ----------
    assembly : Assembly

    Returns
    -------
    index : dict
        ``{"name", "units", "bounds": (2, 3), "parts": [{"name", "vertices": [offset, count],
        "triangles": [offset, count], "face_ids": [offset, count], "centroid": (3,),
        "bounds": (2, 3), "path": [group...], "faces": [{"index", "surface", "area", "radius"?,
        "is_hole"?}]}]}``, offsets in bytes into `blob`, counts in array elements; `path` as
        :func:`part_groups` gives it.
    blob : bytes
        The arrays back to back.
    """
    chunks: list[bytes] = []
    offset = 0
    parts = []

    def put(array: np.ndarray) -> list[int]:
        nonlocal offset
        data = np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<"), copy=False).tobytes()
        chunks.append(data)
        span = [offset, int(array.size)]
        offset += len(data)
        return span

    groups = part_groups(assembly)
    for part in assembly.parts:
        parts.append({
            "name": part.name,
            "vertices": put(part.vertices.astype(np.float32)),
            "triangles": put(part.triangles.astype(np.uint32)),
            "face_ids": put(part.face_ids.astype(np.int32)),
            "centroid": [round(float(x), 6) for x in part.vertices.mean(axis=0)],
            "bounds": np.round(part.bounds, 6).tolist(),
            "path": groups[part.name],
            "faces": _face_summary(part),
        })
    index = {
        "name": assembly.name,
        "units": assembly.units,
        "source": assembly.source,
        "bounds": np.round(assembly.bounds, 6).tolist(),
        "parts": parts,
        "bytes": offset,
    }
    return index, b"".join(chunks)
