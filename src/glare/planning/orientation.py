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

from dataclasses import dataclass

import numpy as np
import shapely
import trimesh

from ..model.assembly import Assembly
from ..model.plan import Plan, direction_label
from ..model.relation import RelationalModel
from ..parallel import WorkerPool, resolve_workers
from ..tolerances import TOLERANCES, Tolerances
from .stability import StabilityChecker, stable_order

__all__ = ["UpTrial", "UpChoice", "up_candidates", "fixture_base_area", "rank_ups", "describe"]

#: The axis directions, +z (the default) first.
_AXES = (("+z", (0, 0, 1)), ("-z", (0, 0, -1)), ("+x", (1, 0, 0)), ("-x", (-1, 0, 0)),
         ("+y", (0, 1, 0)), ("-y", (0, -1, 0)))


@dataclass(frozen=True, slots=True)
class UpTrial:
    """One up axis tried: ``label`` (``+y``, or ``base`` for the largest flat base's normal),
    ``up`` (3,) unit, the ``fixture`` it clamps, ``holds`` (steps needing a hand) and
    ``base_area`` (the fixture's footprint, units²)."""

    label: str
    up: tuple[float, float, float]
    fixture: str | None
    holds: int
    base_area: float

    def to_dict(self) -> dict:
        return {"label": self.label, "up": [round(x, 9) for x in self.up], "fixture": self.fixture,
                "holds": self.holds, "base_area": round(self.base_area, 6)}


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

    def trial(self, label: str, up) -> UpTrial:
        checker = StabilityChecker(self.assembly, self.relations, up=up, interfering=self.plan.interfering,
                                   tolerances=self.tolerances, interference=self.interference, world=self.world)
        ordered = stable_order(self.plan, checker, self.fixture)
        holds = sum(bool(s.hold) for s in ordered.steps)
        area = 0.0 if ordered.fixture is None else fixture_base_area(self.assembly, ordered.fixture, up,
                                                                      tolerances=self.tolerances)
        return UpTrial(label, tuple(float(x) for x in checker.up), ordered.fixture, holds, area)


def rank_ups(plan: Plan, assembly: Assembly, relations: RelationalModel, candidates, *, fixture: str | None = None,
             tolerances: Tolerances = TOLERANCES, interference: float = 0.0, world=None,
             workers: int | None = 1, pool=None) -> list[UpTrial]:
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

    Returns
    -------
    list of UpTrial
        Fewest holds first, then the largest fixture base.
    """
    work = _Trials(plan, assembly, relations, fixture, tolerances, interference, world)
    candidates = [(label, np.asarray(up, dtype=np.float64)) for label, up in candidates]
    workers = min(resolve_workers(workers), len(candidates))
    if pool is not None and len(candidates) > 1:
        if pool.assembly is not assembly or pool.world is not world:
            raise ValueError("rank_ups: the pool was made for another assembly or collision world")
        trials = pool.rank(plan, relations, candidates, fixture=fixture, tolerances=tolerances,
                           interference=interference)
    elif workers > 1:
        with WorkerPool(work, workers, stage="choosing the up axis") as pool:
            trials = pool.map("trial", candidates)
    else:
        trials = [work.trial(label, up) for label, up in candidates]
    order = sorted(range(len(trials)), key=lambda i: (trials[i].holds, -round(trials[i].base_area, 6), i))
    return [trials[i] for i in order]


def describe(trials: list[UpTrial], units: str) -> str:
    """One line on why the first of `trials` won."""
    best, rest = trials[0], trials[1:]
    named = best.label if best.label != "base" else f"{direction_label(best.up)} (the largest flat base's normal)"
    line = (f"up {named}: {best.holds} step(s) need a hand, fixture "
            f"{best.fixture} on a {best.base_area:.4g} {units}² base")
    if rest:
        line += "; tried " + ", ".join(f"{t.label} {t.holds} held/{t.base_area:.4g}" for t in rest)
    return line
