"""Directional blocking graphs (NDBG) in FreeCAD-APLAN's node-link format, and their scores.

For a direction d, part A blocks part B (link ``A -> B``) when A, translated along d over
the whole extent of the assembly, collides with B. The judge is the planner's own swept
collision (:class:`glare.geometry.sweep.CollisionWorld`) with its contact tolerance set to
`tolerance`: touching and sliding contact does not block, nor does new penetration within
two facetted cylinders' chord error (a pin in its bushing), nor a fastener modelled at
nominal size leaving its hole along the axis. So a graph says what the planner will find.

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
from dataclasses import dataclass, replace
from pathlib import Path

import networkx as nx
import numpy as np

from ..errors import InputError
from ..geometry.sweep import CollisionWorld
from ..io.atomic import atomic_write_text as write_text
from ..io.atomic import read_json
from ..model.assembly import Assembly
from ..tolerances import TOLERANCES, Tolerances

__all__ = [
    "AXES", "BlockingGraph", "blocking_graphs", "write_blocking_graphs",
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
        ``(a, b)``: a moving along `direction` collides with b.
    tolerance : float
        The contact tolerance the graph was computed with (model units).
    """

    name: str
    direction: tuple[float, float, float]
    nodes: tuple[str, ...]
    links: tuple[tuple[str, str], ...]
    tolerance: float = 0.0

    def to_networkx(self) -> nx.DiGraph:
        """The graph as a networkx ``DiGraph``, with the direction and tolerance as graph data."""
        graph = nx.DiGraph(direction=list(self.direction), tolerance=self.tolerance)
        graph.add_nodes_from(self.nodes)
        graph.add_edges_from(self.links)
        return graph

    def to_node_link(self) -> dict:
        """FreeCAD-APLAN's networkx node-link JSON (plus ``directed`` and the direction)."""
        return nx.node_link_data(self.to_networkx(), edges="links", name="name")


def default_tolerance(assembly: Assembly, tolerances: Tolerances = TOLERANCES) -> float:
    """Contact tolerance for blocking: ``tolerances.contact``, but at least 1e-4 of the assembly diagonal.

    Tessellated cylinders lose ``r (1 - cos(pi / n))`` to their chords (0.01 mm for a 9 mm
    radius in 64 segments); a shaft meshed like that overlaps an equally meshed bore by
    about that much, which is not a block.
    """
    return max(tolerances.contact, 1e-4 * assembly.diagonal)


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


def blocking_graphs(assembly: Assembly, directions=None, *, tolerance: float | None = None, seed: int = 0,
                    progress=None) -> dict[str, BlockingGraph]:
    """Directional blocking graphs of `assembly`.

    Parameters
    ----------
    directions : None, sequence of (3,) float, or dict of str to (3,) float
        None: the six axes (``POS_X`` ... ``NEG_Z``). A list is named ``DIR_00`` ...
    tolerance : float or None
        Contact tolerance in model units (default :func:`default_tolerance`).
    seed : int
        Seeds the sweep's surface samples.
    progress : callable or None
        ``progress(done, total, label)`` after each direction.

    Returns
    -------
    dict of str to BlockingGraph
    """
    tol = default_tolerance(assembly) if tolerance is None else float(tolerance)
    if not tol > 0:
        raise InputError(f"blocking tolerance must be positive, got {tolerance}")
    world = CollisionWorld(assembly, tolerances=replace(TOLERANCES, contact=tol), seed=seed)
    names = assembly.names
    order = {n: k for k, n in enumerate(names)}
    wanted = _directions(directions)
    out = {}
    for k, (name, d) in enumerate(wanted.items()):
        links = [(a, b) for a in names for b in sorted(world.sweep(a, d, names).blockers, key=order.get)]
        out[name] = BlockingGraph(name, d, tuple(names), tuple(links), tol)
        if progress is not None:
            progress(k + 1, len(wanted), name)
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
        graph = nx.node_link_graph(data, directed=True, multigraph=False, edges="links", name="name")
        return {(str(a), str(b)) for a, b in graph.edges}
    except FileNotFoundError:
        raise InputError(f"blocking graph {path} does not exist") from None
    except (json.JSONDecodeError, KeyError, TypeError, nx.NetworkXError) as exc:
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
        extra}}, "all": {...}, "differences": [{direction, link, kind,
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
                entry = {"direction": name, "link": list(link), "kind": kind}
                if check and "lo" in check:
                    lo_has = link in set(check["lo"][name].links)
                    hi_has = link in set(check["hi"][name].links)
                    entry["tolerance_sensitive"] = lo_has != hi_has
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
