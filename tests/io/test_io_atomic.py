import os
import stat

import pytest

from glare.io import atomic_write_bytes, atomic_write_text


def test_replaces_whole_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "sub" / "a.json"
    atomic_write_text(path, "first")
    atomic_write_text(path, "second")
    assert path.read_text() == "second"
    assert [p.name for p in path.parent.iterdir()] == ["a.json"]


def test_new_file_is_readable_by_others_and_an_old_one_keeps_its_mode(tmp_path):
    path = atomic_write_bytes(tmp_path / "m.glb", b"\x00\x01")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    path.chmod(0o600)
    atomic_write_bytes(path, b"\x02")
    assert stat.S_IMODE(path.stat().st_mode) == 0o600 and path.read_bytes() == b"\x02"


def test_a_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    path = atomic_write_text(tmp_path / "r.json", "kept")

    def broken(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(path, "lost")
    assert path.read_text() == "kept" and [p.name for p in tmp_path.iterdir()] == ["r.json"]
