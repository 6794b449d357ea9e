"""Replay a plan step by step and judge every removal with exact boolean sweeps.

See :mod:`glare.verify` for the method and its reasons.
"""

from __future__ import annotations

import enum
from dataclasses import replace
import time

import numpy as np

from ..errors import InputError, PlanFileError
from ..model.assembly import Assembly
from ..model.plan import Plan
from ..parallel import resolve_workers
from ..tolerances import TOLERANCES, Tolerances, mm_per_unit
from .boolean import BooleanSweep
from .grasps import GraspReplay
from .rays import RayHits, RaySweep
from .report import StepFailure, Unjudged, ValidationReport
from .solids import Solid, frame, shadows_overlap, solid

__all__ = ["RayCheck", "validate"]


class RayCheck(enum.StrEnum):
    """Where the ray sweep runs (see :mod:`.rays`)."""

    UNJUDGED = "unjudged"  # only pairs the boolean sweep cannot judge (open meshes); it decides those
    ALL = "all"            # also every judged pair, as a cross-check reported in checks["rays"]
    NONE = "none"


def _as_ray_check(value) -> RayCheck:
    try:
        return RayCheck(str(value).lower())
    except ValueError:
        raise InputError(f"rays must be one of {', '.join(RayCheck)}, got {value!r}") from None


def validate(
    assembly: Assembly,
    plan: Plan,
    *,
    tolerances: Tolerances = TOLERANCES,
    strict: bool = False,
    interference: float = 0.0,
    rays: RayCheck | str = RayCheck.UNJUDGED,
    n_samples: int = 4000,
    seed: int = 0,
    workers: int | None = 1,
) -> ValidationReport:
    """Replay `plan` on `assembly`; judge each removal by the overlap volumes along its travel.

    Each step moves its part, or its group of parts as one rigid unit, along its direction
    against every part still in place (all parts not yet removed, including those the plan
    leaves), from the assembled pose until it is past all of them: the removal to infinity
    that the plan implies. A group's subplan is replayed on the group alone.

    Parameters
    ----------
    assembly : Assembly
    plan : Plan
    tolerances : Tolerances
        ``iso_class`` and ``verify_depth_share`` set the allowance, ``verify_deep_share``
        what counts as a deep rest overlap, ``verify_step_share`` the sampling, ``contact``
        the gap under which shadows and distances count as touching.
    strict : bool
        Pairs no check could judge (open meshes, deep overlaps whose readings disagree) are
        failures too (reason ``unjudged``).
    interference : float
        Extra allowed penetration depth (model units), as given to the planner for sloppy CAD.
    rays : RayCheck or str
        ``unjudged`` (default): the ray sweep judges pairs with an open mesh (they stay listed
        as unjudged); ``all``: it also cross-checks every judged pair (reported only);
        ``none``: it does not run.
    n_samples : int
        Surface samples per part for the ray sweep.
    seed : int
        Seeds those samples.
    workers : int or None
        Processes that judge the steps (:mod:`glare.parallel`; None for ``GLARE_WORKERS`` or
        every core). Each step is judged against the parts in place before it, whatever was
        judged before, so the report is the same for any number.

    Returns
    -------
    ValidationReport

    Raises
    ------
    PlanFileError
        If the plan names a part the assembly does not have.
    InputError
        For a negative or NaN `interference`, an unknown `rays` option or unit.
    """
    if not np.isfinite(interference) or interference < 0:
        raise InputError(f"interference must be a finite length >= 0, got {interference}")
    rays = _as_ray_check(rays)
    known = set(assembly.names)
    for s in plan.steps:
        for name in s.parts:
            if name not in known:
                raise PlanFileError(f"the plan removes {name!r}, which the assembly {assembly.name!r} does not have")
    replay = _Replay(assembly, tolerances, interference, rays, n_samples, seed)
    grasps = GraspReplay(replay, plan)
    # The replay's order first (what is in place at each step), then the judging of the
    # steps, which depends on nothing else and so may run in any order and any process.
    items: list = []
    jobs: list[tuple[int, tuple[str, ...]]] = []
    remaining = list(assembly.names)
    seen: set[str] = set()
    for k, step in enumerate(plan.steps):
        twice = [name for name in step.parts if name in seen]
        if twice:
            items.append([StepFailure(step.index, ", ".join(twice), "duplicate")])
            continue
        seen.update(step.parts)
        d = np.asarray(step.direction, dtype=np.float64)
        if np.isfinite(d).all() and abs(np.linalg.norm(d) - 1.0) <= 1e-6:
            items.append(len(jobs))
            jobs.append((k, tuple(remaining)))
        else:
            items.append([StepFailure(step.index, step.part, "direction", detail=f"not a unit vector: {tuple(d)}")])
        for name in step.parts:
            remaining.remove(name)
        if step.subplan is not None:
            subplan = step.subplan if step.subplan.hands else replace(step.subplan, hands=plan.hands)
            inner = validate(assembly.subset(list(step.parts)), subplan, tolerances=tolerances,
                             interference=interference, strict=strict, rays=rays, n_samples=n_samples, seed=seed)
            items.append([replace(f, detail=f"in the subplan of step {step.index}: {f.detail}") for f in inner.failures])
    judged = _Steps(plan, replay, grasps).judge_all(jobs, resolve_workers(workers, len(jobs)))
    failures: list[StepFailure] = []
    for item in items:
        failures += judged[item] if isinstance(item, int) else item
    checked = len(jobs)
    if plan.success and remaining:
        failures.append(StepFailure(-1, ", ".join(remaining), "success", (), "the plan claims success but leaves them"))
    if strict:
        failures += [StepFailure(u.index, u.part, "unjudged", (u.other,), f"{u.reason}: {u.detail}")
                     for u in replay.unjudged]
    checks = replay.checks()
    if grasps.checked or plan.hands:
        checks["grasps"] = {"checked": grasps.checked}
    return ValidationReport(valid=not failures, failures=failures, checked=checked, unjudged=replay.unjudged,
                            checks=checks, strict=strict)


