"""Worker processes for the stages that split into independent pieces of work.

``workers`` everywhere means: None for the default (``GLARE_WORKERS`` when set, else every
core), 1 for serial (no pool, no fork), N for N processes. Inside a worker it is always 1, so
a stage called from another stage's worker never forks again.

The pool forks after the caller built what every task reads (the collision world, the grasp
checker): each worker owns a copy-on-write copy of it and the tasks carry only what changes
(the parts removed so far), so nothing large is pickled. A task goes to the worker its key
names (a part's tries always to the same worker), so the caches a worker builds for a part
(swept volumes, hand solids, what blocked a grasp) serve that part's next tries as they do in
one process. Results come back in task order, which keeps every result identical to the
serial run. A caller may hand tasks out (:meth:`WorkerPool.submit`) and work itself before
it collects them (relation extraction: the parent builds the collision world meanwhile). A
task's exception is raised in the caller as it was raised in the worker; a worker that dies
makes a :class:`~glare.errors.WorkerError`, never a hang; the workers are stopped and
joined when the ``with`` block ends, however it ends.
"""

from __future__ import annotations

import multiprocessing
import os
import traceback
from collections.abc import Sequence

from .errors import InputError, WorkerError

__all__ = ["WorkerPool", "resolve_workers"]

_IN_WORKER = False
#: Below this many parts the default (None) is serial: forking the workers and handing each
#: the plan costs some 0.3 s, more than a small assembly's plan gains from a second core.
SERIAL_BELOW_PARTS = 30


def resolve_workers(workers: int | None = None, parts: int | None = None) -> int:
    """The number of worker processes for `workers` (see the module docstring); with the
    default (None, no ``GLARE_WORKERS``) 1 for fewer than :data:`SERIAL_BELOW_PARTS` `parts`.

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
            if parts is not None and parts < SERIAL_BELOW_PARTS:
                return 1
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


def _serve(target, conn, inherited) -> None:
    """A worker's loop: ``(method, [args...])`` in, ``("ok", [results...])`` or ``("error",
    exception, traceback text)`` out, until None or the parent's end closes.

    `inherited` are the parent's ends of the pipes (this worker's and those forked before
    it), which the fork copied: closed here, so that when the parent dies, however it dies,
    every worker reads the end of its pipe and exits instead of waiting forever."""
    global _IN_WORKER
    _IN_WORKER = True
    for end in inherited:
        end.close()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            break
        if message is None:
            break
        method, batch = message
        try:
            fn = getattr(target, method)
            conn.send(("ok", [fn(*args) for args in batch]))
        except BaseException as exc:  # noqa: BLE001 -- every failure goes back to the caller
            try:
                conn.send(("error", exc, traceback.format_exc()))
            except Exception:  # noqa: BLE001 -- an exception that does not pickle
                conn.send(("error", RuntimeError(repr(exc)), traceback.format_exc()))
    conn.close()


class WorkerPool:
    """`workers` forked processes that run methods of `target` (their copies, made at the fork).

    Parameters
    ----------
    target : object
        What the tasks call methods of, as it is when the pool is made.
    workers : int
        At least 2 (callers run serially themselves with 1).
    stage : str
        Named in the error a dead worker makes ("planning", "validation").
    """

    def __init__(self, target, workers: int, *, stage: str) -> None:
        self.stage = stage
        self.workers = int(workers)
        context = multiprocessing.get_context("fork")
        self._conns, self._procs = [], []
        try:
            for _ in range(self.workers):
                parent, child = context.Pipe()
                proc = context.Process(target=_serve, args=(target, child, [*self._conns, parent]), daemon=True)
                proc.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(proc)
        except BaseException:
            self.close()
            raise

    def map(self, method: str, tasks: Sequence[Sequence], keys: Sequence[int] | None = None) -> list:
        """``[target.method(*task) for task in tasks]``, run by the workers, in task order.

        `keys` (one whole number per task) send tasks of the same key to the same worker;
        None spreads them in turn."""
        return self.collect(self.submit(method, tasks, keys))

    def submit(self, method: str, tasks: Sequence[Sequence], keys: Sequence[int] | None = None) -> tuple:
        """Hand the tasks of :meth:`map` to the workers and return at once, so that the caller
        works meanwhile; :meth:`collect` of what this returns waits for the results. Nothing
        else may be handed to the pool in between."""
        tasks = [tuple(t) for t in tasks]
        keys = range(len(tasks)) if keys is None else keys
        where = [int(k) % self.workers for k in keys]
        batches = [[i for i, w in enumerate(where) if w == k] for k in range(self.workers)]
        busy = []
        try:
            for k, batch in enumerate(batches):
                if batch:
                    self._conns[k].send((method, [tasks[i] for i in batch]))
                    busy.append(k)
        except (EOFError, OSError, BrokenPipeError) as exc:
            self._died(exc)
        return len(tasks), batches, busy

    def collect(self, submitted: tuple) -> list:
        """The results of the tasks :meth:`submit` handed out, in task order."""
        count, batches, busy = submitted
        out: list = [None] * count
        failure = None
        try:
            for k in busy:
                reply = self._conns[k].recv()
                if reply[0] == "ok":
                    for i, result in zip(batches[k], reply[1]):
                        out[i] = result
                elif failure is None:
                    failure = reply
        except (EOFError, OSError, BrokenPipeError) as exc:
            self._died(exc)
        if failure is not None:
            exc = failure[1]
            exc.__cause__ = _RemoteTraceback(failure[2])
            raise exc
        return out

    def _died(self, exc: BaseException):
        self.close()
        raise WorkerError(f"a worker process of {self.stage} died ({type(exc).__name__}); run again with "
                          "--workers 1 (or GLARE_WORKERS=1), or with fewer workers if memory ran out") from None

    def broadcast(self, method: str, *args) -> None:
        """``target.method(*args)`` in every worker (state the next tasks need)."""
        self.map(method, [args] * self.workers, keys=range(self.workers))

    def close(self) -> None:
        """Stop and join the workers (a worker that does not stop within 10 s is killed)."""
        for conn in self._conns:
            try:
                conn.send(None)
            except (OSError, BrokenPipeError):
                pass
        for proc in self._procs:
            proc.join(timeout=10.0)
            if proc.is_alive():
                proc.kill()
                proc.join()
        for conn in self._conns:
            conn.close()
        self._conns, self._procs = [], []

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _RemoteTraceback(Exception):
    """The worker's traceback of an exception raised in it."""

    def __init__(self, text: str) -> None:
        super().__init__(text)

    def __str__(self) -> str:
        return "\n" + self.args[0]
