"""Worker processes for the stages that split into independent pieces of work.

``workers`` everywhere means: None for the default (``GLARE_WORKERS`` when set, else every
core), 1 for serial (no pool, no fork), N for N processes. Inside a worker it is always 1, so
a stage called from another stage's worker never forks again.

The pool forks after the caller built what every task reads (the collision world, the
assembly's scenes): each worker owns a copy-on-write copy of it and the tasks carry only what
changes (the parts removed so far), so nothing large is pickled. Results come back in task
order whatever the order they finish in, which keeps every result identical to the serial
run. A task's exception is raised in the caller as it was raised in the worker; a worker that
dies makes a :class:`~glare.errors.WorkerError`, never a hang; the pool is shut down (and its
processes joined) when the ``with`` block ends, however it ends.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from .errors import InputError, WorkerError

__all__ = ["WorkerPool", "resolve_workers"]

#: The object whose methods a worker process runs (its copy, set by the fork).
_TARGET: Any = None
_IN_WORKER = False


def resolve_workers(workers: int | None = None) -> int:
    """The number of worker processes for `workers` (see the module docstring).

    Raises
    ------
    InputError
        If `workers` or ``GLARE_WORKERS`` is not a whole number >= 1.
    """
    if _IN_WORKER:
        return 1
    if workers is None:
        text = os.environ.get("GLARE_WORKERS", "").strip()
        if not text:
            return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
        try:
            workers = int(text)
        except ValueError:
            raise InputError(f"GLARE_WORKERS must be a whole number >= 1, got {text!r}; unset it for every core") \
                from None
        source = "GLARE_WORKERS"
    else:
        source = "workers"
    if isinstance(workers, bool) or int(workers) != workers or workers < 1:
        raise InputError(f"{source} must be a whole number >= 1 (1 runs serially), got {workers!r}")
    return int(workers)


def _init_worker(target) -> None:
    global _IN_WORKER, _TARGET
    _IN_WORKER = True
    _TARGET = target


def _call(method: str, args: tuple):
    return getattr(_TARGET, method)(*args)


class WorkerPool:
    """`workers` forked processes that run methods of `target` (a copy made at the fork).

    Parameters
    ----------
    target : object
        What the tasks call methods of; the workers fork from the parent's state as it is
        when the pool is made.
    workers : int
        At least 2 (callers run serially themselves with 1).
    stage : str
        Named in the error a dead worker makes ("planning", "validation").
    """

    def __init__(self, target, workers: int, *, stage: str) -> None:
        self.stage = stage
        self.workers = int(workers)
        # Fork: the workers inherit `target` (a fork copies the initializer's arguments, it
        # does not pickle them) and the world it built, and know they are workers.
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("fork"),
                                         initializer=_init_worker, initargs=(target,))

    def map(self, method: str, tasks: Iterable[Sequence]) -> list:
        """``[target.method(*task) for task in tasks]``, run by the workers, in task order."""
        futures = [self._pool.submit(_call, method, tuple(task)) for task in tasks]
        try:
            return [f.result() for f in futures]
        except BrokenProcessPool as exc:
            raise WorkerError(f"a worker process of {self.stage} died ({exc}); run again with --workers 1 (or "
                              "GLARE_WORKERS=1), or with fewer workers if memory ran out") from None
        finally:
            for f in futures:
                f.cancel()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
