"""Exact boolean sweeps: the overlap volume of a moving part with a part in place, along a step.

The rule (see :mod:`glare.verify` for the reasons): at every sampled position ``t`` of the
travel, with ``O_t = (M + t d) ∩ Q`` and ``gain = vol(O_t) - vol(M ∩ Q)``,

* ``gain <= allowance``, with ``allowance = depth × min(area_M(d), area_Q(d))``, and
* ``2 gain / S(O_t) <= depth``: the gain, spread over the overlap's surface ``S(O_t)`` (both
  sides of a thin layer), is no deeper than ``depth``. The first bound alone lets a thin bar
  pass through another: two 4 mm links crossing overlap by 64 mm³ at most, which is below
  ``depth`` times a link's whole silhouette, yet the overlap is a 4 mm cube. Slivers of
  two tessellations of one fit, however long, stay as thin as the facets' sag.

``depth`` is ``verify_depth_share`` of the ISO 2768 deviation for the smaller part's
diagonal, plus the caller's ``interference``; ``area_X(d)`` is X's projected area along ``d``.
Pairs that overlap deeply at rest are judged under two readings of that overlap (a pocket
in Q, or M cut to fit) and only where both agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np

from ..tolerances import Tolerances
from .solids import Solid, frame

__all__ = ["PairVerdict", "BooleanSweep"]

#: An intersection volume below -this share of the allowance is no rounding error: one of
#: the meshes intersects itself, and no boolean on it can be trusted.
_NEGATIVE = 1e-3

#: Share of the allowance below which a gain in overlap is rounding in the boolean kernel
#: (faces that slide on each other leave slivers of about 1e-9 of the parts' volume).
_ROUNDING = 1e-3

#: The deepest a volume g can be spread over its own surface S, 2 g / S, is at most this
#: times g^(1/3): S >= (36π g²)^(1/3) for any solid.
_ISOPERIMETRIC = 2.0 / (36.0 * np.pi) ** (1.0 / 3.0)

#: Above this many positions, first ask whether the prism of the moving part's silhouette
#: over the whole stretch meets more of the obstacle than the allowance (one boolean).
_PRISM_STEPS = 8

@dataclass(frozen=True, slots=True)
class PairVerdict:
    """What the sweep of one moving part against one part in place found.

    Attributes
    ----------
    kind : str
        ``clear``, ``collision`` or ``unjudged``.
    detail : str
        Evidence in words, with volumes and travel in model units.
    positions : int
        Booleans evaluated.
    deep : bool
        The pair overlaps deeply at rest.
    """

    kind: str
    detail: str = ""
    positions: int = 0
    deep: bool = False


class BooleanSweep:
    """Sweeps of one assembly's solids, with rest overlaps and carved solids cached per pair.

    Parameters
    ----------
    tolerances : Tolerances
    mm : float
        Millimetres per model unit (the ISO tables are in mm).
    interference : float
        Extra depth (model units) added to the allowance, as given to the planner.
    units : str
        For messages.
    """

    def __init__(self, tolerances: Tolerances, mm: float, interference: float = 0.0, units: str = "mm") -> None:
        self.tolerances = tolerances
        self.mm = mm
        self.interference = float(interference)
        self.units = units
        self._rest: dict[frozenset, float] = {}
        self._carved: dict[tuple[str, str], manifold3d.Manifold] = {}
        self._shadow: tuple | None = None
        self.positions = 0
        self.prisms = 0

    def depth_of(self, diagonal: float) -> float:
        """Allowed new penetration depth (model units) for a part of this diagonal."""
        deviation = self.tolerances.linear(diagonal * self.mm) / self.mm
        return self.tolerances.verify_depth_share * deviation + self.interference

    def depth(self, a: Solid, b: Solid) -> float:
        """Allowed new penetration depth (model units) for the pair: of the smaller part."""
        return self.depth_of(min(a.diagonal, b.diagonal))

    def rest_overlap(self, a: Solid, b: Solid) -> float:
        """Volume the two share at the assembled pose (exact, cached)."""
        key = frozenset((a.name, b.name))
        if key not in self._rest:
            apart = np.any(a.lo > b.hi) or np.any(b.lo > a.hi)
            self._rest[key] = 0.0 if apart else (a.manifold ^ b.manifold).volume()
        return self._rest[key]

    def _minus(self, a: Solid, b: Solid) -> manifold3d.Manifold:
        """`a` without what it shares with `b` at rest (cached)."""
        key = (a.name, b.name)
        if key not in self._carved:
            self._carved[key] = a.manifold - b.manifold
        return self._carved[key]

    def judge(self, m: Solid, q: Solid, d: np.ndarray, t_start: float, t_stop: float) -> PairVerdict:
        """Sweep `m` along the unit `d` from ``max(0, t_start)`` to `t_stop` against `q` in place.

        `t_start` and `t_stop` are where the two parts' spans along `d` and their boxes begin
        and stop overlapping: outside them the parts cannot meet. Positions are `t_start`
        (or 0), then every ``step`` up to and including `t_stop`.
        """
        rest = self.rest_overlap(m, q)
        depth = self.depth(m, q)
        allowance = depth * min(m.projected_area(d), q.projected_area(d))
        if rest < -_NEGATIVE * allowance:
            return PairVerdict("unjudged", f"the boolean kernel found a negative overlap at rest ({rest:.4g} "
                                           f"{self.units}³): a mesh intersects itself")
        rest = max(rest, 0.0)
        step = max(self.tolerances.verify_step_share * min(m.thickness(d), q.thickness(d)), depth)
        smaller = min(m.volume, q.volume)
        if rest > self.tolerances.verify_deep_share * smaller:
            return self._judge_deep(m, q, d, t_start, t_stop, rest / smaller, allowance, step)
        u = self.units
        t, n = max(0.0, t_start), 0
        obstacle = self._clipped(m, q, d, t, t_stop, step)
        if (t_stop - t) > _PRISM_STEPS * step:
            # Everything M can reach on this stretch lies in the prism its silhouette sweeps,
            # so no position gains more than Q has there beyond the rest overlap. A gain g
            # spreads over at least (36π g²)^(1/3) of surface (the isoperimetric inequality),
            # so it is no deeper than _ISOPERIMETRIC g^(1/3): below both bounds, no position
            # can break either rule. (More material there proves nothing: step through.)
            self.prisms += 1
            reach = (self._prism(m, d, t, t_stop) ^ obstacle).volume()
            harmless = max(_ROUNDING * allowance, min(allowance, (depth / _ISOPERIMETRIC) ** 3))
            if reach <= rest + harmless:
                self.positions += 1
                return PairVerdict("clear", positions=1)
        while True:
            moved = m.manifold.translate(tuple(t * d))
            common = moved ^ obstacle
            volume = common.volume()
            n += 1
            if volume < -_NEGATIVE * allowance:
                self.positions += n
                return PairVerdict("unjudged", f"the boolean kernel found a negative overlap ({volume:.4g} {u}³ "
                                               f"after {t:.4g} {u}): a mesh intersects itself", n)
            if volume > rest + allowance:
                self.positions += n
                return PairVerdict("collision", f"overlap {volume:.4g} {u}³ after {t:.4g} {u} > {rest:.4g} {u}³ at rest "
                                                f"+ allowance {allowance:.4g} {u}³", n)
            gain = volume - rest
            if gain > _ROUNDING * allowance and 2.0 * gain > depth * common.surface_area():
                self.positions += n
                return PairVerdict("collision", f"overlap {volume:.4g} {u}³ after {t:.4g} {u}: {gain:.4g} {u}³ more than "
                                                f"at rest, {2.0 * gain / common.surface_area():.4g} {u} deep over its "
                                                f"surface > {depth:.4g} {u}", n)
            if t >= t_stop:
                break
            t = min(t + step, t_stop)
        self.positions += n
        return PairVerdict("clear", positions=n)

    def _prism(self, m: Solid, d: np.ndarray, t0: float, t1: float) -> manifold3d.Manifold:
        """The prism that `m`'s silhouette along `d` sweeps from travel `t0` to `t1`, grown by a
        hair (rounding in the 2-D kernel must not shrink it)."""
        key = (m.name, tuple(d))
        axes = np.vstack([frame(d), d])  # rows u, v, d: a rotation (u × v = d)
        if self._shadow is None or self._shadow[0] != key:
            rotate = np.hstack([axes, np.zeros((3, 1))])
            outline = m.manifold.transform(rotate).project()
            pad = 1e-6 * m.diagonal + 1e-9
            self._shadow = (key, outline.offset(pad, manifold3d.JoinType.Miter))
        lo, hi = m.span(d)
        z0, z1 = lo + t0, hi + t1
        prism = manifold3d.Manifold.extrude(self._shadow[1], z1 - z0).translate((0.0, 0.0, z0))
        return prism.transform(np.hstack([axes.T, np.zeros((3, 1))]))

    @staticmethod
    def _clipped(m: Solid, q: Solid, d: np.ndarray, t0: float, t1: float, step: float) -> manifold3d.Manifold:
        """`q` cut to the box that `m` sweeps from `t0` to `t1`: the same overlap at every
        position between, with fewer triangles for each boolean (one boolean to make)."""
        if (t1 - t0) < 4.0 * step or q.manifold.num_tri() < 2 * m.manifold.num_tri():
            return q.manifold
        lo = np.minimum(m.lo + t0 * d, m.lo + t1 * d)
        hi = np.maximum(m.hi + t0 * d, m.hi + t1 * d)
        pad = 1e-3 * float(np.linalg.norm(hi - lo)) + 1e-9
        box = manifold3d.Manifold.cube(tuple(hi - lo + 2 * pad)).translate(tuple(lo - pad))
        return q.manifold ^ box

    def _judge_deep(self, m: Solid, q: Solid, d: np.ndarray, t_start: float, t_stop: float, share: float,
                    allowance: float, step: float) -> PairVerdict:
        """Two readings of a deep rest overlap: `q` has a pocket where `m` sits (``q - m``), or
        `m` is cut where it meets `q` (``m - q``). A motion collides when it enters the
        material of the carved part under both readings; one reading only: unjudged."""
        pocket, cut = self._minus(q, m), self._minus(m, q)
        found: dict[str, tuple[float, float]] = {}
        t, n = max(0.0, t_start), 0
        while len(found) < 2:
            offset = tuple(t * d)
            if "pocket" not in found:
                volume = (m.manifold.translate(offset) ^ pocket).volume()
                if volume > allowance:
                    found["pocket"] = (t, volume)
            if "cut" not in found:
                volume = (cut.translate(offset) ^ q.manifold).volume()
                if volume > allowance:
                    found["cut"] = (t, volume)
            n += 1
            if t >= t_stop:
                break
            t = min(t + step, t_stop)
        self.positions += n
        u = self.units
        head = f"overlaps {100 * share:.1f} % of the smaller part at rest"
        pocket_text = (f"if {q.name} has a pocket where {m.name} sits, overlap {found['pocket'][1]:.4g} {u}³ after "
                       f"{found['pocket'][0]:.4g} {u}" if "pocket" in found else
                       f"if {q.name} has a pocket where {m.name} sits, no collision")
        cut_text = (f"if {m.name} is cut where it meets {q.name}, overlap {found['cut'][1]:.4g} {u}³ after "
                    f"{found['cut'][0]:.4g} {u}" if "cut" in found else
                    f"if {m.name} is cut where it meets {q.name}, no collision")
        detail = f"{head}; {pocket_text}; {cut_text} (allowance {allowance:.4g} {u}³)"
        if len(found) == 2:
            return PairVerdict("collision", detail, n, deep=True)
        if found:
            return PairVerdict("unjudged", detail, n, deep=True)
        return PairVerdict("clear", detail, n, deep=True)
