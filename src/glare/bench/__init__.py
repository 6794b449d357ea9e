"""``glare bench`` and ``glare compare``: every assembly of a folder through the pipeline, one process each.

- :mod:`~glare.bench.discovery`: which assemblies a folder holds (:func:`discover`).
- :mod:`~glare.bench.case`: one assembly through :func:`glare.pipeline.run` to a record (:func:`run_case`).
- :mod:`~glare.bench.isolation`: that in a child process with a timeout and a memory limit.
- :mod:`~glare.bench.harness`: a whole run, resumable, locally or on Ray (:func:`run`).
- :mod:`~glare.bench.statistics`: paper-style tables and figures, ``report.md``/``report.html``.
"""

from .case import BenchOptions, run_case
from .discovery import MESH_SUFFIXES, STEP_SUFFIXES, Case, case_filename, discover, discover_all
from .harness import RESULTS, read_results, run
from .isolation import run_isolated

__all__ = [
    "Case", "BenchOptions", "discover", "discover_all", "run_case", "run_isolated", "run", "read_results",
    "case_filename", "RESULTS", "STEP_SUFFIXES", "MESH_SUFFIXES",
]
