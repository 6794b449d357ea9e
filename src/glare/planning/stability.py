"""Gravity stability of an assembly order: is every part held in every state?

An assembly order is a sequence of states, each the parts placed so far (the reversed
disassembly; parts the plan never removed are there from the start). In every state each
placed part, or each group placed as one unit, must be **held**, by the first of:

``fixture``
    The part the cell clamps: the one named, or else the heaviest part the assembly may
    start with that rests on nothing (:func:`default_fixture`).
``fastened``
    A screwed relation with a part already placed, or a press fit: the pair overlaps at
    rest (``Plan.interfering``: an inserted pin, a modelled thread).
``supported``
    Its centre of mass, projected along `up`, lies inside the convex hull of its contacts
    with placed parts on its faces that face down, by at least
    ``Tolerances.support_margin`` of its size. A face counts as facing down within
    ``Tolerances.support_angle_deg`` of ``-up``: friction (μ ≈ 0.6) holds a part on a
    slope up to about 31°, not on a steeper one.
``captured``
    No free direction is left under gravity: moved by ``Tolerances.fit_clearance`` straight
    down or along any of eight directions 45° below the horizon it meets a placed part, and
    so it does both ways along some horizontal direction (a pin in a horizontal bore, a
    slider between two walls), so it can neither fall nor tip.

A part none of these hold is ``unheld``: the step that places it is marked ``hold`` (a
second gripper or a fixture holds it), and it stays marked, step after step, until what
holds it arrives. A part held by hand holds others meanwhile.

Every test is monotone in the parts placed: another part can only add a contact, a
blocker or a fastening. So the parts that held a part when it was placed
(``Step.held_by``) keep it held in any order that places them first, and the optimiser
takes exactly those as precedences (:mod:`glare.optimization.precedence`).

Not modelled: loads (a part set on the far end of a supported plank may tip it; the
plank's test is its own weight), friction on steep faces, and how a group's subplan comes
apart once out (on a bench, not in the cell).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
import trimesh

from ..errors import InputError, UnknownPartError
from ..geometry.rays import first_entries, mesh_scene
from ..geometry.sampling import chord_error
from ..model.assembly import Assembly
from ..model.plan import Plan
from ..model.relation import RelationalModel, RelationType
from ..tolerances import TOLERANCES, Tolerances

__all__ = ["HOW", "MAX_GEOMETRIC", "Support", "StabilityChecker", "default_fixture", "check_order", "stable_order",
           "part_masses"]

#: How a part can be held, strongest first; ``unheld`` needs a hold.
HOW = ("fixture", "fastened", "supported", "captured", "unheld")

#: Plans without ``after`` records are reordered by sweeping each step against the parts
#: placed before it, a few sweeps per state; beyond this many steps they keep their order.
MAX_GEOMETRIC = 80


@dataclass(frozen=True, slots=True)
class Support:
    """How a part (or a group placed as one unit) is held in one state.

    Attributes
    ----------
    parts : tuple of str
        The part, or the group, judged as one rigid body.
    how : str
        One of :data:`HOW`.
    by : tuple of str
        Parts already placed that hold it (fastening partners, support contacts or the
        parts its gravity sweeps hit); empty for the fixture and when unheld.
    """

    parts: tuple[str, ...]
    how: str
    by: tuple[str, ...] = ()

    @property
    def held(self) -> bool:
        return self.how != "unheld"


def part_masses(assembly: Assembly) -> dict[str, tuple[float, np.ndarray]]:
    """``{part: (volume (units³), centre of mass (3,))}``; the convex hull's for a mesh that
    is not closed. Uniform density: the weight is the volume."""
    out = {}
    for part in assembly:
        mesh = part.mesh
        solid = mesh if mesh.is_volume else mesh.convex_hull
        out[part.name] = (float(abs(solid.volume)), np.asarray(solid.center_mass, dtype=np.float64))
    return out


class _Contacts(Mapping):
    """``{part: [(other, points (k, 3))]}``, each part's found on first use: a check that
    asks about a few parts (an up axis given up early) finds only theirs."""

    def __init__(self, find, names) -> None:
        self._find, self._index, self._found = find, {n: i for i, n in enumerate(names)}, {}

    def __getitem__(self, name: str) -> list[tuple[str, np.ndarray]]:
        if name not in self._found:
            self._found[name] = self._find(self._index[name])
        return self._found[name]

    def __iter__(self):
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)


def _frame(up: np.ndarray) -> np.ndarray:
    """(2, 3) orthonormal horizontal axes for `up` (unit)."""
    seed = np.eye(3)[int(np.argmin(np.abs(up)))]
    e1 = np.cross(up, seed)
    e1 /= np.linalg.norm(e1)
    return np.vstack([e1, np.cross(up, e1)])


class StabilityChecker:
    """The stability rule on one assembly, with each part's contacts found once.

    Parameters
    ----------
    assembly : Assembly
    relations : RelationalModel
        Screwed relations fasten; the others are not needed (contacts come from geometry).
    up : (3,) float
        Against gravity, world frame; normalised here.
    interfering : iterable of (str, str)
        Pairs that overlap at rest: press fits, modelled threads (``Plan.interfering``).
    tolerances : Tolerances
        ``support_angle_deg``, ``support_margin`` and ``contact``.
    interference : float
        Overlap depth the gravity sweeps ignore (as the planner's).
    world : CollisionWorld or None
        The planner's collision world of `assembly`, when it can be shared; else one is built
        on the first `captured` test.
    masses : dict or None
        :func:`part_masses` of `assembly`, when a caller checks it under several up axes.
    scenes : dict or None
        Part index -> (embree scene of that part alone, its face normals (f, 3)), shared by
        the checkers of one assembly under several up axes (a scene does not depend on up);
        filled on use. None: this checker's own.
    samples : int
        Area samples per part on its faces that face down, beside their corners and
        centroids: the support polygon is the hull of those that touch, so it falls short of
        the true contact by about the samples' spacing (a safe error: a part on the edge of
        balance is called unheld).
    """

    def __init__(self, assembly: Assembly, relations: RelationalModel, *, up, interfering=(),
                 tolerances: Tolerances = TOLERANCES, interference: float = 0.0, samples: int = 512,
                 world=None, masses: dict[str, tuple[float, np.ndarray]] | None = None,
                 scenes: dict[int, tuple] | None = None) -> None:
        self.samples = int(samples)
        up = np.asarray(up, dtype=np.float64).reshape(-1)
        if up.shape != (3,) or not np.isfinite(up).all() or np.linalg.norm(up) < 1e-12:
            raise InputError(f"up must be a non-zero 3-vector, got {up!r}")
        self.assembly = assembly
        self.up = up / np.linalg.norm(up)
        self.tolerances = tolerances
        self.interference = interference
        self.horizontal = _frame(self.up)
        self.fasteners: dict[str, set[str]] = {n: set() for n in assembly.names}
        for r in relations:
            if r.type is RelationType.SCREWED:
                a, b = r.parts
                self.fasteners[a].add(b)
                self.fasteners[b].add(a)
        for a, b in interfering:
            if a in self.fasteners and b in self.fasteners:
                self.fasteners[a].add(b)
                self.fasteners[b].add(a)
        self.mass = part_masses(assembly) if masses is None else masses
        self._scenes: dict[int, tuple] = {} if scenes is None else scenes
        self.contacts = self._contacts()
        self._world = world
        self._support_cache: dict = {}
        self._blocker_cache: dict = {}
        self._relevant_cache: dict = {}

    # -- geometry, once per part ------------------------------------------------------------
    def _contacts(self) -> _Contacts:
        """For each part, ``[(other, points (k, 3))]``: points of its downward faces resting on
        `other`, found on first use (:meth:`_contacts_of`)."""
        assembly = self.assembly
        self._chord = {p.name: chord_error(p.mesh) for p in assembly}
        self._widest = max(self._chord.values(), default=0.0)
        names = assembly.names
        self._boxes = np.array([assembly.part(n).bounds for n in names]).reshape(len(names), 2, 3)
        return _Contacts(self._contacts_of, names)

    def _contacts_of(self, i: int) -> list[tuple[str, np.ndarray]]:
        """``[(other, points (k, 3))]`` of part `i`: points of its faces facing down that rest on `other`.

        From points of each face facing down (its centroid, its corners drawn a little
        towards it, so that a corner on the edge of a seat still lands on it, and area
        samples), a ray starts a little inside the part and runs down past the face by as
        much: a part it enters there is what the point rests on. The reach covers both
        parts' chord error, so tessellated curved seats count. The rays run against each
        part whose box comes that near in a scene of that part alone (built once per part),
        never against the part's own faces, which may coincide with its seat's. Each part's
        points are its own (sampled with its index as the seed), so the order parts are
        asked in does not matter.
        """
        assembly, up, names, boxes = self.assembly, self.up, self.assembly.names, self._boxes
        cos_down = np.cos(np.radians(self.tolerances.support_angle_deg))
        part = assembly.part(names[i])
        mesh = part.mesh
        out: list[tuple[str, np.ndarray]] = []
        down = np.asarray(mesh.face_normals) @ -up >= cos_down
        reach = 10.0 * self.tolerances.contact + self._chord[part.name] + self._widest
        near = np.all(boxes[:, 0] <= boxes[i, 1] + reach, axis=1) & np.all(boxes[:, 1] >= boxes[i, 0] - reach, axis=1)
        near[i] = False
        if not down.any() or not near.any():
            return out
        corners = np.asarray(mesh.triangles)[down]  # (k, 3, 3)
        centres = corners.mean(axis=1)
        # Area samples too: the contact is where the part's face meets its seat's, and a
        # big face has its corners off the seat (a box on a narrower post).
        spread, _ = trimesh.sample.sample_surface(mesh.submesh([np.flatnonzero(down)], append=True),
                                                  self.samples, seed=i)
        points = np.vstack([centres, (corners + 1e-4 * (centres[:, None] - corners)).reshape(-1, 3), spread])
        starts = points + reach * up
        step = 1e-6 * (part.diagonal + 1.0)
        for j in np.flatnonzero(near):
            inside = np.all((points >= boxes[j, 0] - reach) & (points <= boxes[j, 1] + reach), axis=1)
            if not inside.any():
                continue
            if j not in self._scenes:
                other = assembly.part(names[j]).mesh
                self._scenes[j] = (mesh_scene(other.vertices, other.faces, boxes[j, 0]),
                                   np.asarray(other.face_normals, dtype=np.float64))
            scene, normals = self._scenes[j]
            hit = first_entries(scene, boxes[j, 0], normals, starts[inside], -up,
                                step=step, end=2.0 * reach)
            if (hit >= 0).any():
                out.append((names[j], points[inside][hit >= 0]))
        return out

    @property
    def world(self):
        """The collision world for the gravity sweeps, built on the first `captured` test."""
        if self._world is None:
            from ..geometry.sweep import CollisionWorld

            self._world = CollisionWorld(self.assembly, tolerances=self.tolerances, interference=self.interference)
        return self._world

    # -- the rule ---------------------------------------------------------------------------
    def support(self, parts: Sequence[str], placed: Iterable[str], fixture: str | None = None) -> Support:
        """How the rigid body `parts` is held by the parts `placed` (which may include it).

        Parameters
        ----------
        parts : sequence of str
            One part, or a group placed as one unit.
        placed : iterable of str
            Parts in place and held (by the rule or by hand).
        fixture : str or None
            The part the cell clamps.

        Returns
        -------
        Support
        """
        body = tuple(parts)
        for name in body:
            if name not in self.fasteners:
                raise UnknownPartError(f"no part named {name!r} in assembly {self.assembly.name!r}")
        mine = set(body)
        others = set(placed) - mine
        if fixture is not None and fixture in mine:
            return Support(body, "fixture")
        fastened = sorted({o for p in body for o in self.fasteners[p] if o in others})
        if fastened:
            return Support(body, "fastened", tuple(fastened))
        supporters = self._supporters(body, frozenset(o for p in body for o, _ in self.contacts[p] if o in others))
        if supporters:
            return Support(body, "supported", supporters)
        blockers = self._captured_by(body, others)
        if blockers:
            return Support(body, "captured", blockers)
        return Support(body, "unheld")

    def _supporters(self, body: tuple[str, ...], touching: frozenset) -> tuple[str, ...]:
        """`touching` (the parts in place that `body` rests on) when their contacts hold its
        centre of mass, else (). Kept per body and set: a state is asked about many times."""
        key = (body, touching)
        if key in self._support_cache:
            return self._support_cache[key]
        found: tuple[str, ...] = ()
        points = [pts for p in body for o, pts in self.contacts[p] if o in touching]
        if points:
            weights = np.array([self.mass[p][0] for p in body])
            centre = np.array([self.mass[p][1] for p in body])
            com = (weights @ centre) / weights.sum() if weights.sum() > 0 else centre.mean(axis=0)
            hull = shapely.MultiPoint(np.vstack(points) @ self.horizontal.T).convex_hull
            point = shapely.Point(com @ self.horizontal.T)
            size = max(self.assembly.part(p).diagonal for p in body)
            # A line or point of contact (zero area) rolls or tips; so does a centre on the edge.
            if hull.area > 0.0 and hull.contains(point) and \
                    hull.exterior.distance(point) >= self.tolerances.support_margin * size:
                found = tuple(sorted(touching))
        self._support_cache[key] = found
        return found

    def _gravity_directions(self) -> tuple[np.ndarray, np.ndarray]:
        """(9, 3) directions gravity may take a part along, and (4, 2, 3) horizontal ± pairs."""
        angles = np.arange(8) * np.pi / 4
        ring = np.cos(angles)[:, None] * self.horizontal[0] + np.sin(angles)[:, None] * self.horizontal[1]
        falls = np.vstack([-self.up, (ring - self.up) / np.sqrt(2.0)])
        pairs = np.stack([ring[:4], -ring[:4]], axis=1)
        return falls, pairs

    def _blockers(self, body: tuple[str, ...]):
        """For `body`, the parts of the whole assembly that stop it within a small move along
        each gravity direction: ``(falls, pairs)``, a frozenset per fall direction and a pair of
        them per horizontal axis; None when some fall direction is free of everything (it is
        never captured).

        The move is ``Tolerances.fit_clearance``: a pin that drops by its clearance and rests
        is caught; a part that falls further is not. Each pair is judged on its own, so a
        direction is blocked in a state exactly when one of these parts is in place: one test
        per direction serves every state.
        """
        if body in self._blocker_cache:
            return self._blocker_cache[body]
        world = self.world
        everything = frozenset(self.assembly.names) - set(body)
        travel = max(self.tolerances.fit_clearance, 10.0 * world.contact)

        def hits(d: np.ndarray) -> frozenset:
            return frozenset(b for p in body for b in world.nudge(p, d, travel, everything))

        falls_d, pairs_d = self._gravity_directions()
        falls = []
        result = None
        for d in falls_d:
            falls.append(hits(d))
            if not falls[-1]:
                break
        else:
            result = falls, [(hits(a), hits(b)) for a, b in pairs_d]
        self._blocker_cache[body] = result
        return result

    def relevant(self, body: tuple[str, ...]) -> frozenset:
        """Every part whose arrival can change how `body` is held: its fastening partners, what
        it rests on and what stops its small moves."""
        if body not in self._relevant_cache:
            near = {o for p in body for o in self.fasteners[p]} | {o for p in body for o, _ in self.contacts[p]}
            found = self._blockers(body)
            if found is not None:
                falls, pairs = found
                near.update(*falls, *(side for pair in pairs for side in pair))
            self._relevant_cache[body] = frozenset(near - set(body))
        return self._relevant_cache[body]

    def _captured_by(self, body: tuple[str, ...], others: set[str]) -> tuple[str, ...]:
        """The parts of `others` that leave `body` no way down and no tipping, or ()."""
        found = self._blockers(body) if others else None
        if found is None:
            return ()
        falls, pairs = found
        if not all(f & others for f in falls):
            return ()
        for plus, minus in pairs:
            if plus & others and minus & others:
                return tuple(sorted({min(f & others) for f in (*falls, plus, minus)}))
        return ()


class _Watch:
    """Verdicts of bodies while parts are placed, each kept until a part arrives that can
    change it (:meth:`StabilityChecker.relevant`). A held body stays held as parts arrive
    (every test is monotone), so only unheld verdicts are ever recomputed."""

    def __init__(self, checker: StabilityChecker, fixture: str | None, placed=()) -> None:
        self.checker, self.fixture = checker, fixture
        self.placed: set[str] = set(placed)
        self.known: dict[tuple[str, ...], Support] = {}
        self.watchers: dict[str, set[tuple[str, ...]]] = {}

    def place(self, parts) -> None:
        self.placed.update(parts)
        for p in parts:
            for body in self.watchers.pop(p, ()):
                self.known.pop(body, None)

    def verdict(self, body: tuple[str, ...]) -> Support:
        """How `body` is held once it is placed too."""
        found = self.known.get(body)
        if found is None:
            found = self.known[body] = self.checker.support(body, self.placed | set(body), self.fixture)
            if not found.held:
                for p in self.checker.relevant(body) - self.placed:
                    self.watchers.setdefault(p, set()).add(body)
        return found


def _units(plan: Plan) -> list[tuple[str, ...]]:
    """What the assembly order places, in order: the parts never removed (one by one), then
    each step's parts (a group as one unit), reversed."""
    return [(u.part,) for u in plan.unremoved] + [s.parts for s in reversed(plan.steps)]


