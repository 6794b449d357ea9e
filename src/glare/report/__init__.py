"""Pictures and reports of plans, benchmark runs, and directional blocking graphs.

- :func:`render`: headless software rendering of an assembly to an ``(h, w, 3)`` image.
- :func:`write_plan_report`: assembled/exploded views, step images, GIF and ``index.html``.
- :mod:`glare.report.benchmark`: ``glare bench`` (isolated runs, resume, Ray).
- :mod:`glare.report.statistics`: paper-style tables and figures, ``glare compare``.
- :func:`blocking_graphs`: directional blocking graphs in FreeCAD-APLAN's format.
"""

from .blocking import blocking_graphs, score_blocking, write_blocking_graphs
from .plan_report import write_plan_report
from .render import Camera, fit_camera, render

__all__ = ["render", "fit_camera", "Camera", "write_plan_report", "blocking_graphs", "score_blocking",
           "write_blocking_graphs"]
