"""Geometric-symbolic disassembly planner (paper algorithms 2 and 3).

Rounds and levels
-----------------
Planning runs in rounds; round ``j`` is the visibility level ``j`` of its removals. A round
fixes the assembly state (the parts still in place and their relations), splits it into
connected subgraphs of the relation graph (algorithm 2's queue: each subgraph is its own
problem, in queue order), and tries every part of every subgraph, cheapest connection cost
first (``free < agpp < fits < rot < lin < fix``). Each try is algorithm 3: the relative space
W_r (:mod:`.space`), visibility ray casting and clustering (:mod:`.visibility`), then
collision-checked removal (:mod:`glare.geometry.sweep`) of the ranked candidates; the first free one is
d_a. Every part removed in a round was checked against the state at the start of that round,
so the parts of one level can leave in any order. Then the removed parts and their relations
are deleted from the graph, the neighbours' spaces and sdof are recomputed, and the next
round starts on the new subgraphs.

Relations are hints, geometry is the judge. Within a round the planner first tries the
directions the relations allow, and a part that others rest on (a contact normal within 45°
of ``up``) or the biggest part of a group of touching parts (its base, by bounding box) waits
while anything else can leave, so a stack comes apart from the top and a slider leaves its
block, with or without relations. Only
when a round removes nothing that way does it try every part along the whole sphere of
directions, so missing or wrong relations cost time, never a collision. When that also
removes nothing the plan ends with ``success=False``, and every part left lists its sdof, the
directions tried and the parts that blocked each.

A try whose result depends only on parts still in place (its relation partners, the parts
its rays entered and the parts that blocked its candidates) is not repeated until one of
them leaves; so blocked parts cost nothing per round, and interlocked assemblies end after
one round.

Grasps (with a cell, :mod:`glare.cell.grasps`): a direction free for the part is free for
the step only when some grasp's hand is clear too (approach, grasp and the whole removal,
against the parts in place); otherwise the parts the hand hit count as its blockers, so the
part waits until they are gone, and the hand's blockers among the parts removed before go
into ``after`` like the part's own. A round in which every free part lacks a grasp removes
those of its first tier without one (``grasp_reason`` says why), so grasps reorder a plan but
never make it fail. Group moves, module moves and subplans get their grasps afterwards, in
the plan's order (:func:`glare.cell.grasps.plan_grasps`).

Primitives (twist, pull, move, put) and the tool of each removal: :mod:`.primitives`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import networkx as nx
import numpy as np

from ..errors import InputError, UnknownPartError
from ..geometry.overlap import deep_overlaps
from ..geometry.rays import RayScene
from ..geometry.sampling import surface_samples
from ..geometry.sweep import CollisionWorld
from ..model.assembly import Assembly
from ..model.plan import Plan, Step, Timings, Unremoved, direction_label
from ..model.relation import Relation, RelationalModel, RelationType
from ..parallel import resolve_workers
from ..tolerances import TOLERANCES, Tolerances
from .groups import blocking_groups, fastened_modules, free_group_direction, group_directions, group_step
from .primitives import removal_primitives
from .space import RelativeSpace, relative_space
from .visibility import cast_escape_rays, cluster_directions

__all__ = ["plan", "plan_apart", "PlanningPool", "PlanMemo"]

log = logging.getLogger(__name__)

_AXES = np.vstack([np.eye(3), -np.eye(3)])
#: Up to this many parts in place, a round whose free parts no hand holds searches the whole
#: sphere for a direction one can (the pen's body, held once it leaves sideways; the plates
#: of a 48-part bolted assembly, lifted by the cup once the assembly is down to 24 parts);
#: above it, those parts leave without a grasp first: the search sweeps every part along
#: every direction round after round (the 53-part pump 54 s instead of 12 s).
_SPHERE_FOR_GRASPS = 24
#: Visibilities a process keeps (some 4 kB each) before it starts over.
_VISIBILITY_KEPT = 20000


@dataclass
class _Try:
    """The outcome of one removal try of one part in one mode."""

    space: RelativeSpace
    direction: np.ndarray | None = None
    distance: float = 0.0
    tried: list = field(default_factory=list)      # [(direction (3,), blockers tuple)]
    depends: frozenset = frozenset()
    visible: bool = False
    hold: object = None            # the cell's Hold of `direction` (grasps planned)
    ungrasped: tuple | None = None  # (direction, distance, Hold) free for the part but not the hand


def _own_directions(mesh, tolerances: Tolerances, count: int = 8) -> np.ndarray:
    """The part's main face normals (by area, ±) and their cross products: the directions a
    CAD part usually leaves along (its slot walls' edges, its end faces), relations or not."""
    normals = np.asarray(mesh.face_normals)
    area = np.asarray(mesh.area_faces).copy()
    cos_tol = np.cos(np.radians(tolerances.angle_deg))
    kept, weight = [], []
    # Greedy clustering by area: the biggest unassigned face seeds a group of (anti)parallel faces.
    while len(kept) < 4 * count and area.max(initial=0.0) > 0.0:
        seed = int(np.argmax(area))
        group = np.abs(normals @ normals[seed]) >= cos_tol
        kept.append(normals[seed])
        weight.append(float(area[group].sum()))
        area[group] = 0.0
    top = np.asarray(kept)[np.argsort(-np.asarray(weight))[:count]]
    i, j = np.triu_indices(len(top), 1)
    cross = np.cross(top[i], top[j])
    cross = cross[np.linalg.norm(cross, axis=1) > 1e-6]
    out = np.vstack([top, -top, cross, -cross])
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _check_relations(assembly: Assembly, relations: RelationalModel) -> None:
    known = set(assembly.names)
    unknown = sorted({p for r in relations for p in r.parts} - known)
    if unknown:
        raise UnknownPartError(
            f"the relations name parts the assembly {assembly.name!r} does not have: {', '.join(unknown[:5])}; "
            "extract the relations again for this assembly or fix the names in the relations file"
        )


def _components(names: list[str], pairs) -> list[list[str]]:
    """Connected subgraphs of the graph over `names` with edges `pairs` ((a, b) tuples; pairs
    naming a part outside `names` are ignored), each sorted, in first-name order."""
    graph = nx.Graph()
    graph.add_nodes_from(names)
    graph.add_edges_from((a, b) for a, b in pairs if a in graph and b in graph)
    return sorted((sorted(g) for g in nx.connected_components(graph)), key=lambda g: g[0])


def _supports(relations: list[Relation], up: np.ndarray | None) -> set[str]:
    """Parts another part rests on: a congruent contact whose normal into the other points up."""
    if up is None:
        return set()
    out = set()
    for r in relations:
        if r.type is RelationType.CONGRUENT:
            a, b = r.parts
            if r.direction_for(a) @ up > np.cos(np.radians(45.0)):
                out.add(b)
            elif r.direction_for(b) @ up > np.cos(np.radians(45.0)):
                out.add(a)
    return out


class PlanMemo:
    """What the plans of one assembly under one relational model, tolerances, lattice and
    seed share whatever their `up` (:func:`glare.run` plans twice with ``--up auto``): each
    part's ray samples, face directions and box volume, the relative spaces and connection
    costs per set of relations, and the deep overlaps at rest per set of interfering pairs
    (exact volumes: a second of the 300-part plan), and the visibility of each part along
    each direction set in each state this process cast it in (both plans start from the
    whole assembly, so their first rounds cast the same rays). Empty until the first plan
    fills it."""

    def __init__(self) -> None:
        self.key: tuple | None = None
        self.visibility: dict = {}
        self.samples: dict = {}
        self.volume: dict = {}
        self.own_directions: dict = {}
        self.costs: dict = {}
        self.spaces: dict = {}
        self.deep: dict = {}


class PlanningPool:
    """Worker processes forked once for the plans of one assembly in one collision world and
    grasp checker (:func:`glare.run` plans twice with ``--up auto`` and ranks the up axes in
    between): a part's tries always go to the same worker, which keeps the caches of its world
    and grasp checker for that part from round to round and from plan to plan, as one process
    would.

    Parameters
    ----------
    assembly : Assembly
    world : CollisionWorld
    holder : glare.cell.grasps.Holder or None
    workers : int
        At least 2.
    """

    def __init__(self, assembly: Assembly, world: CollisionWorld, holder, workers: int) -> None:
        from ..parallel import WorkerPool

        self.assembly, self.world, self.holder = assembly, world, holder
        self._planner: _Planner | None = None
        self._trials = None
        # A worker's visibility memo, kept from plan to plan as the parent's PlanMemo keeps its
        # own, and for the set-up (samples, lattice) of its PlanMemo's key only.
        self._visibility: tuple = (None, {})
        self.workers = int(workers)
        self._pool = WorkerPool(self, self.workers, stage="planning")

    def map(self, method: str, tasks, keys=None) -> list:
        return self._pool.map(method, tasks, keys)

    def adopt(self, planner: _Planner) -> None:
        """Make `planner` the plan the next tasks are part of, in every worker."""
        self._pool.broadcast("_adopt", planner.portable())

    def adopt_trials(self, plan: Plan, relations: RelationalModel, **options) -> None:
        """Make `plan` the one the next ``_trial`` tasks check under their up axes
        (:func:`glare.planning.orientation.rank_ups`), in every worker."""
        self._pool.broadcast("_adopt_trials", plan, relations, options)

    def gather_nudges(self) -> None:
        """Give the parent's world the nudge verdicts the workers found (the stability checks
        of ``_trial`` tasks): the parent checks the chosen up axis again, as one process would
        with the verdicts of its own trial at hand."""
        for found in self._pool.map("_nudges", [()] * self.workers, keys=range(self.workers)):
            self.world.learn_nudge_verdicts(found)

    def close(self) -> None:
        self._pool.close()

    def __enter__(self) -> PlanningPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- in a worker -------------------------------------------------------------------------
    def _adopt(self, state: dict) -> None:
        planner = _Planner.__new__(_Planner)
        if self._visibility[0] != state["memo_key"]:
            self._visibility = (state["memo_key"], {})
        planner.__dict__.update(state, assembly=self.assembly, world=self.world, holder=self.holder, progress=None,
                                pool=None, _scenes=None, _own=None, _visibility=self._visibility[1])
        self._planner = planner

    def attempt(self, *args):
        return self._planner.remote_attempt(*args)

    def step(self, *args):
        return self._planner.remote_step(*args)

    def _adopt_trials(self, plan, relations, options) -> None:
        from .orientation import _Trials

        self._trials = _Trials(plan, self.assembly, relations, options["fixture"], options["tolerances"],
                               options["interference"], self.world)

    def _trial(self, label, up, most_holds=None):
        return self._trials.trial(label, up, most_holds)

    def _nudges(self) -> dict:
        return self.world.new_nudge_verdicts()


class _Planner:
    def __init__(self, assembly, relations, *, tolerances, interference, n_directions, n_samples, seed, up,
                 max_candidates, progress, fallback=True, groups=False, world=None, cell=None, holder=None,
                 workers=1, pool=None, memo=None, fixture_top=None):
        self.workers = workers
        #: (lo (2,), hi (2,), z) of the cell's fixture top, or None without a cell
        self.fixture_top = fixture_top
        self.pool = pool
        self.fallback = fallback
        self.groups = groups
        self.notes: list[str] = []
        self.assembly = assembly
        self.relations = relations
        self.tolerances = tolerances
        self.n_directions = n_directions
        self.up = up
        self.max_candidates = max_candidates
        self.progress = progress
        self.times = {"raycast_s": 0.0, "directions_s": 0.0, "collision_s": 0.0, "symbolic_s": 0.0}
        self.world = world or CollisionWorld(assembly, tolerances=tolerances, interference=interference, seed=seed)
        self.times["collision_s"] += self.world.build_s
        key = (id(assembly), id(relations), tolerances, n_directions, n_samples, seed)
        if memo is not None and memo.key is not None and memo.key != key:
            raise InputError("the plan memo was made for another assembly, relations, tolerances, lattice or seed; "
                             "make one PlanMemo per plan set-up")
        memo = PlanMemo() if memo is None else memo
        if memo.key is None:
            rng = np.random.default_rng(seed)
            memo.key = key
            memo.samples = {p.name: surface_samples(p.mesh, n_samples, int(rng.integers(2**31)))
                            for p in assembly.parts}
            memo.volume = {p.name: float(np.prod(p.bounds[1] - p.bounds[0])) for p in assembly.parts}
            memo.own_directions = {p.name: _own_directions(p.mesh, tolerances) for p in assembly.parts}
        self.samples, self.volume, self.own_directions = memo.samples, memo.volume, memo.own_directions
        self.memo_key = key
        self.costs: dict[tuple[str, frozenset], int] = memo.costs
        self.spaces: dict[tuple[str, tuple], RelativeSpace] = memo.spaces
        self.deep: dict[frozenset, list] = memo.deep
        # Not sent to the workers: each keeps its own (PlanningPool._adopt).
        self._visibility: dict[tuple, object] = memo.visibility
        self.cache: dict[tuple[str, str], _Try] = {}
        self.cos_angle = np.cos(np.radians(tolerances.angle_deg))
        self.holder = holder
        if holder is None and cell is not None:
            from ..cell.grasps import Holder

            self.holder = Holder(assembly, cell, self.world, up=up)
        self.times["grasps_s"] = 0.0
        self._scenes: tuple[frozenset, RayScene] | None = None
        self._rels: tuple[frozenset, list[Relation]] | None = None
        self._own: tuple[list[Relation], dict[str, list[Relation]]] | None = None

    def scene(self, state: set[str]) -> RayScene:
        """The ray scene of the parts in `state` (the last one is kept: a round asks for the
        same state many times, and a worker builds its own only when the state changed)."""
        key = frozenset(state)
        if self._scenes is None or self._scenes[0] != key:
            t0 = time.perf_counter()
            self._scenes = key, RayScene(self.assembly, state)
            self.times["raycast_s"] += time.perf_counter() - t0
        return self._scenes[1]

    def in_place(self, state: set[str]) -> list[Relation]:
        """The relations between parts of `state`, in the model's order."""
        key = frozenset(state)
        if self._rels is None or self._rels[0] != key:
            self._rels = key, [r for r in self.relations if r.parts[0] in state and r.parts[1] in state]
        return self._rels[1]

    def own(self, part: str, rels: list[Relation]) -> list[Relation]:
        """The relations of `rels` that `part` is in, in their order: grouped once per list
        (a round asks for every part's; the last list's groups are kept)."""
        if self._own is None or self._own[0] is not rels:
            groups: dict[str, list[Relation]] = {}
            for r in rels:
                for name in dict.fromkeys(r.parts):
                    groups.setdefault(name, []).append(r)
            self._own = rels, groups
        return self._own[1].get(part, [])

    # -- one round's tries, in parallel -----------------------------------------------------
    def attempts(self, tier, mode: str, state: set[str], rels: list[Relation], pool) -> list[_Try]:
        """``[attempt(part, mode, ...) for _, part in tier]``; with a `pool`, the tries the cache
        does not answer run in its workers. Every try reads only the round's state (and the
        part's relations-mode try, which an earlier tier or round made), so the outcomes are
        those of the serial loop, in its order."""
        parts = [part for _, part in tier]
        todo = [p for p in parts if not self._cached(p, mode, state)]
        done: dict[str, _Try] = {}
        if pool is not None and len(todo) > 1:
            removed = tuple(n for n in self.assembly.names if n not in state)
            tasks = [(p, mode, removed, self.cache.get((p, "relations")) if mode == "sphere" else None) for p in todo]
            keys = [self.world.index[p] for p in todo]
            for part, (outcome, times) in zip(todo, pool.map("attempt", tasks, keys=keys)):
                self.cache[(part, mode)] = done[part] = outcome
                for key, value in times.items():
                    self.times[key] += value
        return [done[p] if p in done else self.attempt(p, mode, state, rels) for p in parts]

    def remote_attempt(self, part: str, mode: str, removed: tuple, prior: _Try | None):
        """A worker's :meth:`attempt` of `part` in the state without `removed`, given the
        parent's relations-mode try `prior` of the part (sphere mode): ``(outcome, the seconds
        it added to each timing)``. The worker's own cache may be older than the parent's, so
        the try starts from the parent's."""
        state = set(self.assembly.names) - set(removed)
        self.cache.pop((part, mode), None)
        if mode == "sphere":
            self.cache.pop((part, "relations"), None)
            if prior is not None:
                self.cache[(part, "relations")] = prior
        before = dict(self.times)
        outcome = self.attempt(part, mode, state, self.in_place(state))
        return outcome, {key: value - before[key] for key, value in self.times.items()}

    def remote_step(self, job: tuple, gone: tuple) -> tuple[Step, dict]:
        """A worker's :meth:`step` of ``job = (index, part, level, subgraph, outcome, tried)``
        after the parts `gone`: ``(step, the seconds it added to each timing)``."""
        index, part, level, sg, outcome, tried = job
        state = set(self.assembly.names) - set(gone)
        before = dict(self.times)
        made = self.step(index, part, level, sg, outcome, self.in_place(state), tried, list(gone))
        return made, {key: value - before[key] for key, value in self.times.items()}

    def _cached(self, part: str, mode: str, state: set[str]) -> bool:
        cached = self.cache.get((part, mode))
        return cached is not None and cached.direction is None and cached.depends <= state

    # -- one try (algorithm 3) ------------------------------------------------------------
    def attempt(self, part: str, mode: str, state: set[str], rels: list[Relation]) -> _Try:
        if self._cached(part, mode, state):
            return self.cache[(part, mode)]
        t0 = time.perf_counter()
        own = self.own(part, rels)
        space = self._space(part, own)
        search = space if mode == "relations" else self._space(part, [])
        self.times["directions_s"] += time.perf_counter() - t0
        partners = frozenset(r.other(part) for r in own)
        result = _Try(space, depends=partners)
        if len(search.directions) == 0 or space.locked:
            self.cache[(part, mode)] = result
            return result
        t0 = time.perf_counter()
        vis = self._visible(part, search.directions, state)
        self.times["raycast_s"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        # The whole-sphere fallback runs only when a round is stuck, so it may try more.
        budget = self.max_candidates * (3 if mode == "sphere" else 1)
        candidates = cluster_directions(vis, search.special, up=self.up, max_clusters=budget)
        if mode == "sphere":
            # Directions the relations mode already found blocked need no second sweep.
            done = self.cache.get((part, "relations"))
            if done is not None and done.tried and len(candidates):
                old = np.array([d for d, _ in done.tried])
                candidates = candidates[np.max(candidates @ old.T, axis=1) < self.cos_angle]
            # The six axis directions are always swept exactly, whatever was tried near them
            # (an axis fitted to a mesh is off by some 1e-5 rad) and whatever the rays say, so
            # the planner never fails where a plain six-direction sweep takes the part out.
            tried = [d for d, _ in done.tried] if done is not None else []
            axes = [a for a in _AXES if not any(np.allclose(a, t, atol=1e-12) for t in tried)
                    and not any(np.allclose(a, c, atol=1e-12) for c in candidates)]
            candidates = np.vstack([candidates.reshape(-1, 3), *axes]) if axes else candidates
        self.times["directions_s"] += time.perf_counter() - t0
        result.visible = vis.visible
        depends = set(partners) | set(vis.occluders)
        t0 = time.perf_counter()
        held_s = 0.0
        for d in candidates:
            sweep = self.world.sweep(part, d, state, stop_at_first=True)
            if sweep.free and self._into_fixture(part, d, sweep.distance):
                # In a cell the assembly stands on its fixture: a removal that drives the part
                # into it waits, as one no hand holds does, for another direction once its
                # neighbours have gone, and is a round's last resort (with no grasp).
                if result.ungrasped is None:
                    from ..cell.grasps import Hold

                    result.ungrasped = (d, sweep.distance, Hold(None, "no grasp: its removal drives it into the "
                                                                      "cell's fixture"))
                result.tried.append((d, ()))
                continue
            if sweep.free and self.holder is not None:
                # Free for the part; the hand must be clear too. A direction no hand can hold
                # is blocked by what the hand hit, so the part waits until that is gone.
                t1 = time.perf_counter()
                hold = self.holder.hold((part,), d, state, twist=self._screw(part, d, rels) is not None)
                held_s += time.perf_counter() - t1
                if hold.grasp is None:
                    if result.ungrasped is None:
                        result.ungrasped = (d, sweep.distance, hold)
                    result.tried.append((d, hold.blockers))
                    depends.update(hold.blockers)
                    if not hold.directional:
                        break  # no hand holds the part in this state along any direction
                    continue
                result.hold = hold
            if sweep.free:
                result.direction, result.distance = d, sweep.distance
                break
            result.tried.append((d, sweep.blockers))
            depends.update(sweep.blockers)
        self.times["collision_s"] += time.perf_counter() - t0 - held_s
        self.times["grasps_s"] += held_s
        result.depends = frozenset(depends)
        self.cache[(part, mode)] = result
        return result

    def _visible(self, part: str, directions: np.ndarray, state: set[str]):
        """:func:`.visibility.cast_escape_rays` of `part` along `directions` (k, 3) in `state`,
        kept per part, directions and state: the rays meet the same scene whichever plan asks."""
        scene = self.scene(state)
        key = (part, directions.tobytes(), self._scenes[0])
        found = self._visibility.get(key)
        if found is None:
            if len(self._visibility) > _VISIBILITY_KEPT:
                self._visibility.clear()
            points, normals = self.samples[part]
            found = self._visibility[key] = cast_escape_rays(scene, part, points, normals, directions,
                                                             offset=self.world.contact)
        return found

    def _into_fixture(self, part: str, d: np.ndarray, distance: float) -> bool:
        """Whether moving `part` by `distance` along `d` takes it below the cell's fixture top
        (by more than the contact tolerance) over the fixture."""
        if self.fixture_top is None or d[2] >= 0.0:
            return False
        lo_xy, hi_xy, top = self.fixture_top
        vertices = self.assembly.part(part).vertices + np.asarray(d, dtype=np.float64) * distance
        below = vertices[vertices[:, 2] < top - self.world.contact]
        if not len(below):
            return False
        return bool(np.all(below[:, :2].min(axis=0) < hi_xy) and np.all(below[:, :2].max(axis=0) > lo_xy))

    # -- the step ---------------------------------------------------------------------------
    def step(self, index, part, level, subgraph, outcome: _Try, rels: list[Relation], tried_before, gone) -> Step:
        d = outcome.direction
        space = outcome.space
        t0 = time.perf_counter()
        # The parts that must be gone first: the try found `d` free of every part in place at
        # the start of this round, so only those removed in earlier rounds can be among them.
        after = self.world.sweep(part, d, gone).blockers
        self.times["collision_s"] += time.perf_counter() - t0
        screw = self._screw(part, d, rels)
        primitives, tool = removal_primitives(self.assembly, part, space.sdof, d, outcome.distance, screw)
        grasp, reason = None, ""
        if outcome.hold is not None:
            # The hand too must find the parts removed earlier gone: what it would hit of them
            # comes first in any order.
            grasp = outcome.hold.grasp
            t0 = time.perf_counter()
            after = tuple(sorted(set(after) | set(self.holder.blocking(grasp, (part,), d, gone))))
            self.times["grasps_s"] += time.perf_counter() - t0
        elif outcome.ungrasped is not None:
            reason = outcome.ungrasped[2].reason
        blocked_by: dict[str, list[str]] = {}
        for tried, blockers in tried_before:
            blocked_by.setdefault(direction_label(tried), sorted(set(blockers)))
        return Step(
            index=index, part=part, level=level, sdof=space.sdof, direction=d, distance=outcome.distance,
            tool=tool, primitives=tuple(primitives), blocked_by=blocked_by, subgraph=subgraph,
            after=after, position=self.assembly.part(part).mesh.centroid, grasp=grasp, grasp_reason=reason,
        )

    def _space(self, part: str, own: list[Relation]) -> RelativeSpace:
        """W_r of `part` under its relations `own` (with its own face directions); it changes
        only when a partner leaves, so it is kept per set of relations, as the costs are."""
        key = (part, tuple(id(r) for r in own))
        if key not in self.spaces:
            self.spaces[key] = relative_space(part, own, n_directions=self.n_directions, tolerances=self.tolerances,
                                              extra=self.own_directions[part])
        return self.spaces[key]

    def _screw(self, part: str, d: np.ndarray, rels: list[Relation]) -> Relation | None:
        """The screwed relation `part` twists out of along `d`, or None."""
        return next((r for r in rels if part in r.parts and r.type is RelationType.SCREWED
                     and abs(r.direction_for(part) @ d) >= self.cos_angle), None)

    # -- algorithm 2 ------------------------------------------------------------------------
    def run(self) -> Plan:
        own = None
        pool = self.pool
        if pool is not None and (pool.assembly is not self.assembly or pool.world is not self.world
                                 or pool.holder is not self.holder):
            raise InputError("the planning pool was made for another assembly, collision world or grasp checker; "
                             "make one PlanningPool per assembly, world and holder")
        if pool is None and self.workers > 1:
            pool = own = PlanningPool(self.assembly, self.world, self.holder, self.workers)
        try:
            if pool is not None:
                pool.adopt(self)
            return self._run(pool)
        finally:
            if own is not None:
                own.close()

    def portable(self) -> dict:
        """What a worker needs of this planner beside what it has (the assembly, the world and
        the grasp checker it forked with)."""
        return {k: v for k, v in self.__dict__.items()
                if k not in ("assembly", "world", "holder", "progress", "pool", "_scenes", "_own", "_visibility")}

    def _run(self, pool) -> Plan:
        names = list(self.assembly.names)
        state = set(names)
        steps: list[Step] = []
        level = 0
        subgraph_ids: dict[frozenset, int] = {}
        total = len(names)
        while state:
            # Symbolic: the graph of the parts in place, its subgraphs, every part's sdof and
            # the order to try them in.
            symbolic_t0 = time.perf_counter()
            rels = self.in_place(state)
            queue = _components(sorted(state), [r.parts for r in rels])
            for comp in queue:
                subgraph_ids.setdefault(frozenset(comp), len(subgraph_ids))
            # Parts others rest on, and the biggest part of each subgraph (its base), wait while
            # anything else can leave.
            supports = _supports(rels, self.up)
            bases = {max(comp, key=lambda p: (self.volume[p], p)) for comp in self._touching(state) if len(comp) > 1}
            order = []
            for comp in queue:
                costs = {p: self._cost(p, self.own(p, rels)) for p in comp}
                order += [(subgraph_ids[frozenset(comp)], p) for p in sorted(comp, key=lambda p: (costs[p], p))]
            removed: list[tuple[str, int, _Try, list]] = []
            tiers = [("relations", [x for x in order if x[1] not in supports and x[1] not in bases]),
                     ("relations", [x for x in order if x[1] in supports and x[1] not in bases]),
                     ("relations", [x for x in order if x[1] in bases])]
            if self.fallback:
                tiers.append(("sphere", order))
            self.times["symbolic_s"] += time.perf_counter() - symbolic_t0
            for mode, tier in tiers:
                if mode == "sphere":
                    if self.holder is not None and len(state) > _SPHERE_FOR_GRASPS:
                        # Beyond a few parts, parts the relations let out but no hand holds
                        # leave before the whole sphere is searched for a grasp: that search
                        # sweeps every part in place along every direction, round after round.
                        removed = self._ungrasped([t for t in tiers if t[0] == "relations"], state)
                        if removed:
                            break
                    log.debug("level %d: the relations let no part out; trying every direction", level)
                for (sg, part), outcome in zip(tier, self.attempts(tier, mode, state, rels, pool)):
                    before = list(self.cache[(part, "relations")].tried) if mode == "sphere" else []
                    if outcome.direction is not None:
                        removed.append((part, sg, outcome, before + outcome.tried))
                if removed:
                    break
            if not removed and self.holder is not None:
                removed = self._ungrasped(tiers, state)
            if not removed:
                unit = self._group_step(len(steps), level, state, names, rels) if self.groups else None
                if unit is None:
                    break
                steps.append(unit)
                for part in unit.parts:
                    state.discard(part)
                    for mode in ("relations", "sphere"):
                        self.cache.pop((part, mode), None)
                if self.progress is not None:
                    self.progress(len(names) - len(state), total, " + ".join(unit.parts))
                level += 1
                continue
            gone = [n for n in names if n not in state]
            jobs = [(len(steps) + k, part, level, sg, outcome, tried) for k, (part, sg, outcome, tried)
                    in enumerate(removed)]
            if pool is not None and len(jobs) > 1:
                # Each step checks its part against the parts removed before this round only.
                made = pool.map("step", [(job, tuple(gone)) for job in jobs],
                                keys=[self.world.index[job[1]] for job in jobs])
                for step, times in made:
                    for key, value in times.items():
                        self.times[key] += value
                made = [step for step, _ in made]
            else:
                made = [self.step(*job[:5], rels, job[5], gone) for job in jobs]
            for step in made:
                steps.append(step)
                if self.progress is not None:
                    self.progress(len(steps), total, step.part)
            for part, *_ in removed:
                state.discard(part)
                for mode in ("relations", "sphere"):
                    self.cache.pop((part, mode), None)
            level += 1
        unremoved = [self._unremoved(p, state) for p in sorted(state)]
        t0 = time.perf_counter()
        interfering = frozenset(self.world.interfering)
        if interfering not in self.deep:
            self.deep[interfering] = deep_overlaps(self.assembly, pairs=[tuple(p) for p in self.world.interfering])
        deep = self.deep[interfering]
        self.times["collision_s"] += time.perf_counter() - t0
        warnings = list(self.assembly.warnings) + self.notes + [o.message(self.assembly.units) for o in deep]
        measured = {o.parts for o in deep}
        warnings += [f"{a} and {b} overlap at rest deeper than any thread or press fit; judged on exact volumes"
                     for a, b in sorted(tuple(sorted(p)) for p in self.world.deep) if (a, b) not in measured]
        return Plan(
            assembly_name=self.assembly.name, source=self.assembly.source, parts=tuple(names),
            success=not state, steps=tuple(steps), unremoved=tuple(unremoved), units=self.assembly.units,
            interfering=tuple(sorted(tuple(sorted(p)) for p in self.world.interfering)),
            deep_overlaps=tuple(deep), warnings=tuple(warnings),
        )

    # -- group moves ------------------------------------------------------------------------
    def _group_step(self, index: int, level: int, state: set[str], names: list[str], rels) -> Step | None:
        """A rigid move of parts that block each other or are fastened together (see
        :mod:`.groups`), or None.

        The parts the tries found blocking each other come first, smallest group first; then
        the modules the relations fasten, largest first; the whole remainder last (it leaves
        as one unit: nothing else is in its way). A group that leaves part of the assembly
        behind is then planned on its own as the step's subplan; one that never comes apart
        is named in the plan's warnings.
        """
        t0 = time.perf_counter()
        blocked: dict[str, set[str]] = {}
        for (part, _), outcome in self.cache.items():
            if part in state:
                blocked.setdefault(part, set()).update(b for _, found in outcome.tried for b in found)
        everything = tuple(sorted(state))
        why = {g: "they block each other" for g in blocking_groups(blocked, state)}
        for g in fastened_modules(rels, self.world.interfering, state, self.tolerances):
            why.setdefault(g, "they are fastened to each other (a thread, a fit without clearance or an overlap "
                              "at rest)")
        why.pop(everything, None)
        why[everything] = "they are all that is left, so nothing is in their way"
        found = None
        for group in why:
            if group == everything:
                found = group, (np.array([0.0, 0.0, 1.0]) if self.up is None else self.up), 0.0
                break
            leaves = free_group_direction(self.world, group, state, group_directions(self.up))
            if leaves is not None:
                found = (group, *leaves)
                break
        self.times["collision_s"] += time.perf_counter() - t0
        if found is None:
            return None
        group, d, distance = found
        subplan = None
        if group != everything:
            subplan = plan_apart(self.assembly, self.relations, group, tolerances=self.tolerances,
                                 interference=self.world.interference, n_directions=self.n_directions, up=self.up,
                                 max_candidates=self.max_candidates, fallback=self.fallback, workers=1)
        reason = f"no single part could leave and {why[group]}"
        if subplan is None:
            self.notes.append(f"inseparable by translation: {', '.join(group)} leave as one unit ({reason})")
        else:
            self.notes.append(f"{', '.join(group)} leave as one unit ({reason}); the step's subplan takes them apart")
        gone = [n for n in names if n not in state]
        return group_step(self.assembly, self.world, group, d, distance, index=index, level=level, relations=rels,
                          gone=gone, tolerances=self.tolerances, subplan=subplan)

    def _ungrasped(self, tiers, state: set[str]) -> list:
        """When no part of a round can be held: the parts of the first tier that are free but
        for the hand, removed with no grasp (the plan stays complete, not executable)."""
        for mode, tier in tiers:
            found = []
            for sg, part in tier:
                outcome = self.cache.get((part, mode))
                if outcome is not None and outcome.ungrasped is not None and outcome.depends <= state:
                    d, distance, _ = outcome.ungrasped
                    tried = [t for t in outcome.tried if not np.array_equal(t[0], d)]
                    before = list(self.cache[(part, "relations")].tried) if mode == "sphere" else []
                    found.append((part, sg, replace(outcome, direction=d, distance=distance), before + tried))
            if found:
                return found
        return []

    def _cost(self, part: str, own: list[Relation]) -> int:
        """Connection cost of `part`'s sdof under the relations `own` it still has; it changes
        only when a partner leaves, so it is kept per set of relations."""
        key = (part, frozenset(id(r) for r in own))
        if key not in self.costs:
            self.costs[key] = relative_space(part, own, n_directions=6, tolerances=self.tolerances).sdof.cost
        return self.costs[key]

    def _touching(self, state: set[str]) -> list[list[str]]:
        """Groups of parts in place whose bounding boxes touch (within the contact tolerance):
        the base of each group is found from geometry, so it also waits without relations."""
        names = sorted(state)
        box = np.array([self.assembly.part(n).bounds for n in names])
        gap = self.world.contact
        touch = (np.all(box[:, None, 0] <= box[None, :, 1] + gap, axis=2)
                 & np.all(box[None, :, 0] <= box[:, None, 1] + gap, axis=2))
        return _components(names, [(names[i], names[j]) for i, j in zip(*np.nonzero(np.triu(touch, 1)))])

    def _unremoved(self, part: str, state: set[str]) -> Unremoved:
        tries = [self.cache[k] for k in ((part, "relations"), (part, "sphere")) if k in self.cache]
        space = tries[0].space if tries else relative_space(part, self.relations.of_part(part), tolerances=self.tolerances)
        blocked_by: dict[str, list[str]] = {}
        tried = []
        for t in tries:
            for d, blockers in t.tried:
                blocked_by.setdefault(direction_label(d), sorted(set(blockers)))
                tried.append(tuple(d))
        if tried:
            reason = "blocked"
        elif any(len(t.space.directions) for t in tries) and not any(t.visible for t in tries):
            reason = "not visible: every ray from the part enters another part"
        else:
            reason = "no direction to try"
        return Unremoved(part=part, reason=reason, sdof=space.sdof, blocked_by=blocked_by, tried=tuple(tried))


def plan(
    assembly: Assembly,
    relations: RelationalModel | None = None,
    *,
    tolerances: Tolerances = TOLERANCES,
    interference: float = 0.0,
    n_directions: int = 200,
    n_samples: int = 160,
    seed: int = 0,
    up=(0.0, 0.0, 1.0),
    max_candidates: int = 8,
    fallback: bool = True,
    groups: bool = False,
    world: CollisionWorld | None = None,
    cell=None,
    holder=None,
    workers: int | None = None,
    pool: PlanningPool | None = None,
    memo: PlanMemo | None = None,
    fixture_top: tuple | None = None,
    progress=None,
) -> Plan:
    """Plan the disassembly of `assembly` by translations (paper algorithms 1–3).

    Parameters
    ----------
    assembly : Assembly
    relations : RelationalModel or None
        Relations between the parts. None extracts them geometrically
        (:func:`glare.relations.extract_relations`). They are hints: every removal is
        collision-checked, and parts the relations hold are retried along the whole sphere.
    tolerances : Tolerances
        ``contact`` (touching is not colliding), ``angle_deg``, ``halfspace_eps``.
    interference : float
        Overlap depth (assembly units) ignored by the collision test: modelled threads and
        small CAD overlaps. Pairs that already interpenetrate are handled without it (only
        new penetration counts) and reported in ``Plan.interfering``.
    n_directions : int
        Fibonacci lattice size of a full-dimensional relative space.
    n_samples : int
        Surface samples per part for the visibility rays.
    seed : int
        Seeds every sample: the same input and seed give the same plan.
    up : (3,) float or None
        Preferred lifting direction: parts resting on others leave first, and ties between
        directions go to the one closer to `up`. None plans without that preference.
    max_candidates : int
        Candidate directions (clusters) collision-checked per part and try (three times as
        many in the whole-sphere fallback).
    fallback : bool
        When a round removes nothing along the directions the relations allow, retry every
        part along the whole sphere (default). False is the paper's strict mode: the
        relations alone decide where a part may go, so a wrong relation makes planning fail
        and a person re-annotates (the annotator's failure loop).
    groups : bool
        When no single part can leave, move a group of parts that block each other as one
        rigid unit (:mod:`.groups`), with its own subplan where it comes apart on its own;
        the plan's warnings name the groups that never do. Off by default: a plan without
        it fails where translations of single parts do not separate the assembly.
    world : CollisionWorld or None
        The collision world of `assembly` at these `tolerances`, `interference` and `seed`,
        when a caller shares it with later stages (:func:`glare.run` hands it to the
        stability check); None builds one. Its build time counts in ``timings.collision_s``.
    cell : glare.cell.tools.Cell or None
        Plan grasps with this cell's hands (:mod:`glare.cell.grasps`): a direction is free
        only when some grasp's hand is clear of the parts in place too, so a part waits
        until its neighbours leave the fingers room; a part no hand can hold in any order
        leaves last, with ``grasp=None`` and its ``grasp_reason``. None plans without
        grasps (``Step.grasp`` None, ``Plan.executable`` None).
    holder : glare.cell.grasps.Holder or None
        The grasp checker of `assembly` over `world` in a cell, when a caller shares it with
        later stages (:func:`glare.run` does); it takes the place of `cell`.
    workers : int or None
        Processes that try the parts of one round (:mod:`glare.parallel`): None for
        ``GLARE_WORKERS`` or every core (serial below 30 parts), 1 for serial. The plan is
        the same for any number.
    pool : PlanningPool or None
        Workers a caller keeps for several plans of `assembly` in `world` with `holder`
        (:func:`glare.run` does); it takes the place of `workers`.
    memo : PlanMemo or None
        What an earlier plan of `assembly` with these `relations`, `tolerances`,
        `n_directions`, `n_samples` and `seed` found that does not depend on `up`
        (:func:`glare.run` plans twice with ``--up auto``); filled by the first plan.
    fixture_top : (lo (2,), hi (2,), z) or None
        With a robot cell (``glare plan --cell``): the xy box and height of the top of the
        fixture the assembly stands on, assembly frame (+z up). A direction that takes a
        part below it over the box is not taken while another part or direction can go
        first; where none can, the part leaves that way with no grasp (the cell's task
        says why). None: no fixture, as without a cell.
    progress : callable or None
        Called as ``progress(removed, total, part)`` after each removal.

    Returns
    -------
    Plan
        ``success`` is False when some part could not be removed; see ``unremoved``.

    Raises
    ------
    InputError
        For bad parameters, or relations naming parts the assembly lacks.
    """
    if not np.isfinite(interference) or interference < 0:
        raise InputError(f"interference must be a finite length >= 0, got {interference}")
    if int(n_directions) < 6:
        raise InputError(f"n_directions must be at least 6, got {n_directions}")
    if int(n_samples) < 1:
        raise InputError(f"n_samples must be at least 1, got {n_samples}")
    if up is not None:
        up = np.asarray(up, dtype=np.float64).reshape(-1)
        if up.shape != (3,) or not np.isfinite(up).all() or np.linalg.norm(up) < 1e-12:
            raise InputError(f"up must be a non-zero 3-vector or None, got {up!r}")
        up = up / np.linalg.norm(up)
    t_start = time.perf_counter()
    relations_s = 0.0
    if relations is None:
        from ..relations import extract_relations  # on use: a plan given its relations never loads it

        t0 = time.perf_counter()
        relations = extract_relations(assembly, tolerances=tolerances)
        relations_s = time.perf_counter() - t0
    _check_relations(assembly, relations)
    planner = _Planner(assembly, relations, tolerances=tolerances, interference=interference,
                       n_directions=int(n_directions), n_samples=int(n_samples), seed=seed, up=up,
                       max_candidates=int(max_candidates), progress=progress, fallback=bool(fallback),
                       groups=bool(groups), world=world, cell=cell, holder=holder,
                       workers=resolve_workers(workers, len(assembly)), pool=pool, memo=memo,
                       fixture_top=fixture_top)
    result = planner.run()
    if planner.holder is not None:
        from ..cell.grasps import plan_grasps

        t0 = time.perf_counter()
        result = plan_grasps(result, planner.holder)
        planner.times["grasps_s"] += time.perf_counter() - t0
    total = time.perf_counter() - t_start
    t = planner.times
    timings = Timings(total_s=total, raycast_s=t["raycast_s"], directions_s=t["directions_s"],
                      collision_s=t["collision_s"], symbolic_s=t["symbolic_s"], relations_s=relations_s,
                      grasps_s=t["grasps_s"])
    return replace(result, timings=timings, seed=int(seed))


def plan_apart(assembly: Assembly, relations: RelationalModel, group, **options) -> Plan | None:
    """How `group` comes apart on its own, once out of `assembly`: its plan with group moves
    (`options` as :func:`plan`'s), or None when it does not (it stays one unit)."""
    group = list(group)
    inner = plan(assembly.subset(group),
                 RelationalModel(tuple(r for r in relations if set(r.parts) <= set(group)), threaded=relations.threaded),
                 groups=True, **options)
    if inner.success and not (len(inner.steps) == 1 and inner.steps[0].is_group):
        return inner
    return None