def default_fixture(plan: Plan, checker: StabilityChecker) -> str | None:
    """The part the cell clamps when none is named: of the parts the assembly may start with
    (a part never removed, or one whose step may come last in the disassembly), one that
    rests on no other part, the heaviest such; the heaviest of all when each rests on some.

    Returns
    -------
    str or None
        None for a plan without parts.
    """
    from ..optimization.precedence import AFTER, precedence_matrix

    if plan.unremoved:
        first = [u.part for u in plan.unremoved]
    elif plan.steps:
        before, rule = precedence_matrix(plan.steps, plan.interfering)
        # Without `after` records, any step may come last in a disassembly: it is alone then.
        free = rule != AFTER and len(plan.steps) <= MAX_GEOMETRIC
        first = [p for s, row in zip(plan.steps, before) if free or not row.any() for p in s.parts]
    else:
        return None
    return max(first, key=lambda p: (not checker.contacts[p], checker.mass[p][0], p))


def _fixture(plan: Plan, checker: StabilityChecker, fixture: str | None) -> str | None:
    if fixture is None:
        return default_fixture(plan, checker)
    if fixture not in plan.parts:
        raise UnknownPartError(f"fixture {fixture!r} is not a part of {plan.assembly_name!r}; "
                               f"name one of {', '.join(plan.parts[:8])}{', ...' if len(plan.parts) > 8 else ''}")
    return fixture


