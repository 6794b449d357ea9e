"""``glare bench``: plan and validate every assembly of a folder, one isolated process each.

Each assembly runs in its own child process with a wall-clock timeout and an
address-space limit (``resource.setrlimit``), so a crash, a hang or a runaway allocation
in one assembly is recorded with its reason and the others still finish. Results go to
``results.jsonl`` (one JSON object per line, appended as each assembly finishes, so a
rerun resumes where the last one stopped), plans to ``plans/``, thumbnails to
``pictures/``; :mod:`glare.report.statistics` turns them into ``report.md`` and
``report.html``. With ``ray`` the same isolated runs are sent as Ray tasks to a cluster.

Record fields (one line of ``results.jsonl``)
---------------------------------------------
``name``, ``path``, ``kind``; ``status`` (``ok`` valid plan, ``failed`` plan not complete
or not valid, ``error`` an exception with its message, ``timeout``, ``crashed`` the process
died, ``memory`` the memory limit was hit) and ``reason``; ``success`` (validator said
valid and every part was removed); ``parts``, ``removed``, ``relations``,
``relation_counts``, ``mate_connections``; ``wall_s`` and ``stages`` (seconds per stage);
``peak_mem_mb``; ``cost``; ``optimizer`` (cost of the nearest-neighbour baseline and of the
chosen method, improvement ``t_imp`` and slowdown ``t_deg`` as in the paper); ``per_part_s`` (planning time per removed part);
``relation_scores`` and ``blocking_scores`` where a ground truth exists; ``plan_file``.
"""

from __future__ import annotations

import csv
import importlib
import importlib.util
import json
import os
import pickle
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from ..errors import GlareError, InputError, MissingDependencyError, MissingPathError

__all__ = [
    "Case", "BenchOptions", "discover", "discover_all", "run_case", "run_isolated", "run", "read_results", "case_filename",
    "RESULTS", "STEP_SUFFIXES", "MESH_SUFFIXES",
]


RESULTS = "results.jsonl"
STEP_SUFFIXES = (".step", ".stp")
MESH_SUFFIXES = (".obj", ".stl", ".ply")
# Folders inside an assembly's folder that hold other views of the same parts.
_NOT_ASSEMBLIES = {"ground_truth", "compound_members", "meshes", "pictures", "plans"}


@dataclass(frozen=True, slots=True)
class Case:
    """One assembly to benchmark.

    Attributes
    ----------
    name : str
        Unique within the run: the path relative to the benchmarked folder.
    path : str
        What :func:`glare.io.load_assembly` reads (a STEP file or a mesh folder).
    kind : str
        ``step``, ``asap``, ``meshes`` or ``scene``.
    relations : str or None
        A ``glare.relations/1`` file of true relations, when the dataset has one.
    blocking : str or None
        A folder of FreeCAD-APLAN blocking graphs (``GeomConstraints_POS_X.json`` ...).
    """

    name: str
    path: str
    kind: str
    relations: str | None = None
    blocking: str | None = None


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


def case_filename(name: str) -> str:
    """A flat file stem for a case name (``freecad/001_pen`` -> ``freecad__001_pen``)."""
    return name.replace("/", "__").replace("\\", "__").replace(" ", "_")


# ---------------------------------------------------------------------------------- discovery

def _truth_for(folder: Path) -> dict:
    out = {}
    for candidate in (folder / "relations.json", folder / "truth" / "relations.json"):
        if candidate.is_file() and _is_relations_file(candidate):
            out["relations"] = str(candidate)
            break
    if (folder / "ground_truth").is_dir() and any((folder / "ground_truth").glob("GeomConstraints_*.json")):
        out["blocking"] = str(folder / "ground_truth")
    return out


def _is_relations_file(path: Path) -> bool:
    try:
        with open(path, encoding="utf-8") as f:
            head = f.read(4096)
    except OSError:
        return False
    return "glare.relations/1" in head


