"""The whole pipeline in one call: load -> relations -> plan -> stabilise -> optimise -> verify -> report.

:func:`run` is what ``glare plan``, ``glare bench``, the annotator's re-plan and the bench
scripts call; each stage is the public function of its package, imported when it runs, so
a run that skips a stage never imports it (no OpenCascade for meshes, no torch without
learned relations).

Examples
--------
>>> from glare.pipeline import RunOptions, run
>>> result = run("example:stack", RunOptions(optimize=True))
>>> result.success, [s.part for s in result.final.steps]
(True, ['top', 'middle', 'bottom'])
>>> sorted(result.timings)
['load_s', 'optimize_s', 'plan_s', 'relations_s', 'stability_s', 'validate_s']
>>> [s.support for s in result.final.steps], result.final.holds
(['supported', 'supported', 'fixture'], [])
"""

from __future__ import annotations

import enum
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import InputError
from .tolerances import TOLERANCES, Tolerances

if TYPE_CHECKING:
    from .model.assembly import Assembly
    from .model.plan import Plan
    from .cell.layout import CellLayout
    from .cell.task import GraspSource
    from .model.relation import RelationalModel
    from .model.task import Task
    from .optimization import Robot

__all__ = ["run", "RunOptions", "Result", "RelationsSource", "exclude_parts"]

#: glare.plan's lattice size, the default of :func:`run`'s `n_directions`.
_N_DIRECTIONS = 200
#: The default up axis, and what ``up="auto"`` plans with first.
_PLUS_Z = (0.0, 0.0, 1.0)


class RelationsSource(enum.StrEnum):
    """Where :func:`run` takes the relations from when it is not given them."""

    EXTRACT = "extract"
    """:func:`glare.extract_relations` at the run's tolerances."""
    LEARNED = "learned"
    """:func:`glare.learning.extract_learned_relations` with the shipped model (extra ``[learn]``)."""
    HYBRID = "hybrid"
    """:func:`glare.learning.extract_hybrid_relations`: geometric, plus learned relations
    (``source: learned``, with their confidence) on the faces geometry cannot classify."""
    NONE = "none"
    """An empty relational model: geometry alone decides."""


@dataclass(frozen=True, slots=True)
class Result:
    """What :func:`run` produced, stage by stage.

    Attributes
    ----------
    assembly : Assembly
        As loaded, without the excluded parts.
    relations : RelationalModel or None
        What the planner was given (None: the planner chose its own).
    plan : Plan
        The planner's plan, in its order. When :func:`run` computed the relations, its
        ``timings.relations_s`` is theirs and ``timings.total_s`` includes it. With `up`,
        its assembly order is checked for stability as it stands (``Step.support``,
        ``Step.hold``), the baseline of :attr:`stabilized`.
    stabilized : Plan or None
        The plan reordered within its precedences so that every assembly state is held
        where an order allows it (:func:`glare.planning.stability.stable_order`); None
        without `up`, or when the planner's order already was the one chosen.
    optimized : Plan or None
        The plan reordered by :func:`glare.optimize`; None when not optimised (not asked,
        or no step to order).
    programmed : Plan or None
        With a cell: the plan after the arm's check (:func:`glare.cell.task.build_task`),
        with the grasps the task uses and ``executable`` False when a step is unreachable;
        None without a cell.
    task : Task or None
        The robot program for the cell (``glare.task/1``); None without a cell.
    validation : ValidationReport or None
        The validator's verdict on :attr:`final`; None when not validated.
    report_index : Path or None
        ``index.html`` of the plan report, when one was written.
    timings : dict of str to float
        Wall seconds per stage that ran: ``load_s`` (when `run` loaded the assembly),
        ``relations_s``, ``plan_s``, ``stability_s``, ``optimize_s``, ``validate_s``, ``report_s``;
        with a cell ``task_s``, of which ``reach_s`` (IK and link checks), ``transfer_s``
        (OMPL) and ``timing_s`` (TOPP-RA). The collision world is built while worker
        processes extract the relations; ``relations_s`` is the time both took less the
        world's build (the plan's ``collision_s`` counts it).
    warnings : tuple of str
        The reader's and planner's warnings (the plan's).
    up_choice : UpChoice or None
        With ``up="auto"``: the up axis chosen, every one tried and why
        (:class:`glare.planning.orientation.UpChoice`); else None.
    """

    assembly: Assembly
    relations: RelationalModel | None
    plan: Plan
    stabilized: Plan | None = None
    optimized: Plan | None = None
    programmed: Plan | None = None
    task: Task | None = None
    validation: Any = None
    report_index: Path | None = None
    timings: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    up_choice: Any = None

    @property
    def final(self) -> Plan:
        """The plan after the arm's check when there is one, else the optimised plan, else the
        stabilised one, else the planner's."""
        if self.programmed is not None:
            return self.programmed
        if self.optimized is not None:
            return self.optimized
        return self.plan if self.stabilized is None else self.stabilized

    @property
    def valid(self) -> bool | None:
        """The validator's verdict; None when the plan was not validated."""
        return None if self.validation is None else bool(self.validation.valid)

    @property
    def success(self) -> bool:
        """Every part removed, and the validator (when it ran) accepts the plan."""
        return bool(self.final.success) and self.valid is not False


