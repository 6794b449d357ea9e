"""Directional blocking graphs (NDBG) in FreeCAD-APLAN's node-link format, and their scores.

For a direction d, part A blocks part B (link ``A -> B``) when A, translated along d over
the whole extent of the assembly, penetrates B beyond a contact tolerance. Touching and
sliding contact does not block.

How: surface samples of every part (area-weighted points plus the vertices) are moved
`tolerance` inside their part along the inward normal, then cast as rays along +d and -d
through the whole assembly with embree, keeping every hit. On a closed mesh the hits of
one ray on one part alternate entry and exit, so the length of the ray inside part B
between ``tolerance`` and the sweep length is exact; A blocks B along +d when a ray from A
along +d, or from B along -d, spends more than `tolerance` inside the other part. The
inset makes zero-clearance sliding fits (a cartridge in a pen body) free even when the
tessellated hole is a little smaller than the shaft.

Examples
--------
>>> import trimesh
>>> from glare.model import Assembly, Part
>>> low = trimesh.creation.box((1, 1, 1))
>>> high = low.copy().apply_translation((0, 0, 1))
>>> assembly = Assembly("stack", (Part("low", low.vertices, low.faces), Part("high", high.vertices, high.faces)))
>>> graphs = blocking_graphs(assembly)
>>> graphs["POS_Z"].links, graphs["NEG_Z"].links, graphs["POS_X"].links
((('low', 'high'),), (('high', 'low'),), ())
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
from trimesh.ray.ray_pyembree import RayMeshIntersector

from ..errors import InputError
from ..io.atomic import atomic_write_text as write_text
from ..io.atomic import read_json
from ..model.assembly import Assembly
from ..tolerances import TOLERANCES, Tolerances

__all__ = [
    "AXES", "BlockingGraph", "blocking_graphs", "penetration_matrix", "write_blocking_graphs",
    "read_blocking_graph", "read_directions", "score_blocking", "default_tolerance",
]

#: The six axis directions by FreeCAD-APLAN's file-name suffix.
AXES = {
    "POS_X": (1.0, 0.0, 0.0), "NEG_X": (-1.0, 0.0, 0.0),
    "POS_Y": (0.0, 1.0, 0.0), "NEG_Y": (0.0, -1.0, 0.0),
    "POS_Z": (0.0, 0.0, 1.0), "NEG_Z": (0.0, 0.0, -1.0),
}


@dataclass(frozen=True, slots=True)
class BlockingGraph:
    """Who blocks whom along one direction.

    Attributes
    ----------
    name : str
        ``POS_X`` ... or ``DIR_00`` ... for other directions.
    direction : (3,) float tuple
    nodes : tuple of str
    links : tuple of (str, str)
        ``(a, b)``: a moving along `direction` penetrates b.
    depth : dict of (str, str) to float
        For each link, the longest travel (model units) a sample of the moving part
        spends inside the other: near `tolerance` means a tolerance-level overlap.
    tolerance : float
    """

    name: str
    direction: tuple[float, float, float]
    nodes: tuple[str, ...]
    links: tuple[tuple[str, str], ...]
    depth: dict = field(default_factory=dict)
    tolerance: float = 0.0

    def to_node_link(self) -> dict:
        """FreeCAD-APLAN's networkx node-link JSON (plus ``directed`` and the direction)."""
        return {
            "directed": True, "multigraph": False,
            "graph": {"direction": list(self.direction), "tolerance": self.tolerance},
            "nodes": [{"name": n} for n in self.nodes],
            "links": [{"source": a, "target": b, "depth": round(float(self.depth.get((a, b), 0.0)), 6)}
                      for a, b in self.links],
        }


def default_tolerance(assembly: Assembly, tolerances: Tolerances = TOLERANCES) -> float:
    """Contact tolerance for blocking: ``tolerances.contact``, but at least 1e-4 of the assembly diagonal.

    Tessellated cylinders lose ``r (1 - cos(pi / n))`` to their chords (0.01 mm for a 9 mm
    radius in 64 segments); a shaft meshed like that overlaps an equally meshed bore by
    about that much, which is not a block.
    """
    return max(tolerances.contact, 1e-4 * assembly.diagonal)