def check_order(plan: Plan, checker: StabilityChecker, fixture: str | None = None) -> Plan:
    """`plan` with each step's stability in its own order: ``support``, ``held_by`` and ``hold``.

    Parameters
    ----------
    plan : Plan
    checker : StabilityChecker
    fixture : str or None
        The part the cell clamps; None for :func:`default_fixture`. Parts placed before it
        rest on nothing.

    Returns
    -------
    Plan
        Same steps in the same order; ``Plan.up`` and ``Plan.fixture`` set. A step's
        ``hold`` lists the parts a hand must hold once it is placed (its own parts when
        they are unheld, and earlier ones still waiting for what holds them).
    """
    fixture = _fixture(plan, checker, fixture)
    watch = _Watch(checker, fixture)
    waiting: list[tuple[str, ...]] = []
    by_step: dict[int, Support] = {}
    holds: dict[int, tuple[str, ...]] = {}
    for unit, step in zip(_units(plan), [None] * len(plan.unremoved) + list(reversed(plan.steps))):
        watch.place(unit)
        verdict = watch.verdict(unit)
        waiting = [w for w in waiting if not watch.verdict(w).held]
        if not verdict.held:
            waiting.append(unit)
        if step is not None:
            by_step[step.index] = verdict
            holds[step.index] = tuple(p for w in waiting for p in w)
    steps = tuple(replace(s, support=by_step[s.index].how, held_by=by_step[s.index].by, hold=holds[s.index])
                  for s in plan.steps)
    return replace(plan, steps=steps, up=tuple(float(x) for x in checker.up), fixture=fixture)