class _Steps:
    """The judging of a plan's steps, each against the parts in place before it."""

    def __init__(self, plan: Plan, replay: _Replay, grasps: GraspReplay) -> None:
        self.plan, self.replay, self.grasps = plan, replay, grasps

    def judge(self, k: int, remaining: tuple[str, ...]) -> list[StepFailure]:
        """The failures of step `k` of the plan (the part sweep, then the grasp)."""
        step = self.plan.steps[k]
        d = np.asarray(step.direction, dtype=np.float64)
        # A group moves as one rigid unit: its parts are swept against the rest only.
        return (self.replay.step(step.index, step.parts, d, step.distance, list(remaining))
                + self.grasps.step(step, list(remaining)))

    def judge_all(self, jobs: list[tuple[int, tuple[str, ...]]], workers: int) -> list[list[StepFailure]]:
        """The failures of each job ``(k, remaining)``, in job order."""
        if workers <= 1 or len(jobs) < 2 * workers:
            return [self.judge(k, remaining) for k, remaining in jobs]
        from ..parallel import WorkerPool

        # Every solid is built once, before the fork, not once per worker (their repair notes
        # are still counted where a step first meets the part).
        replay = self.replay
        for name in replay.assembly.names:
            if name not in replay.solids:
                replay.solids[name] = solid(replay.assembly.part(name))
        # Runs of consecutive steps, a few per worker: early steps have more parts in place
        # and cost more, so small runs keep both busy to the end.
        size = max(1, -(-len(jobs) // (4 * workers)))
        chunks = [jobs[i:i + size] for i in range(0, len(jobs), size)]
        out: list[list[StepFailure]] = []
        with WorkerPool(self, workers, stage="validation") as pool:
            for found, found_by in pool.map("judge_chunk", [(c,) for c in chunks]):
                out += found
                self.replay.absorb(found_by)
                self.grasps.checked += found_by["grasps_checked"]
        return out

    def judge_chunk(self, jobs) -> tuple[list[list[StepFailure]], dict]:
        """A worker's :meth:`judge` of each of `jobs`, and what its replay found on the way
        (:meth:`_Replay.absorb` adds it to the parent's)."""
        before = self.replay.mark()
        checked = self.grasps.checked
        found = [self.judge(k, remaining) for k, remaining in jobs]
        found_by = self.replay.since(before)
        found_by["grasps_checked"] = self.grasps.checked - checked
        return found, found_by


class _Replay:
    """The state of one validation: solids built once per part, both sweeps, what they found."""

    def __init__(self, assembly: Assembly, tolerances: Tolerances, interference: float, rays: RayCheck,
                 n_samples: int, seed: int) -> None:
        self.assembly = assembly
        self.scale = max(assembly.diagonal, 1e-9)
        self.contact = max(tolerances.contact, 1e-7 * self.scale)
        self.slack = max(10.0 * self.contact, 1e-6 * self.scale)
        self.units = assembly.units or "units"
        self.booleans = BooleanSweep(tolerances, mm_per_unit(assembly.units), interference, self.units)
        self.rays = rays
        self.ray_sweep = None if rays is RayCheck.NONE else RaySweep(self._surface, self.booleans.depth_of,
                                                                     self.contact, n_samples, seed)
        self.solids: dict[str, Solid] = {}
        #: each part's solid's repair note, in the order the parts were first judged
        self.repaired: dict[str, str] = {}
        self.unjudged: list[Unjudged] = []
        self.notes: list[str] = []
        self.disagreements: list[str] = []
        self.stats = {"pairs": 0, "collisions": 0, "deep": 0, "boolean_s": 0.0, "rays_s": 0.0, "ray_hits": 0}

    def solid(self, name: str) -> Solid:
        if name not in self.solids:
            self.solids[name] = solid(self.assembly.part(name))
        if name not in self.repaired:
            self.repaired[name] = self.solids[name].repaired
        return self.solids[name]

    def _counters(self) -> dict:
        out = dict(self.stats, positions=self.booleans.positions, prisms=self.booleans.prisms)
        if self.ray_sweep is not None:
            out.update(ray_pairs=self.ray_sweep.pairs, ray_rays=self.ray_sweep.rays,
                       ray_winding=self.ray_sweep.winding_queries)
        return out

    def mark(self) -> tuple:
        """Where the findings stand now, for :meth:`since` (a worker's start of a task)."""
        self.repaired = {}
        return len(self.unjudged), len(self.notes), len(self.disagreements), self._counters()

    def since(self, mark: tuple) -> dict:
        """What was found since `mark`: the lists' new entries and the counters' increments."""
        unjudged, notes, disagreements, counters = mark
        now = self._counters()
        return {"unjudged": self.unjudged[unjudged:], "notes": self.notes[notes:],
                "disagreements": self.disagreements[disagreements:], "repaired": dict(self.repaired),
                "counters": {key: now[key] - counters[key] for key in now}}

    def absorb(self, found: dict) -> None:
        """Add a worker's findings (:meth:`since`), in the order of the steps it judged."""
        self.unjudged += found["unjudged"]
        self.notes += found["notes"]
        self.disagreements += found["disagreements"]
        for name, note in found["repaired"].items():
            self.repaired.setdefault(name, note)
        counters = found["counters"]
        for key in self.stats:
            self.stats[key] += counters[key]
        self.booleans.positions += counters["positions"]
        self.booleans.prisms += counters["prisms"]
        if self.ray_sweep is not None:
            self.ray_sweep.pairs += counters["ray_pairs"]
            self.ray_sweep.rays += counters["ray_rays"]
            self.ray_sweep.winding_queries += counters["ray_winding"]

    def _surface(self, name: str):
        """The surface the rays meet: the solid's, so shells flipped for booleans face out."""
        s = self.solid(name)
        if s.manifold is None:
            part = self.assembly.part(name)
            return part.vertices, part.triangles, s.diagonal, False
        mesh = s.manifold.to_mesh64()
        return (np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts, dtype=np.int64), s.diagonal,
                True)

    def step(self, index: int, moving: tuple[str, ...], d: np.ndarray, distance: float,
             remaining: list[str]) -> list[StepFailure]:
        """Sweep the set `moving` along `d` against the parts of `remaining` outside it."""
        hits: dict[str, str] = {}
        short: set[str] = set()
        axes = frame(d)
        others = [self.solid(n) for n in remaining if n not in moving]
        for m in (self.solid(name) for name in moving):
            m_lo, m_hi = m.span(d)
            for q in _candidates(m, d, others, self.scale, self.contact):
                q_lo, q_hi = q.span(d)
                if q_hi <= m_lo + self.contact or not shadows_overlap(m, q, axes, self.contact):
                    continue
                if m_lo + distance < q_hi - self.slack:
                    short.add(q.name)
                # Where the parts can meet: their spans along d, their boxes and their convex
                # hulls overlap.
                t_start, t_stop = _box_interval(m, q, d, q_lo - m_hi, q_hi - m_lo, self.contact)
                t_start, t_stop = _hull_interval(m, q, d, t_start, t_stop, self.contact)
                if t_stop < max(t_start, 0.0):
                    continue
                found = self._pair(index, m, q, d, axes, t_start, t_stop)
                if found:
                    hits[q.name] = found
        failures = []
        if hits:
            names = sorted(hits)
            failures.append(StepFailure(index, ", ".join(moving), "collision", tuple(names),
                                        "; ".join(f"{n}: {hits[n]}" for n in names)))
        if short:
            failures.append(StepFailure(index, ", ".join(moving), "distance", tuple(sorted(short)),
                                        f"travels {distance:.4g} {self.units}, not past them"))
        return failures

    def _pair(self, index: int, m: Solid, q: Solid, d: np.ndarray, axes: np.ndarray, t_start: float,
              t_stop: float) -> str:
        """Judge one pair; the evidence of a collision, or an empty string."""
        if m.problem or q.problem:
            return self._open_pair(index, m, q, d, axes, t_stop)
        t = time.perf_counter()
        verdict = self.booleans.judge(m, q, d, t_start, t_stop)
        self.stats["boolean_s"] += time.perf_counter() - t
        self.stats["pairs"] += 1
        self.stats["deep"] += verdict.deep
        if verdict.kind == "unjudged":
            reason = "deep overlap" if verdict.deep else "self-intersecting mesh"
            self.unjudged.append(Unjudged(index, m.name, q.name, reason, verdict.detail))
        elif verdict.kind == "clear" and verdict.deep:
            self.notes.append(f"step {index}: {m.name} / {q.name} {verdict.detail}: clear either way")
        if self.rays is RayCheck.ALL:
            found = self._rays(m, q, d, axes, t_stop)
            if found.collision != (verdict.kind == "collision"):
                self.disagreements.append(f"step {index}: {m.name} / {q.name}: booleans {verdict.kind}, "
                                          f"rays: {found.describe()}")
        if verdict.kind == "collision":
            self.stats["collisions"] += 1
            return verdict.detail
        return ""

    def _open_pair(self, index: int, m: Solid, q: Solid, d: np.ndarray, axes: np.ndarray, t_stop: float) -> str:
        """A pair with an open mesh: listed as unjudged (no exact check); the rays, confirmed
        by winding number, decide a collision."""
        bad = [s for s in (m, q) if s.problem]
        why = "; ".join(f"{s.name}: {s.problem}" for s in bad)
        found = ""
        if self.ray_sweep is not None:
            rays = self._rays(m, q, d, axes, t_stop)
            why += f"; rays: {rays.describe()}"
            if rays.collision:
                found = (f"{rays.entering} rays enter it, each deeper than the allowance (generalised winding "
                         f"number; {', '.join(s.name for s in bad)} open, no exact check)")
        self.unjudged.append(Unjudged(index, m.name, q.name, "open mesh", why))
        return found

    def _rays(self, m: Solid, q: Solid, d: np.ndarray, axes: np.ndarray, t_stop: float) -> RayHits:
        t = time.perf_counter()
        found = self.ray_sweep.hits(m.name, q.name, d, axes, t_stop)
        self.stats["rays_s"] += time.perf_counter() - t
        self.stats["ray_hits"] += found.collision
        return found

    def checks(self) -> dict:
        """What each check did and found, for :attr:`ValidationReport.checks`."""
        notes = self.notes + [f"{name}: {note}" for name, note in self.repaired.items() if note]
        stats = self.stats
        boolean = {"pairs": stats["pairs"], "positions": self.booleans.positions, "prisms": self.booleans.prisms,
                   "collisions": stats["collisions"], "deep": stats["deep"], "unjudged": len(self.unjudged),
                   "seconds": stats["boolean_s"], "notes": notes}
        if self.ray_sweep is None:
            rays = {"ran": False, "why": "rays='none'"}
        else:
            rays = {"mode": self.rays.value, "pairs": self.ray_sweep.pairs, "rays": self.ray_sweep.rays,
                    "hits": stats["ray_hits"], "winding": self.ray_sweep.winding_queries,
                    "seconds": stats["rays_s"], "notes": self.disagreements}
        return {"boolean": boolean, "rays": rays}


def _candidates(m: Solid, d: np.ndarray, others: list[Solid], scale: float, gap: float) -> list[Solid]:
    """Broad phase: parts whose box meets the box `m` sweeps along `d` to beyond the assembly."""
    if not others:
        return []
    far = 2.0 * scale
    lo = m.lo + np.minimum(d, 0.0) * far - gap
    hi = m.hi + np.maximum(d, 0.0) * far + gap
    olo = np.array([o.lo for o in others])
    ohi = np.array([o.hi for o in others])
    keep = np.all(olo <= hi, axis=1) & np.all(ohi >= lo, axis=1)
    return [o for o, k in zip(others, keep) if k]


def _box_interval(m: Solid, q: Solid, d: np.ndarray, start: float, stop: float, gap: float) -> tuple[float, float]:
    """Narrow [start, stop] to the travels at which the box of `m` moved along `d` meets the
    box of `q`: the exact positions where box contact begins and ends. Empty: stop < start."""
    for i in range(3):
        if abs(d[i]) < 1e-12:
            if m.lo[i] > q.hi[i] + gap or m.hi[i] < q.lo[i] - gap:
                return 0.0, -1.0
            continue
        a, b = (q.lo[i] - gap - m.hi[i]) / d[i], (q.hi[i] + gap - m.lo[i]) / d[i]
        start, stop = max(start, min(a, b)), min(stop, max(a, b))
    return start, stop


def _hull_interval(m: Solid, q: Solid, d: np.ndarray, start: float, stop: float, gap: float) -> tuple[float, float]:
    """Narrow [start, stop] to the travels at which the convex hull of `m` moved along `d`
    can meet that of `q`: on every face normal of either hull (a separating axis for convex
    sets) their projections must overlap within `gap`. Empty: stop < start."""
    axes = np.vstack([m.hull_normals, q.hull_normals])
    if len(axes) == 0:
        return start, stop
    pm, pq = m.hull @ axes.T, q.hull @ axes.T
    m_lo, m_hi, q_lo, q_hi = pm.min(axis=0), pm.max(axis=0), pq.min(axis=0), pq.max(axis=0)
    rate = axes @ d
    still = np.abs(rate) < 1e-12
    if np.any(still & ((m_lo > q_hi + gap) | (m_hi < q_lo - gap))):
        return 0.0, -1.0
    moving = ~still
    a = (q_lo[moving] - gap - m_hi[moving]) / rate[moving]
    b = (q_hi[moving] + gap - m_lo[moving]) / rate[moving]
    if len(a):
        start, stop = max(start, float(np.max(np.minimum(a, b)))), min(stop, float(np.min(np.maximum(a, b))))
    return start, stop
