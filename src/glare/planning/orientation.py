"""Which way is up: the up axis and fixture that leave the fewest steps needing a hand.

CAD is often modelled along y (a flange coupling, a clutch), and judged with +z up it lies
on its side: most states of its assembly order then hold a part only by hand. ``--up auto``
tries the six axis directions and the normal of the largest flat base the whole assembly
can stand on (a facet of its convex hull), checks one plan's assembly order under each
(:func:`.stability.stable_order`) and ranks them by

1. fewer steps that need a hand to hold a part,
2. then a larger fixture base: the footprint (convex hull, projected along up) of the
   fixture's lowest faces that face down, what the cell clamps it on,
3. then the order of :func:`up_candidates` (+z first, the default).

Examples
--------
>>> from glare import examples
>>> [label for label, _ in up_candidates(examples.load("stack"))]
['+z', '-z', '+x', '-x', '+y', '-y']
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely
import trimesh

from ..model.assembly import Assembly
from ..model.plan import Plan, direction_label
from ..model.relation import RelationalModel
from ..parallel import WorkerPool, resolve_workers
from ..tolerances import TOLERANCES, Tolerances
from .stability import StabilityChecker, default_fixture, part_masses, stable_order

__all__ = ["UpTrial", "UpChoice", "up_candidates", "fixture_base_area", "rank_ups", "describe"]

#: The axis directions, +z (the default) first.
_AXES = (("+z", (0, 0, 1)), ("-z", (0, 0, -1)), ("+x", (1, 0, 0)), ("-x", (-1, 0, 0)),
         ("+y", (0, 1, 0)), ("-y", (0, -1, 0)))


@dataclass(frozen=True, slots=True)
class UpTrial:
    """One up axis tried: ``label`` (``+y``, or ``base`` for the largest flat base's normal),
    ``up`` (3,) unit, the ``fixture`` it clamps, ``holds`` (steps needing a hand) and
    ``base_area`` (the fixture's footprint, units²). ``pruned``: the order needs more
    hands than the best axis (its check may have stopped there); ``holds`` is then the
    best's plus one, a lower bound. The first candidate (+z) is always counted in full."""

    label: str
    up: tuple[float, float, float]
    fixture: str | None
    holds: int
    base_area: float
    pruned: bool = False

    def to_dict(self) -> dict:
        return {"label": self.label, "up": [round(x, 9) for x in self.up], "fixture": self.fixture,
                "holds": self.holds, "base_area": round(self.base_area, 6), "pruned": self.pruned}


@dataclass(frozen=True, slots=True)
class UpChoice:
    """What ``--up auto`` chose and why: ``chosen`` among ``trials`` (best first), ``reason``
    one line for the user."""

    chosen: UpTrial
    trials: tuple[UpTrial, ...]
    reason: str

    def to_dict(self) -> dict:
        return {"chosen": self.chosen.to_dict(), "reason": self.reason, "trials": [t.to_dict() for t in self.trials]}


def up_candidates(assembly: Assembly, *, tolerances: Tolerances = TOLERANCES) -> list[tuple[str, np.ndarray]]:
    """``[(label, up (3,))]``: the six axis directions, +z first, then, when it is off every
    axis by more than ``tolerances.angle_deg``, ``base``: the inward normal of the largest
    facet of the assembly's convex hull (it stands on that facet)."""
    out = [(label, np.array(v, dtype=np.float64)) for label, v in _AXES]
    points = np.vstack([p.vertices for p in assembly.parts])
    try:
        hull = trimesh.convex.convex_hull(points)
    except Exception:  # noqa: BLE001 -- qhull refuses flat or degenerate point sets: no base then
        return out
    if len(hull.facets):
        k = int(np.argmax(hull.facets_area))
        normal = np.asarray(hull.facets_normal[k], dtype=np.float64)
    else:
        k = int(np.argmax(hull.area_faces))
        normal = np.asarray(hull.face_normals[k], dtype=np.float64)
    up = -normal / np.linalg.norm(normal)
    if max(float(up @ v) for _, v in out) < np.cos(np.radians(tolerances.angle_deg)):
        out.append(("base", up))
    return out


def fixture_base_area(assembly: Assembly, part: str, up, *, tolerances: Tolerances = TOLERANCES) -> float:
    """Footprint of `part` on the table under `up`, units².

    The convex hull, projected along `up`, of its triangles that face down (within
    ``tolerances.support_angle_deg``) and lie within 1 % of its height of its lowest point.
    """
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    mesh = assembly.part(part).mesh
    heights = mesh.vertices @ up
    low = heights.min() + 0.01 * max(float(np.ptp(heights)), tolerances.contact)
    down = mesh.face_normals @ up <= -np.cos(np.radians(tolerances.support_angle_deg))
    base = down & (heights[mesh.faces].max(axis=1) <= low)
    if not base.any():
        return 0.0
    seed = np.eye(3)[int(np.argmin(np.abs(up)))]
    e1 = np.cross(up, seed)
    e1 /= np.linalg.norm(e1)
    frame = np.vstack([e1, np.cross(up, e1)])
    flat = mesh.vertices[np.unique(mesh.faces[base])] @ frame.T
    return float(shapely.MultiPoint(flat).convex_hull.area)


class _Trials:
    """The stability check of one plan under one up axis after another (a worker's task)."""

    def __init__(self, plan, assembly, relations, fixture, tolerances, interference, world) -> None:
        self.plan, self.assembly, self.relations, self.fixture = plan, assembly, relations, fixture
        self.tolerances, self.interference, self.world = tolerances, interference, world
        # Weights and centres of mass do not depend on the up axis: found once for every trial.
        self.masses = part_masses(assembly)
        # So do the scenes of single parts the contact rays run against.
        self.scenes: dict[int, tuple] = {}

    def trial(self, label: str, up, most_holds: int | None = None) -> UpTrial:
        """`up` tried; with `most_holds`, given up (``pruned``) once it needs more holds."""
        return self.check(label, up, most_holds)[0]

    def check(self, label: str, up, most_holds: int | None = None):
        """``(trial, its StabilityChecker, the plan's stable order or None where pruned)``."""
        checker = StabilityChecker(self.assembly, self.relations, up=up, interfering=self.plan.interfering,
                                   tolerances=self.tolerances, interference=self.interference, world=self.world,
                                   masses=self.masses, scenes=self.scenes)
        ordered = stable_order(self.plan, checker, self.fixture, most_holds=most_holds)
        if ordered is None:
            fixture, holds = default_fixture(self.plan, checker) if self.fixture is None else self.fixture, most_holds + 1
        else:
            fixture, holds = ordered.fixture, sum(bool(s.hold) for s in ordered.steps)
        area = 0.0 if fixture is None else fixture_base_area(self.assembly, fixture, up, tolerances=self.tolerances)
        return (UpTrial(label, tuple(float(x) for x in checker.up), fixture, holds, area, pruned=ordered is None),
                checker, ordered)


def rank_ups(plan: Plan, assembly: Assembly, relations: RelationalModel, candidates, *, fixture: str | None = None,
             tolerances: Tolerances = TOLERANCES, interference: float = 0.0, world=None,
             workers: int | None = 1, pool=None, kept: dict | None = None) -> list[UpTrial]:
    """Each of `candidates` (``[(label, up (3,))]``) tried on `plan`'s assembly order, best first.

    Parameters
    ----------
    plan : Plan
        Planned once; each up axis reorders it for stability (:func:`.stability.stable_order`).
    assembly : Assembly
    relations : RelationalModel
    candidates : list of (str, (3,) float)
        As :func:`up_candidates` gives them; ties keep this order.
    fixture : str or None
        The part the cell clamps; None lets each up axis find its own (:func:`.stability.default_fixture`).
    tolerances, interference, world
        As :class:`.stability.StabilityChecker`'s.
    workers : int or None
        Processes that check the axes at once (:mod:`glare.parallel`; None for
        ``GLARE_WORKERS`` or every core); the ranking is the same for any number.
    pool : glare.planning.planner.PlanningPool or None
        Workers already forked with `assembly` and `world`, used instead of `workers`.
    kept : dict or None
        Where given and this process checked the first candidate, ``kept[label] =
        (checker, stable order)`` of it (:class:`.stability.StabilityChecker`, the
        :func:`.stability.stable_order` of `plan`): a caller that goes on with that axis
        reuses the checker's contacts and verdicts instead of finding them again.

    Returns
    -------
    list of UpTrial
        Fewest holds first, then the largest fixture base. The first candidate is checked
        to the end; each other one, ``base`` first, only until it needs more holds than the
        best so far (it cannot come first then), and marked ``pruned`` when it needs more
        than the best.
    """
    work = _Trials(plan, assembly, relations, fixture, tolerances, interference, world)
    candidates = [(label, np.asarray(up, dtype=np.float64)) for label, up in candidates]
    if not candidates:
        return []
    if pool is not None and pool.assembly is not assembly or pool is not None and pool.world is not world:
        raise ValueError("rank_ups: the pool was made for another assembly or collision world")
    trials: list[UpTrial | None] = [None] * len(candidates)
    # The first candidate, then the largest flat base (where it is not +z it is most often
    # the winner), then the rest: the best count so far bounds every later check.
    sequence = sorted(range(len(candidates)), key=lambda i: (i != 0, candidates[i][0] != "base", i))
    shared = pool is not None and len(candidates) > 1
    workers = pool.workers if shared else min(resolve_workers(workers), len(candidates))
    own = None
    if not shared and workers > 1:
        own = WorkerPool(work, workers, stage="choosing the up axis")
    try:
        if shared:
            pool.adopt_trials(plan, relations, fixture=fixture, tolerances=tolerances, interference=interference)
        for k in range(0, len(sequence), workers):
            batch = sequence[k:k + workers]
            counted = [t.holds for t in trials if t is not None and not t.pruned]
            # The first batch, the first candidate in it, is counted in full.
            tasks = [(*candidates[i], min(counted) if counted else None) for i in batch]
            if shared:
                found = pool.map("_trial", tasks)
            elif own is not None:
                found = own.map("trial", tasks)
            else:
                found = []
                for i, task in zip(batch, tasks):
                    trial, checker, ordered = work.check(*task)
                    if i == 0 and kept is not None:
                        kept[trial.label] = (checker, ordered)
                    found.append(trial)
            for i, trial in zip(batch, found):
                trials[i] = trial
        if shared:
            pool.gather_nudges()
    finally:
        if own is not None:
            own.close()
    # Which checks stopped early depends on how many ran at once; reported alike, each one
    # (but the first) that needs more hands than the best is a lower bound, stopped or not.
    best = min(t.holds for t in trials if not t.pruned)
    trials = [trials[0]] + [t if t.holds <= best else replace(t, holds=best + 1, pruned=True) for t in trials[1:]]
    order = sorted(range(len(trials)), key=lambda i: (trials[i].holds, -round(trials[i].base_area, 6), i))
    return [trials[i] for i in order]


def describe(trials: list[UpTrial], units: str) -> str:
    """One line on why the first of `trials` won."""
    best, rest = trials[0], trials[1:]
    named = best.label if best.label != "base" else f"{direction_label(best.up)} (the largest flat base's normal)"
    line = (f"up {named}: {best.holds} step(s) need a hand, fixture "
            f"{best.fixture} on a {best.base_area:.4g} {units}² base")
    if rest:
        line += "; tried " + ", ".join(f"{t.label} {'>' + str(t.holds - 1) if t.pruned else t.holds} held/"
                                       f"{t.base_area:.4g}" for t in rest)
    return line