def exclude_parts(assembly: Assembly, names: Sequence[str]) -> Assembly:
    """`assembly` without the parts `names`.

    Raises
    ------
    UnknownPartError
        If a name is not a part of `assembly`.
    InputError
        If no part would be left.
    """
    names = list(names)
    if not names:
        return assembly
    for name in names:
        assembly.part(name)
    kept = [n for n in assembly.names if n not in set(names)]
    if not kept:
        raise InputError(f"--exclude leaves no part of {assembly.name!r} to plan; exclude fewer parts")
    return assembly.subset(kept)


@dataclass(frozen=True, slots=True)
class RunOptions:
    """What :func:`run` does at each stage: ``glare plan``'s flags, as one frozen value.

    Attributes
    ----------
    tolerances : Tolerances
        For relation extraction and glare's planner.
    strict : bool
        Only the directions the relations allow: glare.plan with ``fallback=False``.
    groups : bool
        When no single part can leave, let parts that block each other or are fastened
        together leave as one rigid unit (glare.plan's `groups`; ``glare plan`` turns it on
        unless ``--no-groups``).
    modules : bool
        Move each fastened module in one piece where that saves robot time on `robot`
        (:func:`glare.planning.modules.module_moves`; the warnings say what it saved;
        ``glare plan --groups``).
    up : (3,) float, "auto" or None
        Against gravity, world frame: glare.plan prefers lifting along it, and the assembly
        order is checked and made stable under gravity (:mod:`glare.planning.stability`).
        ``"auto"``: the axis direction (or the largest flat base's normal) whose order needs
        a hand in the fewest steps, then has the largest fixture base
        (:mod:`glare.planning.orientation`; :attr:`Result.up_choice` says why). None: no
        gravity, no stability check.
    fixture : str or None
        The part the cell clamps in the stability check; None for the first part placed.
    interference : float
        Overlap depth (assembly units) glare's planner ignores.
    n_directions : int
        glare.plan's sphere lattice size per relative space.
    seed : int
        Seeds the planner.
    grasps : bool
        Plan a grasp for every step with glare.plan (:mod:`glare.cell.grasps`): a part waits
        until the hand can hold it, and ``Plan.executable`` says whether every step has a
        grasp. False plans without (``glare plan --no-grasps``).
    optimize : bool
        Reorder a plan that has steps with :func:`glare.optimize` (`robot`, `method`).
    method : str
        The optimiser's method: ``auto``, ``exact``, ``heuristic`` or ``nn``.
    robot : Robot or None
        Cost model for the optimiser, and the cell whose hands grasp the parts
        (``robot.cell``); None for the shipped ``robot.toml``.
    cell : CellLayout or None
        The arm, put-down table and fixture (:func:`glare.cell.layout.load_layout`): check
        every step's reach and build the robot program of the final order
        (:func:`glare.cell.task.build_task`, extra ``[robot]``) with `robot`'s tool times;
        needs a complete plan with grasps.
    task_order : str
        ``assembly`` (default) or ``disassembly``: which way the task runs.
    validate : bool
        Check the final plan with the validator.
    validate_partial : bool
        Also check a plan that leaves parts in place (False saves the time where only
        complete plans count).
    workers : int or None
        Processes for the stages that split (glare.plan's rounds, the up axes of ``"auto"``,
        the validator's steps; :mod:`glare.parallel`): None for ``GLARE_WORKERS`` or every
        core, 1 for serial. Every result is the same for any number.

    Raises
    ------
    InputError
        For an `up` string other than ``"auto"``, a `task_order` other than the two, or a
        lattice of fewer than one direction.
    """

    tolerances: Tolerances = TOLERANCES
    strict: bool = False
    groups: bool = False
    modules: bool = False
    up: Sequence[float] | str | None = _PLUS_Z
    fixture: str | None = None
    interference: float = 0.0
    n_directions: int = _N_DIRECTIONS
    seed: int = 0
    grasps: bool = True
    optimize: bool = False
    method: str = "auto"
    robot: Robot | None = None
    cell: CellLayout | None = None
    task_order: str = "assembly"
    validate: bool = True
    validate_partial: bool = True
    workers: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.up, str) and self.up != "auto":
            raise InputError(f"up must be a 3-vector, None or 'auto', got {self.up!r}")
        if self.task_order not in ("assembly", "disassembly"):
            raise InputError(f"task_order must be 'assembly' or 'disassembly', got {self.task_order!r}")
        if int(self.n_directions) < 1:
            raise InputError(f"n_directions must be at least 1, got {self.n_directions}")

    @property
    def planner_options(self) -> bool:
        """Whether any option only glare.plan understands differs from its default."""
        return bool(self.strict or self.groups or self.modules or self.interference
                    or self.n_directions != _N_DIRECTIONS)


