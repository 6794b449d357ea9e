"""One annotator process per relations file: a second one is refused at start, a stale lock taken over."""

from __future__ import annotations

import json
import socket
import subprocess
import sys

import pytest

from glare.annotate import AnnotatorLock, lock_path
from glare.errors import InputError


def _write_lock(path, pid):
    lock_path(path).write_text(json.dumps({"pid": pid, "host": socket.gethostname(), "started": "then"}))


def test_a_second_annotator_on_the_same_file_is_refused(relations_file):
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        _write_lock(relations_file, other.pid)
        with pytest.raises(InputError, match=f"another annotator \\(pid {other.pid}.*kill {other.pid}"):
            AnnotatorLock(relations_file).acquire()
        assert json.loads(lock_path(relations_file).read_text())["pid"] == other.pid  # left alone
    finally:
        other.kill()
        other.wait()


def test_a_stale_lock_is_taken_over_and_released(relations_file):
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    _write_lock(relations_file, gone.pid)
    lock = AnnotatorLock(relations_file).acquire()
    try:
        assert f"pid {gone.pid}" in lock.note and "no longer runs" in lock.note
        with pytest.raises(InputError, match="another annotator"):
            AnnotatorLock(relations_file).acquire()  # now held by this process
    finally:
        lock.release()
    assert not lock_path(relations_file).exists()


def test_a_torn_lock_file_is_removed(relations_file):
    lock_path(relations_file).write_text('{"pid": ')
    with AnnotatorLock(relations_file) as lock:
        assert "unreadable" in lock.note


def test_a_lock_from_another_machine_is_refused_with_how_to_clear_it(relations_file):
    lock_path(relations_file).write_text(json.dumps({"pid": 1, "host": "elsewhere", "started": "then"}))
    with pytest.raises(InputError, match="'elsewhere'.*delete"):
        AnnotatorLock(relations_file).acquire()