def _from_index(root: Path) -> list[Case] | None:
    """Cases listed by a generated folder's ``index.csv`` (a ``path``/``folder``/``name`` column)."""
    index = root / "index.csv"
    if not index.is_file():
        return None
    with open(index, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    cases = []
    for row in rows:
        key = next((k for k in ("step", "path", "folder", "dir", "name") if row.get(k)), None)
        if key is None:
            continue
        target = root / row[key]
        if not target.exists():
            continue
        found = discover(target)
        if len(found) == 1:
            name = str(row.get("name") or target.relative_to(root).with_suffix("")).replace(os.sep, "/")
            cases.append(replace(found[0], name=name))
        else:
            for c in found:
                cases.append(replace(c, name=f"{row[key]}/{c.name}".strip("/")))
    return cases or None


def discover(root) -> list[Case]:
    """Find the assemblies under `root`.

    A folder is one assembly when it holds a STEP file (each STEP file is one; a
    ``meshes/`` folder beside it is the same assembly and is not run again), a
    ``config.json`` with meshes (ASAP), or per-part mesh files and no sub-assemblies.
    Other folders are searched recursively. A generated folder's ``index.csv`` lists its
    assemblies. True relations (``relations.json`` in ``glare.relations/1``) and
    FreeCAD-APLAN blocking graphs (``ground_truth/``) beside an assembly are attached.

    Parameters
    ----------
    root : path
        A folder, or a single STEP/mesh file.

    Returns
    -------
    list of Case
        Sorted by name.

    Raises
    ------
    MissingPathError
        If `root` does not exist.
    """
    root = Path(root)
    if not root.exists():
        raise MissingPathError(f"{root} does not exist; give a folder of assemblies or a STEP file")
    if root.is_file():
        kind = "step" if root.suffix.lower() in STEP_SUFFIXES else "scene"
        return [Case(root.stem, str(root), kind, **_truth_for(root.parent))]
    indexed = _from_index(root)
    if indexed is not None:
        return sorted(indexed, key=lambda c: c.name)
    cases: list[Case] = []

    def name_of(path: Path) -> str:
        rel = path.relative_to(root)
        if str(rel) == ".":
            return root.parent.name if root.name == "meshes" else root.name
        return str(rel).replace(os.sep, "/")

    def walk(folder: Path) -> None:
        entries = sorted(folder.iterdir())
        files = [p for p in entries if p.is_file()]
        dirs = [p for p in entries if p.is_dir() and not p.name.startswith(".")]
        steps = [p for p in files if p.suffix.lower() in STEP_SUFFIXES]
        meshes = [p for p in files if p.suffix.lower() in MESH_SUFFIXES]
        truth = _truth_for(folder)
        if steps:
            for s in steps:
                name = name_of(folder) if len(steps) == 1 and folder != root else name_of(s.with_suffix(""))
                cases.append(Case(name, str(s), "step", **truth))
            for d in dirs:
                if d.name not in _NOT_ASSEMBLIES:
                    walk(d)
            return
        if (folder / "config.json").is_file() and meshes:
            cases.append(Case(name_of(folder), str(folder), "asap", **truth))
            return
        subs = [d for d in dirs if d.name not in _NOT_ASSEMBLIES or d.name == "meshes"]
        if meshes and not subs:
            target = folder.parent if folder.name == "meshes" and folder != root else folder
            cases.append(Case(name_of(target), str(folder), "meshes", **_truth_for(target)))
            return
        for d in subs:
            walk(d)
        # A folder of meshes with nothing else that counts as an assembly.
        if meshes and not any(c.path.startswith(str(folder)) for c in cases):
            cases.append(Case(name_of(folder), str(folder), "meshes", **truth))

    walk(root)
    names = [c.name for c in cases]
    dupes = {n for n in names if names.count(n) > 1}
    if dupes:
        cases = [replace(c, name=f"{c.name}/{Path(c.path).stem}") if c.name in dupes else c for c in cases]
    return sorted(cases, key=lambda c: c.name)


def discover_all(sources) -> list[Case]:
    """:func:`discover` over one folder, or over several with each name prefixed by its folder's name.

    Raises
    ------
    InputError
        If two folders have the same name (their cases could not be told apart).
    """
    if isinstance(sources, (str, os.PathLike)):
        return discover(sources)
    sources = [Path(s) for s in sources]
    if len(sources) == 1:
        return discover(sources[0])
    labels = [s.resolve().name for s in sources]
    if len(set(labels)) != len(labels):
        raise InputError(f"benchmark folders must have different names, got {', '.join(labels)}")
    return [replace(c, name=f"{label}/{c.name}") for label, s in zip(labels, sources) for c in discover(s)]


# ---------------------------------------------------------------------------------- one case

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

    record: dict = {"name": case.name, "path": case.path, "kind": case.kind, "status": "error", "reason": None,
                    "success": False, "valid": None, "parts": None, "removed": 0, "relations": None,
                    "relation_counts": None, "mate_connections": None, "stages": {}, "cost": None,
                    "per_part_s": None, "relation_scores": None, "blocking_scores": None, "seed": options.seed,
                    "planner": options.planner}
    stages = record["stages"]
    start = time.perf_counter()
    try:
        t = time.perf_counter()
        assembly = load_assembly(case.path)
        stages["load_s"] = time.perf_counter() - t
        record["parts"] = len(assembly)
        truth = read_relations(case.relations, assembly) if case.relations else None
        t = time.perf_counter()
        if options.relations == "truth" and truth is not None:
            relations = truth
        elif options.relations == "none":
            relations = None
        elif options.relations == "learned":
            from ..learning import extract_learned_relations

            relations = extract_learned_relations(assembly)
        else:
            from ..relations import extract_relations

            relations = extract_relations(assembly)
        stages["relations_s"] = time.perf_counter() - t
        if relations is not None:
            record["relations"] = len(relations)
            record["relation_counts"] = relations.counts()
            record["mate_connections"] = _mate_connections(relations)
        if truth is not None and relations is not None:
            from ..relations import compare

            record["relation_scores"] = _scores_json(compare(relations, truth))
        planner, validator = _resolve(options.planner), _resolve(options.validator)
        t = time.perf_counter()
        plan = planner(assembly, relations, seed=options.seed)
        stages["plan_s"] = time.perf_counter() - t
        record["warnings"] = len(getattr(plan, "warnings", assembly.warnings))  # reader's and planner's
        for key in ("raycast_s", "directions_s", "collision_s", "symbolic_s"):
            stages[key] = float(getattr(plan.timings, key))
        if options.optimize and plan.steps:
            from ..optimization import optimize

            # The nearest-neighbour baseline too, for the paper's t_imp and t_deg (table 3).
            t = time.perf_counter()
            baseline = optimize(plan, assembly, method="nn")
            nn_s = time.perf_counter() - t
            t = time.perf_counter()
            plan = optimize(plan, assembly)
            stages["optimize_s"] = time.perf_counter() - t
            record["optimizer"] = {
                "nn_cost_s": baseline.cost.total_s, "nn_s": nn_s, "cost_s": plan.cost.total_s,
                "method": plan.cost.method, "optimize_s": stages["optimize_s"],
                "improvement": 1.0 - plan.cost.total_s / baseline.cost.total_s if baseline.cost.total_s else 0.0,
                "slowdown": stages["optimize_s"] / nn_s if nn_s > 0 else None,
            }
        t = time.perf_counter()
        report = validator(assembly, plan)
        stages["validate_s"] = time.perf_counter() - t
        record["valid"] = bool(report.valid)
        record["removed"] = len(plan.steps)
        record["success"] = bool(report.valid) and bool(plan.success)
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
            from .blocking import blocking_graphs, score_blocking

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


def _thumbnail(assembly, plan) -> bytes:
    import io

    from PIL import Image

    from .pictures import render_exploded

    image = render_exploded(assembly, plan, width=360, height=270, labels=False, spread=0.35, title=False)
    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


# ---------------------------------------------------------------------------------- isolation

def _limit_memory(memory_mb: int) -> None:
    """Apply the child's limits: no core files, and `memory_mb` of address space (0 = none)."""
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if memory_mb:
        limit = int(memory_mb) * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def _signal_name(code: int) -> str:
    try:
        return signal.Signals(-code).name
    except ValueError:
        return f"signal {-code}"


def run_isolated(case: Case, options: BenchOptions = BenchOptions()) -> dict:
    """:func:`run_case` in a fresh interpreter with the timeout and memory limit of `options`.

    The child is ``python -m glare.report.worker`` (a new interpreter, not a fork: a fork
    of a threaded caller can inherit held locks, and multiprocessing's spawn re-imports
    the caller's main script). Case and record travel as pickles in a temporary folder;
    the tail of the child's stderr becomes the reason when it dies without a record.
    """
    with tempfile.TemporaryDirectory(prefix="glare-bench-") as tmp:
        job, result, ready = Path(tmp) / "job.pickle", Path(tmp) / "record.pickle", Path(tmp) / "ready"
        job.write_bytes(pickle.dumps((case, options)))
        env = dict(os.environ)
        # One thread per child: N children already use N cores.
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env.setdefault(var, "1")
        start = time.perf_counter()
        with open(Path(tmp) / "stderr.txt", "w+b") as err:
            process = subprocess.Popen(
                [sys.executable, "-m", "glare.report.worker", str(job), str(result), str(ready)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, env=env, start_new_session=True)
            code = _wait(process, ready, options.timeout_s)
            if code is None:
                _kill_group(process)
                return _failure(case, options, "timeout", f"no result within {options.timeout_s:g} s",
                                time.perf_counter() - start)
            err.seek(0)
            stderr = err.read().decode("utf-8", "replace")
        elapsed = time.perf_counter() - start
        if code == 0 and result.is_file():
            record = pickle.loads(result.read_bytes())
            record["process_s"] = elapsed
            return record
    tail = " ".join(stderr.strip().splitlines()[-3:])[-400:]
    if code < 0:
        why = f"process killed by {_signal_name(code)}"
        if code == -signal.SIGKILL:
            why += " (out of memory?)"
    else:
        why = f"process exited with code {code} before reporting"
    if "MemoryError" in stderr:
        return _failure(case, options, "memory", f"memory limit of {options.memory_mb} MB reached: {tail}", elapsed)
    return _failure(case, options, "crashed", f"{why}: {tail}" if tail else why, elapsed)


#: Seconds a child may take to start Python and import glare before its clock starts.
_STARTUP_S = 180.0


def _wait(process: subprocess.Popen, ready: Path, timeout_s: float) -> int | None:
    """Exit code of the child, or None when it ran past `timeout_s` after it was ready.

    The clock starts when the child has imported glare (it touches `ready`), so a loaded
    machine's slow interpreter start does not eat the assembly's time.
    """
    start = time.monotonic()
    started = None
    while True:
        try:
            return process.wait(timeout=0.05)
        except subprocess.TimeoutExpired:
            pass
        now = time.monotonic()
        if started is None and ready.exists():
            started = now
        if started is not None and now - started > timeout_s:
            return None
        if started is None and now - start > _STARTUP_S + timeout_s:
            return None


def _kill_group(process: subprocess.Popen) -> None:
    """Kill the child and anything it started (it leads its own session)."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()


def _failure(case: Case, options: BenchOptions, status: str, reason: str, elapsed: float) -> dict:
    return {"name": case.name, "path": case.path, "kind": case.kind, "status": status, "reason": reason,
            "success": False, "valid": None, "parts": None, "removed": 0, "relations": None,
            "relation_counts": None, "mate_connections": None, "stages": {}, "cost": None, "per_part_s": None,
            "relation_scores": None, "blocking_scores": None, "seed": options.seed, "planner": options.planner,
            "wall_s": elapsed, "peak_mem_mb": None}


# ---------------------------------------------------------------------------------- a whole run

def read_results(path) -> list[dict]:
    """Records of a ``results.jsonl`` (or of the folder holding one); unreadable lines are skipped."""
    path = Path(path)
    if path.is_dir():
        path = path / RESULTS
    if not path.is_file():
        return []
    records = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                item = json.loads(line)
            except json.JSONDecodeError:
                # A line cut short by a killed run; that assembly is run again on resume.
                continue
            if isinstance(item, dict) and "name" in item:
                records.append(item)
    return records


class _Writer:
    """Appends records to results.jsonl and writes their plan and thumbnail files."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.lock = threading.Lock()
        (out / "plans").mkdir(parents=True, exist_ok=True)
        (out / "pictures").mkdir(parents=True, exist_ok=True)

    def __call__(self, record: dict) -> dict:
        stem = case_filename(record["name"])
        plan_json = record.pop("plan_json", None)
        thumbnail = record.pop("thumbnail_png", None)
        with self.lock:
            if plan_json is not None:
                (self.out / "plans" / f"{stem}.plan.json").write_text(plan_json + "\n", encoding="utf-8")
                record["plan_file"] = f"plans/{stem}.plan.json"
            if thumbnail is not None:
                (self.out / "pictures" / f"{stem}.png").write_bytes(thumbnail)
                record["picture"] = f"pictures/{stem}.png"
            with open(self.out / RESULTS, "a", encoding="utf-8") as f:
                f.write(json.dumps(record, sort_keys=True) + "\n")
                f.flush()
                os.fsync(f.fileno())
        return record


def run(source, out_dir, *, workers: int = 1, options: BenchOptions = BenchOptions(), ray: str | None = None,
        resume: bool = True, progress=None, cases: list[Case] | None = None) -> list[dict]:
    """Benchmark every assembly under `source`; append to ``out_dir/results.jsonl``.

    Parameters
    ----------
    source : path or list of path
        Folder(s) of assemblies (see :func:`discover_all`).
    out_dir : path
        Created if missing. ``results.jsonl``, ``plans/``, ``pictures/`` go here.
    workers : int
        Assemblies run at once (child processes, or Ray tasks for ``ray="local"``).
    options : BenchOptions
    ray : str or None
        None for local processes; ``"local"`` for a Ray started here with `workers`
        CPUs; otherwise the address of a running Ray cluster (``"auto"``,
        ``"ray://head:10001"``). Needs the ``cluster`` extra.
    resume : bool
        Skip assemblies already in ``results.jsonl``.
    progress : callable or None
        ``progress(event, record_or_total)``: called with ``("start", total)``, then
        ``("done", record)`` per assembly.
    cases : list of Case or None
        Run these instead of discovering them.

    Returns
    -------
    list of dict
        Every record in ``results.jsonl`` after the run (old and new).

    Raises
    ------
    InputError
        For `workers` < 1.
    MissingDependencyError
        If `ray` is given and Ray is not installed.
    """
    if workers < 1:
        raise InputError(f"workers must be >= 1, got {workers}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if cases is None:
        cases = discover_all(source)
    done = {r["name"] for r in read_results(out)} if resume else set()
    if not resume and (out / RESULTS).exists():
        (out / RESULTS).unlink()
    todo = [c for c in cases if c.name not in done]
    write = _Writer(out)
    if progress:
        progress("start", len(todo))
    if todo and ray is not None:
        _run_ray(todo, options, ray, workers, write, progress)
    elif todo:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(run_isolated, case, options) for case in todo]
            for future in as_completed(futures):
                record = write(future.result())
                if progress:
                    progress("done", record)
    return read_results(out)


def _run_ray(todo, options, address, workers, write, progress) -> None:
    try:
        import ray
    except ImportError as exc:
        raise MissingDependencyError(
            "glare bench --ray needs Ray: pip install 'glare-planner[cluster]'"
        ) from exc
    started_here = not ray.is_initialized()
    if started_here:
        if address == "local":
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(run_isolated)
        pending = [task.remote(case, options) for case in todo]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                record = write(ray.get(ref))
                if progress:
                    progress("done", record)
    finally:
        if started_here:
            ray.shutdown()