#: :func:`run`'s options when none are given.
DEFAULTS = RunOptions()


def run(
    source,
    options: RunOptions = DEFAULTS,
    *,
    relations: RelationsSource | str | os.PathLike | RelationalModel | None = RelationsSource.EXTRACT,
    exclude: Sequence[str] = (),
    planner: Callable | None = None,
    grasp_candidates: GraspSource | None = None,
    validator: Callable | None = None,
    report: str | os.PathLike | None = None,
    progress: Callable[[int, int | None, str], None] | None = None,
) -> Result:
    """Load an assembly, take or compute its relations, plan, optimise, validate and report.

    Parameters
    ----------
    source : path, str or Assembly
        What :func:`glare.load_assembly` reads (a STEP file, a folder, ``example:NAME``),
        or an assembly already in memory (then no ``load_s``).
    options : RunOptions
        What each stage does (:class:`RunOptions`; ``RunOptions(optimize=True)``).
    relations : RelationsSource, str, path, RelationalModel or None
        ``"extract"`` (default), ``"learned"``, ``"hybrid"`` or ``"none"`` (see :class:`RelationsSource`);
        a :class:`~pathlib.Path` to a ``glare.relations/1`` file, read against the whole
        assembly and then without the excluded parts; a model in memory, used as given; or
        None, handed to the planner as is (glare.plan then extracts them itself and times
        them in its ``timings.relations_s``; another planner decides).
    exclude : sequence of str
        Parts left out of the plan (``glare plan --exclude``).
    planner : callable or None
        ``planner(assembly, relations, seed=seed) -> Plan`` instead of :func:`glare.plan`;
        the options `strict`, `groups`, `modules`, `interference` and `n_directions` are
        glare.plan's and cannot go with it.
    grasp_candidates : GraspSource or None
        Ranked feasible grasps per step (hand clear of the parts in place), tried in turn when
        a step's own grasp is out of the arm's reach; None with `grasps`: every grasp of the
        grasp planner whose hand is clear (:meth:`glare.cell.grasps.Holder.feasible`).
    validator : callable or None
        ``validator(assembly, plan) -> report with .valid`` instead of
        :func:`glare.verify.validate` at its defaults.
    report : path or None
        Folder for the plan's pictures and ``index.html`` (:func:`glare.report.write_plan_report`).
    progress : callable or None
        ``progress(done, total, label)``: ``(0, None, stage)`` as each stage starts
        (``(0, parts, "planning")`` for planning), then glare.plan's ``(removed, parts,
        "removed PART")`` after each removal.

    Returns
    -------
    Result

    Raises
    ------
    InputError
        For a `relations` string that is no :class:`RelationsSource`, or glare.plan's
        options given with another `planner`; and whatever the stages raise (bad files,
        unknown parts), unchanged.
    """
    if not isinstance(options, RunOptions):
        raise InputError(f"options must be a glare.RunOptions, got {type(options).__name__}; "
                         "e.g. run(source, RunOptions(optimize=True))")
    if planner is not None and options.planner_options:
        raise InputError("strict, groups, modules, interference and n_directions are options of glare.plan; "
                         "another planner gets only the seed")
    tolerances, up, fixture, seed = options.tolerances, options.up, options.fixture, options.seed
    grasps = options.grasps and planner is None
    report_progress = progress or _quiet
    timings: dict[str, float] = {}

    if isinstance(source, (str, os.PathLike)):
        from .io.loader import load_assembly

        report_progress(0, None, "loading")
        t0 = time.perf_counter()
        full = load_assembly(source)
        timings["load_s"] = time.perf_counter() - t0
    else:
        full = source
    assembly = exclude_parts(full, exclude)
    from .parallel import resolve_workers

    workers = resolve_workers(options.workers, len(assembly))

    auto = isinstance(up, str)
    built: list = []

    def build_world() -> None:
        if planner is None and not built:
            from .geometry.sweep import CollisionWorld

            # One collision world for the planner and the stability check.
            built.append(CollisionWorld(assembly, tolerances=tolerances, interference=options.interference,
                                        seed=seed))

    t0 = time.perf_counter()
    # The world is built while the workers extract the relations (it does not need them).
    cues: dict = {}
    model, computed, patched = _relations(relations, full, assembly, exclude, tolerances, report_progress, workers,
                                          build_world, cues)
    build_world()
    world = built[0] if built else None
    timings["relations_s"] = time.perf_counter() - t0 - (world.build_s if world is not None else 0.0)
    holder = None
    if grasps:
        from .cell.grasps import Holder
        from .optimization.robot import default_robot

        holder = Holder(assembly, (options.robot or default_robot()).cell, world, up=_PLUS_Z if auto else up,
                        patched=patched, cues=cues if world.tolerances == tolerances else None)

    fixture_top = None
    if options.cell is not None:
        import numpy as np

        # The fixture's top (its height does not depend on the plan; its footprint does, so
        # the planner keeps parts from going below it anywhere over the assembly's bounds).
        top = options.cell.placed(assembly.bounds, assembly.units, None).fixture
        half = np.asarray(top.size[:2], dtype=np.float64) / 2
        fixture_top = (np.asarray(top.position[:2]) - half, np.asarray(top.position[:2]) + half, float(top.position[2]))

    def plan_along(lift) -> Plan:
        report_progress(0, len(assembly), "planning")
        t0 = time.perf_counter()
        if planner is None:
            from .planning import plan as planner_fn

            def on_removal(done: int, total: int, part: str) -> None:
                report_progress(done, total, f"removed {part}")

            out = planner_fn(assembly, model, tolerances=tolerances, interference=options.interference,
                             seed=seed, n_directions=options.n_directions, fallback=not options.strict,
                             groups=options.groups, up=lift, world=world, holder=holder, workers=workers,
                             pool=pool, memo=memo, progress=on_removal if progress else None,
                             fixture_top=fixture_top)
        else:
            out = planner(assembly, model, seed=seed)
        timings["plan_s"] = timings.get("plan_s", 0.0) + time.perf_counter() - t0
        if computed:
            out = replace(out, timings=replace(out.timings, relations_s=timings["relations_s"],
                                               total_s=out.timings.total_s + timings["relations_s"]))
        return out

    memo = None
    if planner is None and model is not None:
        from .planning.planner import PlanMemo

        # Both plans of "auto" share what does not depend on up: samples, spaces, costs.
        memo = PlanMemo()
    pool = None
    if planner is None and workers > 1:
        from .planning.planner import PlanningPool

        # Forked once the world and the grasp checker are built; both plans of "auto" and the
        # ranking of the up axes between them use it, and each worker keeps its caches.
        pool = PlanningPool(assembly, world, holder, workers)
    try:
        planned = plan_along(_PLUS_Z if auto else up)
        up_choice = trial = None
        if auto:
            t0, planning_s = time.perf_counter(), timings["plan_s"]
            planned, up, up_choice, trial = _choose_up(planned, plan_along, assembly, model, fixture=fixture,
                                                       tolerances=tolerances, interference=options.interference,
                                                       world=world, workers=workers, pool=pool,
                                                       report_progress=report_progress)
            # A second plan along the chosen axis counts in plan_s, not twice.
            timings["up_s"] = time.perf_counter() - t0 - (timings["plan_s"] - planning_s)
    finally:
        if pool is not None:
            pool.close()

    checker = stabilized = None
    if up is not None:
        import numpy as np

        from .model.relation import RelationalModel
        from .planning.stability import StabilityChecker

        report_progress(0, None, "checking stability")
        t0 = time.perf_counter()
        lift = np.asarray(up, dtype=np.float64).reshape(-1)
        if trial is not None and trial[0] is planned and np.array_equal(trial[1].up, lift / np.linalg.norm(lift)):
            # The chosen axis's check of this very plan, made with the same arguments: its
            # contacts and verdicts serve, and so does its stable order.
            checker = trial[1]
        else:
            trial = None
            checker = StabilityChecker(assembly, model if model is not None else RelationalModel(), up=up,
                                       interfering=planned.interfering, tolerances=tolerances,
                                       interference=options.interference, world=world)
        timings["stability_s"] = time.perf_counter() - t0

    if options.modules and planner is None and model is not None:
        t0 = time.perf_counter()
        planned = _with_module_moves(planned, assembly, model, world, checker, robot=options.robot, fixture=fixture,
                                     up=up, tolerances=tolerances, interference=options.interference, holder=holder,
                                     n_directions=options.n_directions, fallback=not options.strict,
                                     report_progress=report_progress)
        if grasps:
            from .cell.grasps import plan_grasps

            planned = plan_grasps(planned, holder)
        timings["plan_s"] += time.perf_counter() - t0

    if checker is not None:
        from .planning.stability import check_order, stable_order

        t0 = time.perf_counter()
        stable = trial[2] if trial is not None and trial[0] is planned else stable_order(planned, checker, fixture)
        planned = check_order(planned, checker, fixture)
        if [s.part for s in stable.steps] != [s.part for s in planned.steps]:
            stabilized = stable
        timings["stability_s"] += time.perf_counter() - t0
    ordered = planned if stabilized is None else stabilized

    optimized = None
    if options.optimize and ordered.steps:
        from .optimization import optimize as optimize_fn

        report_progress(0, None, "optimizing")
        t0 = time.perf_counter()
        optimized = optimize_fn(ordered, assembly, robot=options.robot, method=options.method)
        if checker is not None:
            optimized = check_order(optimized, checker, fixture)
        timings["optimize_s"] = time.perf_counter() - t0
    final = ordered if optimized is None else optimized
    if grasps:
        from .cell.grasps import executable

        # The fixture (known once the order was checked) needs no grasp.
        planned, final = executable(planned), executable(final)
        stabilized = None if stabilized is None else executable(stabilized)
        optimized = None if optimized is None else executable(optimized)

    programmed = task = None
    if options.cell is not None:
        from .cell.placement import build_task_on_best_side

        report_progress(0, None, "reaching and timing")
        t0 = time.perf_counter()
        stages: dict[str, float] = {}
        if grasp_candidates is None and holder is not None:
            grasp_candidates = _feasible_grasps(holder)
        robot = options.robot if options.robot is not None else _default_robot()
        task, programmed = build_task_on_best_side(final, assembly, options.cell, robot, order=options.task_order,
                                                   grasps=grasp_candidates, timings=stages, stability=checker)
        timings["task_s"] = time.perf_counter() - t0
        timings.update(stages)
        final = programmed

    validation = None
    if options.validate and (options.validate_partial or final.success):
        if validator is None:
            from functools import partial

            from .verify import validate

            validator = partial(validate, workers=workers)
        report_progress(0, None, "validating")
        t0 = time.perf_counter()
        validation = validator(assembly, final)
        timings["validate_s"] = time.perf_counter() - t0

    index = None
    if report is not None:
        from .report.plan_report import write_plan_report

        report_progress(0, None, "rendering the report")
        t0 = time.perf_counter()
        index = write_plan_report(assembly, final, report, model, task=task)
        timings["report_s"] = time.perf_counter() - t0

    return Result(assembly, model, planned, stabilized, optimized, programmed, task, validation, index, timings,
                  tuple(getattr(planned, "warnings", assembly.warnings)), up_choice)


