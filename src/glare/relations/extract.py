"""Assembly -> RelationalModel by geometric analysis (paper, section 3.2, training data).

Pipeline per assembly: parts without faces get mesh patches
(:func:`~glare.relations.mesh_patches.segment_patches`); threaded parts are the user's
plus the detected ones (:mod:`~glare.relations.threads`); candidate pairs come from an
R-tree and a BVH distance query (:mod:`~glare.relations.candidates`); each candidate
pair's faces are matched (:mod:`~glare.relations.brep`); a plane pair with a third
part between its faces (a washer under a screw head) is no contact.

Tolerances: each part's deviation is ISO 2768 of its bounding-box diagonal in the
chosen class; a pair accepts the sum of its two parts' deviations in plane distance and
axis offset, so every relation survives each part being displaced by its own class bound.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..model.assembly import Assembly
from ..model.relation import RelationalModel, RelationType
from ..parallel import WorkerPool, resolve_workers
from ..tolerances import TOLERANCES, Tolerances
from .brep import face_table, match_pair
from .candidates import candidate_pairs, part_tolerances
from .fasteners import part_cues
from .mesh_patches import segment_patches
from .threads import detect_threaded

__all__ = ["extract_relations", "with_patches"]

log = logging.getLogger(__name__)


def with_patches(assembly: Assembly) -> Assembly:
    """The assembly with mesh patches as faces on every part that has no faces."""
    if all(p.faces for p in assembly.parts):
        return assembly
    parts = tuple(p if p.faces else segment_patches(p) for p in assembly.parts)
    return replace(assembly, parts=parts)


def extract_relations(assembly: Assembly, *, tolerances: Tolerances = TOLERANCES, threaded=(),
                      detect_threads: bool = True, workers: int | None = 1,
                      meanwhile: Callable[[], object] | None = None, cues: dict | None = None) -> RelationalModel:
    """Congruent, concentric and screwed relations of an assembly, from its geometry.

    Parameters
    ----------
    assembly : Assembly
        Parts with B-rep faces, or bare meshes (segmented into patches here).
    tolerances : Tolerances
        ``iso_class`` sets the ISO 2768 class (f, m, c, v); ``angle_deg`` the parallelism
        tolerance; ``fit_clearance`` and ``clearance_series`` the radial gap a hole may
        leave round its shaft (:meth:`Tolerances.radial_clearance`).
    threaded : str or iterable of str
        Parts the user declares threaded: their concentric pairs that grip are screwed,
        with confidence 1.
    detect_threads : bool
        Also find threads from thread faces, fasteners' shapes (nuts, bolts, screws, set
        screws, inserts at ISO dimensions: :mod:`~glare.relations.fasteners`) or fastener
        names at ISO metric diameters; their screwed relations carry a lower confidence
        and say which cue decided (``evidence``). (A shaft modelled wider than its hole by
        more than any fit is screwed either way, with confidence 0.6.)
    workers : int or None
        Processes that match the candidate pairs (:func:`glare.parallel.resolve_workers`;
        None for ``GLARE_WORKERS`` or every core): the relations are the same, in the
        same order, for any number.
    meanwhile : callable, optional
        Called once, with no arguments, in this process while the workers match the pairs
        (after them with one worker): work of the caller's that does not need the relations
        (:func:`glare.run` builds its collision world).
    cues : dict or None
        Where given (and `detect_threads`), filled with ``name: (part, PartCues)``: each
        part as matched (faces or patches) and its
        :func:`~glare.relations.fasteners.part_cues`, so that a caller needs not find its
        fastener shapes again (:class:`glare.cell.grasps.Holder` does).

    Returns
    -------
    RelationalModel
        Relations in candidate-pair order. Face ids of parts that had no faces refer
        to the patches of :func:`with_patches` (deterministic, so a caller can rebuild
        them). ``threaded`` holds the user's and the
        detected threaded parts.

    Raises
    ------
    UnknownPartError
        If `threaded` names a part the assembly does not have.

    Examples
    --------
    >>> import trimesh
    >>> from glare.model import Assembly, Part
    >>> base = trimesh.creation.box((40, 40, 10))
    >>> top = trimesh.creation.box((20, 20, 10))
    >>> _ = top.apply_translation((0, 0, 10))
    >>> model = extract_relations(Assembly("stack", (Part("base", base.vertices, base.faces),
    ...                                               Part("top", top.vertices, top.faces))))
    >>> [(r.type.value, r.parts, r.direction.round(6).tolist(), r.region.area) for r in model]
    [('congruent', ('base', 'top'), [0.0, 0.0, -1.0], 400.0)]
    """
    threaded = (threaded,) if isinstance(threaded, str) else tuple(threaded)
    for name in threaded:
        assembly.part(name)  # raises UnknownPartError, with suggestions, for a wrong name
    assembly = with_patches(assembly)
    parts = assembly.parts
    threads = {name: 1.0 for name in threaded}
    margins = part_tolerances(parts, tolerances)
    pairs = candidate_pairs(parts, margins, extra=tolerances.fit_clearance)
    log.debug("%s: %d candidate pairs of %d parts", assembly.name, len(pairs), len(parts))
    work = _Extraction(parts, margins, tolerances, threads, detect_threads)
    workers = min(resolve_workers(workers, len(parts)), max(1, len(pairs)))
    if workers > 1:
        with WorkerPool(work, workers, stage="relation extraction") as pool:
            # Contiguous runs of the sorted pairs, so that a worker matches most of a part's
            # pairs and finds its face table and thread cues once.
            keys = [k * workers // len(pairs) for k in range(len(pairs))]
            submitted = pool.submit("match", pairs, keys=keys)
            if meanwhile is not None:
                meanwhile()
            found = pool.collect(submitted)
    else:
        found = [work.match(i, j) for i, j in pairs]
        if meanwhile is not None:
            meanwhile()
    relations = [r for pair, _ in found for r in pair]
    for _, fresh in found:
        work.shapes.update(fresh)
    detected = set()
    if detect_threads:
        shapes = {p.name: work.cues(k) for k, p in enumerate(parts)}
        detected = set(detect_threaded(parts, tolerances, shapes)) - set(threads)
        if cues is not None:
            cues.update((p.name, (p, shapes[p.name])) for p in parts)
    # A screwed relation found from thread-like interference alone makes its shaft's part threaded.
    interfering = {r.parts[0] for r in relations if r.type is RelationType.SCREWED}
    return RelationalModel(tuple(relations), frozenset(threads) | detected | interfering, tolerances, assembly.units)


class _Extraction:
    """One assembly's relation matching, pair by pair (in one process or in each worker).

    Face tables and thread cues (:attr:`shapes`, part name -> PartCues) are found on first
    use and kept."""

    def __init__(self, parts, margins: np.ndarray, tolerances: Tolerances, threads: dict[str, float],
                 detect_threads: bool) -> None:
        self.parts = parts
        self.margins = margins
        self.tolerances = tolerances
        self.threads = threads
        self.detect_threads = detect_threads
        self.shapes: dict = {}
        self.tables: dict[int, object] = {}
        self.bounds = np.array([p.bounds for p in parts]).reshape(-1, 2, 3)  # (n, 2, 3) lo, hi per part

    def table(self, k: int):
        if k not in self.tables:
            self.tables[k] = face_table(self.parts[k])
        return self.tables[k]

    def cues(self, k: int):
        """:func:`~glare.relations.fasteners.part_cues` of part `k`."""
        name = self.parts[k].name
        if name not in self.shapes:
            self.shapes[name] = part_cues(self.parts[k], self.tolerances)
        return self.shapes[name]

    def neighbours(self, i: int, j: int):
        """``find(lo, hi)``: the face tables of the parts, other than the pair, whose boxes
        meet the box: those that could lie between two of the pair's faces."""
        bounds = self.bounds

        def find(lo, hi):
            hit = np.nonzero(np.all(bounds[:, 0] <= hi, axis=1) & np.all(bounds[:, 1] >= lo, axis=1))[0]
            return [self.table(int(k)) for k in hit if k != i and k != j]
        return find

    def match(self, i: int, j: int) -> tuple[list, dict]:
        """The relations of the candidate pair ``(i, j)``, and the thread cues (by part name)
        this call found (the pair's two parts' cues, where not found before)."""
        a, b = self.parts[i], self.parts[j]
        fresh = {}
        if self.detect_threads:
            # Both parts' cues must be known: a part missing from them is taken for no fastener.
            fresh = {p.name: self.cues(k) for k, p in ((i, a), (j, b)) if p.name not in self.shapes}
        relations = match_pair(
            a, b, self.table(i), self.table(j), float(self.margins[i] + self.margins[j]), self.tolerances,
            (self.threads.get(a.name, 0.0), self.threads.get(b.name, 0.0)), neighbours=self.neighbours(i, j),
            shapes=self.shapes, detect_threads=self.detect_threads,
        )
        return relations, fresh