def stable_order(plan: Plan, checker: StabilityChecker, fixture: str | None = None, *, scan: int = 64,
                 most_holds: int | None = None) -> Plan | None:
    """`plan` reordered, within what keeps it a valid disassembly, so that every state of its
    assembly order is held where some order allows it, and then checked (:func:`check_order`).

    Greedy over the assembly order: of the steps that may be placed next, the fixture first,
    then the first in the plan's own reversed order that the rule holds; when none is held,
    the first that may be placed goes next and is marked ``hold``. Which steps may be placed
    next comes from the plan's ``after`` records when it has them (the planner's: exact for
    the chosen directions). A plan without them (a file, a generator's truth) has only the
    conservative level rule, which would freeze its order; so its steps are placed where the
    sweep along their own direction is free of every part placed so far, which is what makes
    the reversed order a valid disassembly. That costs sweeps, so it is done for plans of at
    most :data:`MAX_GEOMETRIC` steps; a greedy run that gets stuck keeps the plan's order.

    Parameters
    ----------
    plan : Plan
    checker : StabilityChecker
    fixture : str or None
    scan : int
        Steps tried per state before one is placed held by hand.
    most_holds : int or None
        Give up, returning None, once more than this many steps are sure to need a hand:
        each step placed unheld is marked ``hold`` in the checked order, so the count is a
        lower bound on its held steps (``--up auto`` drops an axis that cannot beat +z this
        way). Not for plans without ``after`` records, whose greedy run may get stuck and
        keep the plan's own order.

    Returns
    -------
    Plan or None
        None only with `most_holds`, when the order needs more holds than that.
    """
    from ..optimization.cost import with_clearance
    from ..optimization.precedence import AFTER, precedence_matrix

    fixture = _fixture(plan, checker, fixture)
    steps = list(plan.steps)
    n = len(steps)
    if n == 0:
        return check_order(plan, checker, fixture)
    before, rule = precedence_matrix(steps, plan.interfering)
    geometric = rule != AFTER and n <= MAX_GEOMETRIC
    bounded = most_holds is not None and not geometric
    unheld = 0
    # Assembly: step b is placed before step a when a must be removed before b.
    placed = {u.part for u in plan.unremoved}
    watch = _Watch(checker, fixture, placed)
    left = list(range(n - 1, -1, -1))
    assembly_order: list[int] = []
    done = np.zeros(n, dtype=bool)

    def may_go(i: int) -> bool:
        if not geometric:
            return not (before[i] & ~done).any()
        others = sorted(placed - set(steps[i].parts))
        return all(checker.world.sweep(p, steps[i].direction, others, stop_at_first=True).free
                   for p in steps[i].parts)

    while left:
        first = None
        chosen = None
        for i in sorted(left, key=lambda i: fixture not in steps[i].parts)[:scan]:
            if not may_go(i):
                continue
            first = i if first is None else first
            if watch.verdict(steps[i].parts).held:
                chosen = i
                break
        if chosen is None:
            chosen = first if first is not None else next((i for i in left[scan:] if may_go(i)), None)
        if chosen is None:  # stuck: no step's path is free; keep the planner's order
            return check_order(plan, checker, fixture)
        if bounded and not watch.verdict(steps[chosen].parts).held:
            unheld += 1
            if unheld > most_holds:
                return None
        assembly_order.append(chosen)
        left.remove(chosen)
        done[chosen] = True
        placed.update(steps[chosen].parts)
        watch.place(steps[chosen].parts)
    order = [steps[i].part for i in reversed(assembly_order)]
    if order == [s.part for s in steps]:
        return check_order(plan, checker, fixture)
    reordered = plan.reordered(order)
    if rule != AFTER:
        # Levels say which steps share a state; in the new order none does for sure.
        reordered = replace(reordered, steps=tuple(replace(s, level=s.index) for s in reordered.steps))
    # The planned travels clear the parts in place in the planner's order; in another order
    # more may be in place, so each step travels past the whole assembly instead.
    return check_order(with_clearance(reordered, checker.assembly), checker, fixture)