def _feasible_grasps(holder) -> GraspSource:
    """The task's grasp source from the grasp planner: every grasp of a step whose hand stays
    clear of the parts in place, in the planner's order."""
    from .model.plan import PrimitiveType

    def source(step, in_place):
        twist = any(p.type is PrimitiveType.TWIST for p in step.primitives)
        return holder.feasible(step.parts, step.direction, in_place, twist=twist)

    def why(step, in_place) -> str:
        twist = any(p.type is PrimitiveType.TWIST for p in step.primitives)
        return holder.hold(step.parts, step.direction, in_place, twist=twist).reason

    # The task tries the last-resort hands' grasps after the others', as the holder does, and
    # says why a step has none in the state it runs in (turned over, the planner's reason for
    # a step it held back from the fixture no longer holds).
    source.in_turn = holder._in_turn
    source.why = why
    return source


def _choose_up(planned, plan_along, assembly, model, *, fixture, tolerances, interference, world, workers, pool,
               report_progress):
    """``(plan, up, UpChoice, trial)`` for ``up="auto"``: `planned` (made with +z up) checked
    under each candidate up axis (:mod:`glare.planning.orientation`); when another axis wins,
    the assembly is planned again along it and kept only if that plan removes as many parts
    and needs a hand in no more steps than +z did. `trial` is ``(plan, checker, stable
    order)`` of the chosen axis's check where this process made it, else None."""
    import numpy as np

    from .model.relation import RelationalModel
    from .planning.orientation import UpChoice, describe, rank_ups, up_candidates

    report_progress(0, None, "choosing the up axis")
    relations = model if model is not None else RelationalModel()
    options = dict(fixture=fixture, tolerances=tolerances, interference=interference, world=world)
    kept: dict = {}
    trials = rank_ups(planned, assembly, relations, up_candidates(assembly, tolerances=tolerances), workers=workers,
                      pool=pool, kept=kept, **options)
    best = trials[0]
    plus_z = next(t for t in trials if t.label == "+z")
    if best is plus_z:
        trial = (planned, *kept["+z"]) if "+z" in kept else None
        return planned, plus_z.up, UpChoice(plus_z, tuple(trials), describe(
            [plus_z] + [t for t in trials if t is not plus_z], assembly.units)), trial
    kept.clear()  # +z's checker is not held through the second plan
    again = plan_along(best.up)
    (checked,) = rank_ups(again, assembly, relations, [(best.label, np.asarray(best.up))], kept=kept, **options)
    if (len(again.unremoved), checked.holds) <= (len(planned.unremoved), plus_z.holds):
        ranked = [checked] + [t for t in trials if t is not best]
        return (again, checked.up, UpChoice(checked, tuple(ranked), describe(ranked, assembly.units)),
                (again, *kept[checked.label]))
    reason = (describe([plus_z] + [t for t in trials if t is not plus_z], assembly.units)
              + f"; planned along {best.label}, the plan left {len(again.unremoved)} part(s) and {checked.holds} "
                "held step(s), no better than +z, so +z stays")
    return planned, plus_z.up, UpChoice(plus_z, tuple(trials), reason), None


