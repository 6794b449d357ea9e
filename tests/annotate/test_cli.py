"""``glare annotate``: prints its 127.0.0.1 URL, serves, and stops cleanly on Ctrl+C or kill."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

from glare.cli import main

from .helpers import call


def test_glare_annotate_serves_an_example_and_extracts_missing_relations(tmp_path, monkeypatch, capsys):
    cmd = [sys.executable, "-c", "import sys; from glare.cli import main; sys.exit(main())",
           "annotate", "example:stack", "--port", "0"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={"COLUMNS": "200", "PATH": "/usr/bin:/bin"})
    try:
        lines = []
        deadline = time.monotonic() + 60
        url = None
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            found = re.search(r"http://127\.0\.0\.1:\d+/", line)
            url = found.group(0) if found else None
        assert url, "".join(lines)
        status, state, _ = call(url, "GET", "/api/state")
        assert status == 200 and state["assembly"]["parts"] == ["bottom", "middle", "top"]
        assert state["file"].endswith("stack.relations.json")
        assert len(state["relations"]) >= 2  # extracted, since no relations file existed

        # A second annotator on the same file is refused at start, naming the first.
        monkeypatch.chdir(tmp_path)
        assert main(["annotate", "example:stack", "--port", "0"]) == 2
        err = " ".join(capsys.readouterr().err.split())
        assert f"another annotator (pid {proc.pid}" in err, err

        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=20)
        assert proc.returncode == 0, out
        assert "stopped" in out
        assert not (tmp_path / "stack.relations.json.lock").exists()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_glare_annotate_reports_a_broken_relations_file(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{nope")
    assert main(["annotate", "example:stack", "--relations", str(bad), "--port", "0"]) == 2
    err = " ".join(capsys.readouterr().err.split())  # rich wraps long lines
    assert "not valid JSON" in err and "Traceback" not in err
