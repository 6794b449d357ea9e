"""The assembly as the page draws it: one binary buffer of typed arrays plus a JSON index.

Per part the buffer holds ``vertices`` (n, 3) float32, ``triangles`` (m, 3) uint32 and
``face_ids`` (m,) int32, little-endian and 4-byte aligned, so the page wraps them in
``Float32Array``/``Uint32Array``/``Int32Array`` views without copying or parsing, and a
picked triangle maps straight to its B-rep face.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.assembly import Assembly

__all__ = ["encode_scene"]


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
        "bounds": (2, 3), "faces": [{"index", "surface", "area", "radius"?, "is_hole"?}]}]}``, offsets in
        bytes into `blob`, counts in array elements.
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

    for part in assembly.parts:
        parts.append({
            "name": part.name,
            "vertices": put(part.vertices.astype(np.float32)),
            "triangles": put(part.triangles.astype(np.uint32)),
            "face_ids": put(part.face_ids.astype(np.int32)),
            "centroid": [round(float(x), 6) for x in part.vertices.mean(axis=0)],
            "bounds": np.round(part.bounds, 6).tolist(),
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
