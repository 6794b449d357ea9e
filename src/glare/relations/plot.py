"""A picture of an assembly with its relation regions (matplotlib, no display needed).

Colours follow the paper: congruent blue, concentric teal, screwed green. Parts are drawn
as light translucent meshes; congruent regions as their overlap polygons, axial regions
as the common cylinder over the axial overlap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.assembly import Assembly
from ..model.relation import RelationalModel, RelationType
from .brep import plane_frame

__all__ = ["COLOURS", "draw_relations"]

COLOURS = {
    RelationType.CONGRUENT: "#1f5fd6",
    RelationType.CONCENTRIC: "#12a4a4",
    RelationType.SCREWED: "#2ca02c",
}

#: Triangles drawn per part at most; more only slow matplotlib down without showing more.
_MAX_TRIANGLES = 4000


def _cylinder_quads(origin, axis, radius, interval, segments=24) -> np.ndarray:
    """(segments, 4, 3) float: quads of the cylinder round `axis` over `interval`."""
    u, v = plane_frame(axis)
    angles = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    ring = np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v
    lo, hi = origin + axis * interval[0], origin + axis * interval[1]
    bottom, top = lo + radius * ring, hi + radius * ring
    return np.stack([bottom[:-1], bottom[1:], top[1:], top[:-1]], axis=1)


def draw_relations(assembly: Assembly, model: RelationalModel, path, *, title: str | None = None,
                   dpi: int = 150) -> Path:
    """Write a PNG of `assembly` with the regions of `model` coloured by relation type.

    Parameters
    ----------
    assembly : Assembly
    model : RelationalModel
        Relations whose parts are not in `assembly` are skipped.
    path : str or Path
        Output PNG.
    title : str or None
        Defaults to the assembly name and the relation counts.

    Returns
    -------
    Path
        The written file.
    """
    # A bare Figure renders with Agg and leaves pyplot's global state (and backend) alone.
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    path = Path(path)
    fig = Figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    rng = np.random.default_rng(0)
    for part in assembly.parts:
        tris = part.triangles
        if len(tris) > _MAX_TRIANGLES:
            tris = tris[np.sort(rng.choice(len(tris), _MAX_TRIANGLES, replace=False))]
        ax.add_collection3d(Poly3DCollection(part.vertices[tris], facecolor="#bbbbbb", edgecolor="none", alpha=0.12))
    for r in model.relations:
        if r.parts[0] not in assembly or r.parts[1] not in assembly or r.region is None:
            continue
        colour = COLOURS[r.type]
        if r.type is RelationType.CONGRUENT and r.region.polygon is not None:
            shapes = [r.region.polygon]
        elif r.is_axial and r.region.interval is not None and np.isfinite(r.region.radius):
            shapes = list(_cylinder_quads(r.origin, r.direction, r.region.radius, r.region.interval))
        else:
            continue
        # Contact planes are large and would hide the axial regions behind them.
        alpha = 0.45 if r.type is RelationType.CONGRUENT else 0.9
        ax.add_collection3d(Poly3DCollection(shapes, facecolor=colour, edgecolor=colour, linewidths=0.3, alpha=alpha))
    lo, hi = assembly.bounds
    centre, half = (lo + hi) / 2.0, max(float(np.max(hi - lo)) / 2.0, 1e-9)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel(f"x [{assembly.units}]")
    ax.set_ylabel(f"y [{assembly.units}]")
    ax.set_zlabel(f"z [{assembly.units}]")
    counts = model.counts()
    ax.legend(handles=[Patch(color=COLOURS[t], label=f"{t.value} ({counts[t.value]})") for t in RelationType],
              loc="upper left")
    ax.set_title(title or f"{assembly.name}: {len(model)} relations")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path
