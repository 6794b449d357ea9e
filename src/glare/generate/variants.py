"""Tolerance variants of every related part pair (paper, section 4.2).

For each pair with a relation, each of its two parts is moved by the upper bound of ISO
2768 class f, m, c and v (:func:`glare.tolerances.tolerance` of the part's bounding-box
diagonal), plus and minus along the pair's relation direction: 2 parts x 4 classes x 2
signs = 16 variants. The true relations are kept. The pair's direction is that of its
first congruent relation (moving along a contact normal opens a gap or makes an
overlap, which is what tolerances do to a contact), or of its first axial one.

Layout, one folder per pair::

    variants/<assembly>/<k>_<a>__<b>/
        meshes/<a>.obj, meshes/<b>.obj   the two parts at their true pose, world frame
        relations.json                   the true relations of the pair (glare.relations/1)
        variants.json                    {"format": "glare.variants/1", "assembly", "pair": [a, b],
                                          "direction": [x, y, z], "relation": type,
                                          "variants": [{"name": "m_b_minus", "class": "m", "part": b,
                                                        "sign": -1, "tolerance": 0.3,
                                                        "offset": [dx, dy, dz]}, ...]}

A variant is the pair with ``part`` translated by ``offset`` (mm, world frame); the
meshes are stored once, and :func:`variant_assembly` builds any variant from them.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.atomic import atomic_write_text
from ..io.relations_json import write_relations
from ..model.assembly import Assembly
from ..model.relation import RelationType
from ..tolerances import ToleranceClass, tolerance
from .builder import Generated
from .writer import write_obj

__all__ = ["VARIANTS_FORMAT", "pair_variants", "write_variants", "variant_assembly"]

VARIANTS_FORMAT = "glare.variants/1"
_CLASSES = tuple(c.value for c in ToleranceClass)


def pair_variants(gen: Generated) -> list[dict]:
    """One record per related pair: parts, direction, relations and its 16 variants."""
    pairs: dict[frozenset, list] = {}
    for r in gen.relations.relations:
        pairs.setdefault(frozenset(r.parts), []).append(r)
    diagonals = {n: float(np.linalg.norm(np.ptp(gen.meshes[n][0], axis=0))) for n in gen.names}
    out = []
    for relations in pairs.values():
        primary = next((r for r in relations if r.type is RelationType.CONGRUENT), relations[0])
        a, b = primary.parts
        variants = []
        for cls in _CLASSES:
            for part in (a, b):
                t = tolerance(diagonals[part], cls)
                for sign, word in ((1, "plus"), (-1, "minus")):
                    offset = sign * t * primary.direction_for(part)
                    variants.append({"name": f"{cls}_{part}_{word}", "class": cls, "part": part, "sign": sign,
                                     "tolerance": t, "offset": [round(float(x), 9) for x in offset]})
        out.append({"pair": [a, b], "direction": [round(float(x), 9) for x in primary.direction],
                    "relation": primary.type.value, "relations": relations, "variants": variants})
    return out


def write_variants(gen: Generated, root) -> int:
    """Write the variants of `gen` under ``root/<name>/``; returns the number of variants."""
    folder = Path(root) / gen.name
    count = 0
    for k, record in enumerate(pair_variants(gen)):
        a, b = record["pair"]
        pair_dir = folder / f"{k:03d}_{a}__{b}"
        (pair_dir / "meshes").mkdir(parents=True, exist_ok=True)
        for part in (a, b):
            write_obj(*gen.meshes[part], pair_dir / "meshes" / f"{part}.obj")
        model = replace(gen.relations, relations=tuple(record["relations"]),
                        threaded=gen.relations.threaded & {a, b})
        write_relations(model, pair_dir / "relations.json")
        doc = {"format": VARIANTS_FORMAT, "assembly": gen.name, "pair": [a, b], "direction": record["direction"],
               "relation": record["relation"], "variants": record["variants"]}
        atomic_write_text(pair_dir / "variants.json", json.dumps(doc, indent=1) + "\n")
        count += len(record["variants"])
    return count


def variant_assembly(pair_dir, name: str) -> Assembly:
    """The two-part assembly of variant `name` of the pair stored in `pair_dir`.

    Raises
    ------
    InputError
        If the folder is not a variants pair folder or has no variant `name`.
    """
    from ..io import load_assembly

    pair_dir = Path(pair_dir)
    try:
        doc = json.loads((pair_dir / "variants.json").read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError) as exc:
        raise InputError(f"{pair_dir} holds no readable variants.json ({exc}); pass a folder under variants/") from None
    if doc.get("format") != VARIANTS_FORMAT:
        raise InputError(f"{pair_dir / 'variants.json'}: 'format' must be {VARIANTS_FORMAT!r}")
    found = [v for v in doc["variants"] if v["name"] == name]
    if not found:
        names = ", ".join(v["name"] for v in doc["variants"][:4])
        raise InputError(f"{pair_dir} has no variant {name!r}; names look like {names}, ...")
    base = load_assembly(pair_dir / "meshes")
    variant = found[0]
    return base.replace_part(base.part(variant["part"]).translated(variant["offset"]))
