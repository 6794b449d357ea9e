"""One benchmark case in this process: :class:`BenchOptions` and :func:`run_case`.

:func:`run_case` loads the assembly, hands it to :func:`glare.pipeline.run` (relations,
plan, optimisation, validation) and turns the result into one record of ``results.jsonl``;
the isolation around it is :mod:`glare.bench.isolation`.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import resource
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path

from ..errors import GlareError, InputError
from .discovery import Case

__all__ = ["BenchOptions", "run_case"]


@dataclass(frozen=True, slots=True)
class BenchOptions:
    """How each assembly is run.

    Attributes
    ----------
    timeout_s : float
        Wall-clock limit per assembly (load to validation).
    memory_mb : int
        Address-space limit of each child process (``RLIMIT_AS``); 0 for none.
    relations : {"extract", "truth", "learned", "none"}
        Plan with geometrically extracted relations, with the dataset's true ones where
        it has them (the paper's human-verified setting), with relations predicted by the
        shipped segmenter (the paper's table 2: no human), or with none (the planner
        extracts its own, or needs none).
    optimize : bool
        Order the plan with :func:`glare.optimize`.
    pictures : bool
        Render an exploded-view thumbnail per assembly.
    blocking : bool
        Compute directional blocking graphs where the dataset has a ground truth.
    seed : int
        Passed to the planner.
    planner, validator : str
        ``module:function`` or ``path/to/file.py:function``: the planner
        ``f(assembly, relations, seed=...) -> Plan`` and validator
        ``g(assembly, plan) -> report with .valid``. Another planner can be benchmarked
        the same way.
    """

    timeout_s: float = 600.0
    memory_mb: int = 4096
    relations: str = "extract"
    optimize: bool = True
    pictures: bool = True
    blocking: bool = True
    seed: int = 0
    planner: str = "glare.planning:plan"
    validator: str = "glare.verify:validate"

    def __post_init__(self) -> None:
        if not self.timeout_s > 0:
            raise InputError(f"timeout must be positive seconds, got {self.timeout_s}")
        if self.memory_mb < 0:
            raise InputError(f"memory limit must be >= 0 MB (0 = none), got {self.memory_mb}")
        if self.relations not in ("extract", "truth", "learned", "none"):
            raise InputError(f"relations must be 'extract', 'truth', 'learned' or 'none', got {self.relations!r}")


def _resolve(spec: str):
    """The function named by ``module:function`` or ``file.py:function``."""
    module_name, _, func = spec.rpartition(":")
    if not module_name or not func:
        raise InputError(f"{spec!r} must look like 'module:function' or 'path/to/file.py:function'")
    if module_name.endswith(".py"):
        loader = importlib.util.spec_from_file_location(Path(module_name).stem, module_name)
        if loader is None or loader.loader is None:
            raise InputError(f"cannot load {module_name}")
        module = importlib.util.module_from_spec(loader)
        loader.loader.exec_module(module)
    else:
        module = importlib.import_module(module_name)
    try:
        return getattr(module, func)
    except AttributeError:
        raise InputError(f"{module_name} has no function {func!r}") from None


def _peak_mb() -> float:
    # ru_maxrss is in KiB on Linux.
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _mate_connections(model) -> int:
    return len({tuple(sorted(r.parts)) for r in model.relations})


def _scores_json(scores: dict) -> dict:
    return {k: v for k, v in scores.items() if isinstance(v, dict)}


def run_case(case: Case, options: BenchOptions = BenchOptions()) -> dict:
    """Load, extract relations, plan, optimise and validate one assembly in this process.

    Never raises for a bad assembly: the returned record carries ``status`` and
    ``reason``. Heavy results come back under ``plan_json`` (str) and ``thumbnail_png``
    (bytes), for the caller to write.
    """
    from ..io import load_assembly, plan_to_dict, read_relations
    from ..pipeline import RelationsSource, RunOptions, run

    record: dict = {"name": case.name, "path": case.path, "kind": case.kind, "status": "error", "reason": None,
                    "success": False, "valid": None, "parts": None, "removed": 0, "relations": None,
                    "relation_counts": None, "mate_connections": None, "stages": {}, "cost": None,
                    "per_part_s": None, "relation_scores": None, "blocking_scores": None, "seed": options.seed,
                    "planner": options.planner}
    stages = record["stages"]
    start = time.perf_counter()
    try:
        # Loaded here rather than by run(), so that a failure further on is still counted
        # under the assembly's part count.
        t = time.perf_counter()
        assembly = load_assembly(case.path)
        stages["load_s"] = time.perf_counter() - t
        record["parts"] = len(assembly)
        truth = read_relations(case.relations, assembly) if case.relations else None
        if options.relations == "truth" and truth is not None:
            relations = truth
        elif options.relations == "none":
            relations = None
        elif options.relations == "learned":
            relations = RelationsSource.LEARNED
        else:
            relations = RelationsSource.EXTRACT
        result = run(assembly, RunOptions(seed=options.seed, optimize=options.optimize), relations=relations,
                     planner=_resolve(options.planner), validator=_resolve(options.validator))
        timings, plan = result.timings, result.final
        stages["relations_s"] = timings["relations_s"]
        if result.relations is not None:
            record["relations"] = len(result.relations)
            record["relation_counts"] = result.relations.counts()
            record["mate_connections"] = _mate_connections(result.relations)
        if truth is not None and result.relations is not None:
            from ..relations import compare

            record["relation_scores"] = _scores_json(compare(result.relations, truth))
        stages["plan_s"] = timings["plan_s"]
        record["warnings"] = len(result.warnings)
        for key in ("raycast_s", "directions_s", "collision_s", "symbolic_s"):
            stages[key] = float(getattr(result.plan.timings, key))
        if result.optimized is not None:
            record["optimizer"] = _optimizer(result.plan, result.optimized, assembly, timings["optimize_s"])
            stages["optimize_s"] = timings["optimize_s"]
        stages["validate_s"] = timings["validate_s"]
        report = result.validation
        record["valid"] = bool(report.valid)
        record["removed"] = len(plan.steps)
        record["success"] = result.success
        record["status"] = "ok" if record["success"] else "failed"
        if not record["success"]:
            why = [f"{u.part}: {u.reason}" for u in plan.unremoved[:3]]
            problems = getattr(report, "failures", None) or []
            why += [str(p) for p in list(problems)[:3]]
            record["reason"] = "; ".join(why) or "validator rejected the plan"
        record["cost"] = asdict(plan.cost)
        if plan.steps:
            record["per_part_s"] = stages["plan_s"] / len(plan.steps)
        record["plan_json"] = json.dumps(plan_to_dict(plan))
        if options.blocking and case.blocking:
            from ..planning.blocking import blocking_graphs, score_blocking

            t = time.perf_counter()
            record["blocking_scores"] = score_blocking(blocking_graphs(assembly), case.blocking, assembly)
            stages["blocking_s"] = time.perf_counter() - t
        if options.pictures:
            record["thumbnail_png"] = _thumbnail(assembly, plan)
    except MemoryError:
        record["status"], record["reason"] = "memory", f"memory limit of {options.memory_mb} MB reached"
    except GlareError as exc:
        record["status"], record["reason"] = "error", f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # noqa: BLE001 - a benchmark records any failure and goes on
        where = traceback.extract_tb(exc.__traceback__)[-1]
        record["status"] = "error"
        record["reason"] = f"{type(exc).__name__}: {exc} (at {Path(where.filename).name}:{where.lineno})"
    record["wall_s"] = time.perf_counter() - start
    record["peak_mem_mb"] = _peak_mb()
    return record


def _optimizer(planned, optimized, assembly, optimize_s: float) -> dict:
    """The optimiser's cost against the nearest-neighbour baseline: the paper's t_imp and t_deg (table 3)."""
    from ..optimization import optimize

    t = time.perf_counter()
    baseline = optimize(planned, assembly, method="nn")
    nn_s = time.perf_counter() - t
    cost = optimized.cost.total_s
    return {"nn_cost_s": baseline.cost.total_s, "nn_s": nn_s, "cost_s": cost, "method": optimized.cost.method,
            "optimize_s": optimize_s,
            "improvement": 1.0 - cost / baseline.cost.total_s if baseline.cost.total_s else 0.0,
            "slowdown": optimize_s / nn_s if nn_s > 0 else None}


def _thumbnail(assembly, plan) -> bytes:
    import io

    from PIL import Image

    from ..report.pictures import render_exploded

    image = render_exploded(assembly, plan, width=360, height=270, labels=False, spread=0.35, title=False)
    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()