def _samples(mesh: trimesh.Trimesh, count: int, inset: float, seed: int) -> np.ndarray:
    """(n, 3) float: area samples and vertices moved `inset` into the part."""
    normals = mesh.face_normals
    if mesh.is_volume and mesh.volume < 0:
        normals = -normals  # inverted winding: trimesh's normals point inside
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    vertex_normals = np.zeros_like(mesh.vertices)
    np.add.at(vertex_normals, mesh.faces.reshape(-1), np.repeat(normals * mesh.area_faces[:, None], 3, axis=0))
    norm = np.linalg.norm(vertex_normals, axis=1, keepdims=True)
    vertex_normals = np.divide(vertex_normals, norm, out=np.zeros_like(vertex_normals), where=norm > 0)
    inset_points = np.concatenate([points - normals[faces] * inset, mesh.vertices - vertex_normals * inset])
    return inset_points


def _inside_lengths(origins, owner_of_origin, direction, intersector, tri_owner, n_parts, start, stop):
    """(n_parts, n_parts) float: longest length of a ray from part i inside part j within [start, stop]."""
    rays = np.repeat(np.asarray(direction, dtype=np.float64)[None], len(origins), axis=0)
    tri, ray, locations = intersector.intersects_id(origins, rays, multiple_hits=True, return_locations=True)
    out = np.zeros((n_parts, n_parts))
    if len(tri) == 0:
        return out
    target = tri_owner[tri]
    source = owner_of_origin[ray]
    t = np.einsum("ij,j->i", locations - origins[ray], direction)
    keep = target != source
    ray, target, t, source = ray[keep], target[keep], t[keep], source[keep]
    if len(ray) == 0:
        return out
    order = np.lexsort((t, target, ray))
    ray, target, t, source = ray[order], target[order], t[order], source[order]
    key = ray.astype(np.int64) * n_parts + target
    new_group = np.ones(len(key), dtype=bool)
    new_group[1:] = key[1:] != key[:-1]
    group = np.cumsum(new_group) - 1
    starts = np.flatnonzero(new_group)
    sizes = np.diff(np.append(starts, len(key)))
    position = np.arange(len(key)) - starts[group]
    # Odd number of crossings: the ray starts inside that (closed) part, so hit 0 is an exit.
    starts_inside = (sizes[group] % 2) == 1
    is_exit = np.where(starts_inside, position % 2 == 0, position % 2 == 1)
    previous = np.where(position > 0, np.roll(t, 1), 0.0)
    segment = np.clip(np.minimum(t, stop) - np.maximum(previous, start), 0.0, None)
    inside = np.where(is_exit, segment, 0.0)
    per_group = np.zeros(len(starts))
    np.add.at(per_group, group, inside)
    g_source, g_target = source[starts], target[starts]
    np.maximum.at(out, (g_source, g_target), per_group)
    return out


