"""What every bench script records beside its numbers: the command, the commit, the machine."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

__all__ = ["git_commit", "cpu", "provenance"]


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def cpu() -> str:
    """The CPU model and core count, e.g. ``Intel Xeon ... x2``."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip() + f" x{os.cpu_count()}"
    except OSError:
        pass
    return (platform.processor() or platform.machine()) + f" x{os.cpu_count()}"


def provenance() -> dict:
    """Command, commit, CPU and load average, for a bench script's JSON."""
    return {"command": " ".join([sys.executable] + sys.argv), "commit": git_commit(), "cpu": cpu(),
            "load": os.getloadavg()}
