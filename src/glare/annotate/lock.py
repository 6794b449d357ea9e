"""One annotator process per relations file: a lock file beside it, holding the owner's pid.

Two annotators on one file would each journal and save their own edits, and the second
save would find the file changed under it. The lock tells the second one at start
instead. A lock whose process is gone (killed, machine rebooted) is stale and taken over.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

from ..errors import InputError

__all__ = ["AnnotatorLock", "lock_path"]


def lock_path(path: Path) -> Path:
    """The lock file of relations file `path`."""
    return path.with_name(path.name + ".lock")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, under another user
        return True
    return True


class AnnotatorLock:
    """The lock on one relations file, held while an annotator serves it.

    Parameters
    ----------
    path : path-like
        The relations file (the lock is ``<path>.lock``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> rel = pathlib.Path(tempfile.mkdtemp()) / "a.relations.json"
    >>> with AnnotatorLock(rel) as lock:
    ...     lock_path(rel).exists()
    True
    >>> lock_path(rel).exists()
    False
    """

    def __init__(self, path) -> None:
        self.path = lock_path(Path(path).resolve())
        self.note: str | None = None
        self._held = False

    def acquire(self) -> "AnnotatorLock":
        """Take the lock; :attr:`note` says when a stale one was taken over.

        Raises
        ------
        InputError
            When another live annotator holds it (or one on another machine, whose pid
            cannot be checked); the message says how to reach or stop it.
        """
        owner = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.strftime("%Y-%m-%d %H:%M:%S")}
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                self._refuse_or_clear()
                continue
            except OSError as exc:
                raise InputError(f"cannot create the lock {self.path} ({exc.strerror}); open a relations file "
                                 "in a folder you can write (--relations)") from None
            with os.fdopen(fd, "w", encoding="utf-8") as handle:
                json.dump(owner, handle)
            self._held = True
            return self
        raise InputError(f"another annotator keeps creating {self.path}; stop it first")

    def _refuse_or_clear(self) -> None:
        try:
            held = json.loads(self.path.read_text(encoding="utf-8"))
            pid, host = int(held["pid"]), str(held.get("host", ""))
        except FileNotFoundError:
            return  # released meanwhile: try again
        except (ValueError, KeyError, TypeError):
            # Torn by a crash while it was written: nobody can own it.
            self.note = f"removed an unreadable lock file {self.path.name}"
            self.path.unlink(missing_ok=True)
            return
        relations = self.path.name.removesuffix(".lock")
        if host != socket.gethostname():
            raise InputError(
                f"{relations} is locked by an annotator on {host!r} (pid {pid}, since {held.get('started')}); "
                f"stop it, or delete {self.path} if it no longer runs"
            )
        if _alive(pid):
            raise InputError(
                f"another annotator (pid {pid}, since {held.get('started')}) is editing {relations}; use its page, "
                f"or stop it first (kill {pid}). Two annotators on one file would overwrite each other's edits"
            )
        self.note = (f"took over the lock of annotator pid {pid} (since {held.get('started')}), which no longer runs; "
                     "its unsaved edits are in the journal")
        self.path.unlink(missing_ok=True)

    def release(self) -> None:
        """Remove the lock file, if this object holds it."""
        if self._held:
            self.path.unlink(missing_ok=True)
            self._held = False

    def __enter__(self) -> "AnnotatorLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
