"""Pictures and reports of plans.

- :func:`render`: headless software rendering of an assembly to an ``(h, w, 3)`` image.
- :func:`write_plan_report`: assembled/exploded views, step images, GIF and ``index.html``.
"""

from .plan_report import write_plan_report
from .render import Camera, fit_camera, render

__all__ = ["render", "fit_camera", "Camera", "write_plan_report"]