def penetration_matrix(assembly: Assembly, direction, *, tolerance: float, samples: int = 4000, seed: int = 0,
                       _cache: dict | None = None) -> np.ndarray:
    """(n, n) float: how far part i, moved along `direction`, travels inside part j.

    Parameters
    ----------
    direction : (3,) float
        Unit, world frame.
    tolerance : float
        Inset of the samples and start of the measured travel (model units).
    samples : int
        Area samples per part (plus its vertices); scaled down for small parts, at least 400.

    Returns
    -------
    (n, n) float
        Entry (i, j) is the longest sweep length, in model units, that a sample spends
        inside the other part, from either side (i's samples along +d in j, j's along -d
        in i). ``> tolerance`` is a block.
    """
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    d = d / np.linalg.norm(d)
    cache = {} if _cache is None else _cache
    if "scene" not in cache:
        meshes = [p.mesh for p in assembly.parts]
        combined = trimesh.util.concatenate(meshes)
        cache["scene"] = RayMeshIntersector(combined)
        cache["tri_owner"] = np.repeat(np.arange(len(meshes)), [len(m.faces) for m in meshes])
        areas = np.array([m.area for m in meshes])
        counts = np.maximum(400, np.round(samples * np.sqrt(areas / max(areas.max(), 1e-12)))).astype(int)
        points = [_samples(m, int(c), tolerance, seed + i) for i, (m, c) in enumerate(zip(meshes, counts))]
        cache["origins"] = np.concatenate(points)
        cache["owner"] = np.repeat(np.arange(len(meshes)), [len(p) for p in points])
        cache["vertices"] = np.concatenate([p.vertices for p in assembly.parts])
    n = len(assembly)
    extent = cache["vertices"] @ d
    stop = float(extent.max() - extent.min()) + 2 * tolerance
    forward = _inside_lengths(cache["origins"], cache["owner"], d, cache["scene"], cache["tri_owner"], n,
                              tolerance, stop)
    backward = _inside_lengths(cache["origins"], cache["owner"], -d, cache["scene"], cache["tri_owner"], n,
                               tolerance, stop)
    # i moving +d into j, or j moving -d into i (the same relative motion).
    return np.maximum(forward, backward.T)


def _directions(directions) -> dict[str, tuple[float, float, float]]:
    if directions is None:
        return dict(AXES)
    if isinstance(directions, dict):
        items = list(directions.items())
    else:
        items = [(f"DIR_{i:02d}", d) for i, d in enumerate(directions)]
    out = {}
    for name, d in items:
        v = np.asarray(d, dtype=np.float64).reshape(-1)
        if v.shape != (3,) or not np.isfinite(v).all() or np.linalg.norm(v) < 1e-12:
            raise InputError(f"direction {name!r} must be 3 finite numbers, not all zero; got {d!r}")
        out[str(name)] = tuple(float(x) for x in v / np.linalg.norm(v))
    return out


def blocking_graphs(assembly: Assembly, directions=None, *, tolerance: float | None = None, samples: int = 4000,
                    seed: int = 0) -> dict[str, BlockingGraph]:
    """Directional blocking graphs of `assembly`.

    Parameters
    ----------
    directions : None, sequence of (3,) float, or dict of str to (3,) float
        None: the six axes (``POS_X`` ... ``NEG_Z``). A list is named ``DIR_00`` ...
    tolerance : float or None
        Contact tolerance in model units (default :func:`default_tolerance`).
    samples : int
        Surface samples per part (see :func:`penetration_matrix`).

    Returns
    -------
    dict of str to BlockingGraph
    """
    tol = default_tolerance(assembly) if tolerance is None else float(tolerance)
    if not tol > 0:
        raise InputError(f"blocking tolerance must be positive, got {tolerance}")
    names = assembly.names
    cache: dict = {}
    out = {}
    for name, d in _directions(directions).items():
        depth = penetration_matrix(assembly, d, tolerance=tol, samples=samples, seed=seed, _cache=cache)
        i, j = np.nonzero(depth > tol)
        links = tuple((names[a], names[b]) for a, b in zip(i, j) if a != b)
        out[name] = BlockingGraph(name, d, tuple(names), links,
                                  {(names[a], names[b]): float(depth[a, b]) for a, b in zip(i, j) if a != b}, tol)
    return out


def write_blocking_graphs(graphs: dict[str, BlockingGraph], out_dir) -> list[Path]:
    """One ``GeomConstraints_<NAME>.json`` per graph in `out_dir`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [write_text(out / f"GeomConstraints_{g.name}.json", json.dumps(g.to_node_link(), indent=1) + "\n")
            for g in graphs.values()]


def read_blocking_graph(path) -> set[tuple[str, str]]:
    """Links of a node-link JSON file (FreeCAD-APLAN ground truth or ours).

    Raises
    ------
    InputError
        If the file is missing or not node-link JSON.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return {(str(link["source"]), str(link["target"])) for link in data["links"]}
    except FileNotFoundError:
        raise InputError(f"blocking graph {path} does not exist") from None
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise InputError(f"{path} is not a node-link graph with 'links' of source/target: {exc}") from None


