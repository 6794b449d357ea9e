"""Each benchmark case in its own interpreter: a timeout, a memory limit, and the reason it died.

:func:`run_isolated` starts ``python -m glare.bench.worker`` (:mod:`glare.bench.worker`) on a
pickled case, waits with a wall-clock limit that starts once the child has imported glare,
and turns a timeout, a signal or a ``MemoryError`` into a record with that status.
"""

from __future__ import annotations

import os
import pickle
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .case import BenchOptions
from .discovery import Case

__all__ = ["run_isolated"]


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

    The child is ``python -m glare.bench.worker`` (a new interpreter, not a fork: a fork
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
                [sys.executable, "-m", "glare.bench.worker", str(job), str(result), str(ready)],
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