def _default_robot():
    from .optimization import default_robot

    return default_robot()


def _with_module_moves(planned, assembly, model, world, checker, *, robot, fixture, up, tolerances, interference,
                       report_progress, **options):
    """`planned` with the module moves that save robot time and, under gravity (a stability
    `checker`), leave no more states of the assembly order needing a hand
    (:func:`glare.planning.modules.module_moves`)."""
    from .optimization import sequence_cost
    from .planning.modules import module_moves

    report_progress(0, None, "weighing module moves")
    admissible = None
    if checker is not None:
        from .planning.stability import stable_order

        def holds(plan) -> int:
            return sum(bool(s.hold) for s in stable_order(plan, checker, fixture).steps)

        def admissible(candidate, current) -> bool:
            return holds(candidate) <= holds(current)

    return module_moves(planned, assembly, model, world,
                        lambda p: sequence_cost(p, assembly=assembly, robot=robot).total_s, up=up,
                        tolerances=tolerances, admissible=admissible, interference=interference, **options)


def _quiet(done: int, total: int | None, label: str) -> None:
    """The progress callback of a run nobody watches."""


def _relations(relations, full: Assembly, assembly: Assembly, exclude: Sequence[str], tolerances: Tolerances,
               progress, workers: int = 1, meanwhile=None,
               cues: dict | None = None) -> tuple[RelationalModel | None, bool, dict | None]:
    """(the planner's relations, whether they were computed here, and the parts without faces
    as the extraction segmented them, by name, or None); `meanwhile` and `cues` as for
    :func:`glare.extract_relations` (the caller calls `meanwhile` where the relations are not
    extracted; `cues` is filled only where they are)."""
    from .model.relation import RelationalModel

    if relations is None or isinstance(relations, RelationalModel):
        return relations, False, None
    if isinstance(relations, os.PathLike):
        from .io.relations_json import read_relations

        return read_relations(relations, full).without_parts(exclude), False, None
    try:
        source = RelationsSource(relations)
    except ValueError:
        raise InputError(f"relations must be one of {', '.join(s.value for s in RelationsSource)}, a Path to a "
                         f"glare.relations/1 file or a RelationalModel, got {relations!r}") from None
    if source is RelationsSource.NONE:
        return RelationalModel(), False, None
    if source is RelationsSource.LEARNED:
        from .learning import extract_learned_relations

        progress(0, None, "predicting relations")
        return extract_learned_relations(assembly, tolerances=tolerances), True, None
    if source is RelationsSource.HYBRID:
        from .learning import extract_hybrid_relations

        progress(0, None, "extracting and predicting relations")
        return extract_hybrid_relations(assembly, tolerances=tolerances), True, None
    from .relations import extract_relations, with_patches

    progress(0, None, "extracting relations")
    # Segmented once: the grasps of a part without faces start from the same patches.
    patched = with_patches(assembly)
    segmented = {new.name: new for old, new in zip(assembly.parts, patched.parts) if new is not old}
    return (extract_relations(patched, tolerances=tolerances, workers=workers, meanwhile=meanwhile, cues=cues), True,
            segmented)