def read_directions(path) -> dict[str, tuple[float, float, float]]:
    """Directions from JSON: a list of [x, y, z] or an object of name -> [x, y, z]."""
    data = read_json(path, "directions file", InputError)
    if not isinstance(data, (list, dict)) or not data:
        raise InputError(f"{path} must hold a non-empty list of [x, y, z] or an object of name -> [x, y, z]")
    return _directions(data)


def score_blocking(graphs: dict[str, BlockingGraph], truth_dir, assembly: Assembly | None = None, *,
                   sensitivity: tuple[float, float] | None = None) -> dict:
    """Precision and recall of links against FreeCAD-APLAN ground-truth files in `truth_dir`.

    Every ``GeomConstraints_<NAME>.json`` in `truth_dir` that has a graph of the same
    name is scored. With `assembly`, the graphs are recomputed at a small and a large
    contact tolerance (`sensitivity`, default ``(default_tolerance / 1000, 10 *
    default_tolerance)``); a link whose verdict changes between them is
    *tolerance-sensitive*: a sliding fit (button in the pen body) whose blocking depends
    on the fit's clearance and on how finely the cylinders were tessellated.

    Returns
    -------
    dict
        ``{"directions": {NAME: {precision, recall, tp, predicted, truth, missing,
        extra}}, "all": {...}, "differences": [{direction, link, kind, depth,
        tolerance_sensitive}], "sensitive": [{direction, link, in_truth, at_small,
        at_large}]}``; ``missing`` are true links we lack, ``extra`` ours that the truth
        lacks.
    """
    truth_dir = Path(truth_dir)
    per: dict = {}
    differences = []
    tp_all = pred_all = true_all = 0
    check = {}
    if assembly is not None:
        base = default_tolerance(assembly)
        lo, hi = sensitivity or (base / 1000, 10 * base)
        directions = {n: g.direction for n, g in graphs.items() if (truth_dir / f"GeomConstraints_{n}.json").is_file()}
        if directions:
            check = {"lo": blocking_graphs(assembly, directions, tolerance=lo),
                     "hi": blocking_graphs(assembly, directions, tolerance=hi)}
    for name, graph in graphs.items():
        path = truth_dir / f"GeomConstraints_{name}.json"
        if not path.is_file():
            continue
        truth = read_blocking_graph(path)
        ours = set(graph.links)
        tp = len(ours & truth)
        missing, extra = sorted(truth - ours), sorted(ours - truth)
        per[name] = {"precision": tp / len(ours) if ours else float(not truth),
                     "recall": tp / len(truth) if truth else 1.0,
                     "tp": tp, "predicted": len(ours), "truth": len(truth),
                     "missing": [list(x) for x in missing], "extra": [list(x) for x in extra]}
        tp_all, pred_all, true_all = tp_all + tp, pred_all + len(ours), true_all + len(truth)
        for kind, links in (("missing", missing), ("extra", extra)):
            for link in links:
                entry = {"direction": name, "link": list(link), "kind": kind,
                         "depth": graph.depth.get(link, 0.0)}
                if check and "lo" in check:
                    lo_has = link in set(check["lo"][name].links)
                    hi_has = link in set(check["hi"][name].links)
                    entry["tolerance_sensitive"] = lo_has != hi_has
                    entry["depth_at_small_tolerance"] = check["lo"][name].depth.get(link, 0.0)
                differences.append(entry)
    sensitive = []
    if check:
        for name in check["lo"]:
            truth = read_blocking_graph(truth_dir / f"GeomConstraints_{name}.json")
            small, large = set(check["lo"][name].links), set(check["hi"][name].links)
            for link in sorted(small ^ large):
                sensitive.append({"direction": name, "link": list(link), "in_truth": link in truth,
                                  "at_small": link in small, "at_large": link in large})
    return {
        "sensitive": sensitive,
        "directions": per,
        "all": {"precision": tp_all / pred_all if pred_all else float(not true_all),
                "recall": tp_all / true_all if true_all else 1.0, "tp": tp_all, "predicted": pred_all,
                "truth": true_all},
        "differences": differences,
    }
