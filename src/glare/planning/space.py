"""Relative disassembly space W_r of a part and its symbolic DoF state (paper algorithm 1).

A part's relations to the parts still in place restrict the translations it may try:

* ``congruent`` with contact normal ``n`` (pointing into the part, see
  :meth:`~glare.model.Relation.direction_for`) keeps the half-space ``d·n ≥ −ε``
  (``ε = tolerances.halfspace_eps``): the part may lift off or slide, never push in.
* ``concentric`` with axis ``a`` keeps the line ``d = ±a``.
* ``screwed`` with axis ``a`` allows no translation before a twist. After the twist it acts
  like a concentric relation, outward only: ``d = +a`` with ``a`` oriented the way the part
  leaves.

The space is the intersection of these constraints, computed exactly as a polyhedral cone:
axes and pairs of opposite contact normals give equality rows, the other normals give
inequality rows, and a small LP (maximise ``s`` subject to ``N·d ≥ s``) decides whether the
cone has an interior. When it has none, the rows that are implicit equalities are found with
one LP each and moved to the equality set, until the cone is full-dimensional in a subspace
of dimension 0–3. Sampling then only fills that subspace, and the LP's centre direction is
always among the samples, so sampling never turns a movable part into a fixed one.

Symbolic DoF semantics (``sdof``; connection cost ``free < agpp < fits < rot < lin < fix``)
-----------------------------------------------------------------------------------------
The paper names the states (after Mosemann 2000) but does not define them for translations;
we define them by the dimension of W_r:

``free``
    No relation to any part still in place: every direction is allowed.
``agpp``
    "Against a plane": W_r is a half-space, i.e. every contact normal is the same (a part
    resting on one or more coplanar faces).
``fits``
    W_r has more than one dimension but is narrower than a half-space: a full-dimensional
    cone (a part in a corner or a V) or a planar fan (a part sliding between parallel faces).
``rot``
    The part is screwed: it must be twisted about its thread axis first; after the twist
    W_r is the outward thread axis (intersected with its other constraints) and not empty.
``lin``
    W_r is one line or one ray: a pin in a hole, a key in a channel.
``fix``
    W_r is empty: no translation is allowed by the relations (also a screwed part whose
    outward axis the other relations block, and one screwed on more than one thread axis: a
    plate held by four screws turns about none of them, so the screws go first).

Relations are hints. The planner tries W_r first and only then falls back to the whole
sphere, so a wrong relation costs time, not correctness; the collision test always decides.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog

from ..model.plan import SDof
from ..model.relation import RelationType
from ..tolerances import TOLERANCES, Tolerances

__all__ = ["Constraints", "RelativeSpace", "constraints_for", "relative_space", "fibonacci_sphere", "WORLD_AXES"]

#: The six world axes; CAD assemblies are usually modelled along them, so they are always tried.
WORLD_AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


def fibonacci_sphere(n: int) -> np.ndarray:
    """Nearly uniform unit directions on the sphere (Fibonacci lattice).

    Parameters
    ----------
    n : int
        Number of directions, >= 1.

    Returns
    -------
    (n, 3) float
        Unit vectors.

    Examples
    --------
    >>> d = fibonacci_sphere(100)
    >>> d.shape, bool(np.allclose(np.linalg.norm(d, axis=1), 1.0))
    ((100, 3), True)
    """
    i = np.arange(n, dtype=np.float64) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


@dataclass(frozen=True, slots=True)
class Constraints:
    """The translational constraints one part's relations impose.

    Attributes
    ----------
    normals : (m, 3) float
        Congruent contact normals pointing into the part: ``d·n ≥ −ε``.
    axes : (p, 3) float
        Concentric axes: ``d = ±a``.
    screw_axes : (q, 3) float
        Screwed axes oriented the way the part leaves: after a twist ``d = +a``.
    screwed_with : tuple of str
        Parts the part is screwed to (they need a twist first).
    screw_origins : (q, 3) float
        A point on each screwed axis, in the assembly's frame and units.
    """

    normals: np.ndarray
    axes: np.ndarray
    screw_axes: np.ndarray
    screwed_with: tuple[str, ...] = ()
    screw_origins: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def empty(self) -> bool:
        return len(self.normals) == 0 and len(self.axes) == 0 and len(self.screw_axes) == 0


def constraints_for(part: str, relations) -> Constraints:
    """Collect the constraints the `relations` of `part` impose on its translation.

    Parameters
    ----------
    part : str
    relations : iterable of Relation
        Relations of `part` with parts still in place (others are ignored).
    """
    normals, axes, screw_axes, screwed, screw_origins = [], [], [], [], []
    for r in relations:
        if part not in r.parts:
            continue
        d = r.direction_for(part)
        if r.type is RelationType.CONGRUENT:
            normals.append(d)
        elif r.type is RelationType.CONCENTRIC:
            axes.append(d)
        else:
            screw_axes.append(d)
            screw_origins.append(r.origin)
            screwed.append(r.other(part))
    as3 = lambda rows: np.array(rows, dtype=np.float64).reshape(-1, 3)  # noqa: E731
    return Constraints(as3(normals), as3(axes), as3(screw_axes), tuple(sorted(set(screwed))), as3(screw_origins))


def _one_line(axes: np.ndarray, origins: np.ndarray, cos_tol: float, offset: float) -> bool:
    """Whether the thread axes `axes` (q, 3, unit) through `origins` (q, 3) are one line:
    parallel within the angle and no farther apart than `offset` (assembly units)."""
    a = axes[0]
    if np.any(np.abs(axes @ a) < cos_tol):
        return False
    apart = np.cross(origins - origins[0], a)
    return bool(np.all(np.linalg.norm(apart, axis=1) <= offset))


@dataclass(frozen=True, slots=True)
class RelativeSpace:
    """W_r of one part in one assembly state.

    Attributes
    ----------
    part : str
    sdof : SDof
    dimension : int
        0 (empty) to 3 (a cone with an interior).
    directions : (k, 3) float
        Unit feasible directions: the sampled lattice inside W_r plus the injected special
        directions (constraint axes and normals, cone edges, world axes, the LP centre).
        Empty when W_r is empty.
    special : (k,) bool
        True for directions the constraints make special (injected, not from the lattice).
    twist : bool
        The part must be twisted before it can translate (it is screwed); `directions`
        are those after the twist.
    locked : bool
        The part is screwed on more than one thread line: it turns about none of them, so
        no direction takes it out (not even the planner's whole-sphere fallback, which cannot
        see threads) until its fasteners have gone.
    """

    part: str
    sdof: SDof
    dimension: int
    directions: np.ndarray
    special: np.ndarray
    twist: bool = False
    locked: bool = False


def _unit_rows(rows: np.ndarray, zero: float) -> np.ndarray:
    rows = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
    norms = np.linalg.norm(rows, axis=1)
    keep = norms > zero
    return rows[keep] / norms[keep, None]


def _dedupe(rows: np.ndarray, cos_tol: float) -> np.ndarray:
    """Drop rows within the angle whose cosine is `cos_tol` of an earlier row (keeps order)."""
    kept: list[np.ndarray] = []
    for row in rows:
        if not kept or np.max(np.asarray(kept) @ row) < cos_tol:
            kept.append(row)
    return np.asarray(kept).reshape(-1, 3)


def _null_basis(eq_rows: np.ndarray, sin_tol: float) -> np.ndarray:
    """Orthonormal basis (3, k) of the directions orthogonal to every row (within tolerance)."""
    if len(eq_rows) == 0:
        return np.eye(3)
    _, s, vt = np.linalg.svd(eq_rows, full_matrices=True)
    rank = int(np.sum(s > sin_tol * max(1.0, float(s[0]))))
    return vt[rank:].T.copy()


def _lp_max(objective: np.ndarray, a_ub: np.ndarray, b_ub: np.ndarray, bounds) -> tuple[float, np.ndarray]:
    result = linprog(-objective, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if result.status != 0:
        return -np.inf, np.zeros(len(objective))
    return float(-result.fun), np.asarray(result.x)


def _reduce_cone(normals: np.ndarray, eq_rows: np.ndarray, tolerances: Tolerances):
    """Find the subspace in which ``{d: normals·d ≥ 0} ∩ {eq_rows·d = 0}`` has an interior.

    Returns
    -------
    basis : (3, k) float
        Orthonormal; ``k`` is the dimension of the cone (0 when it is ``{0}``).
    inequalities : (m', 3) float
        The normals that are not implicit equalities.
    centre : (3,) float or None
        A unit direction strictly inside the cone (within its subspace); None when k == 0.
    """
    sin_tol = np.sin(np.radians(tolerances.angle_deg))
    # An interior narrower than the angular tolerance is not an interior: CAD wobble.
    interior_tol = 0.5 * sin_tol
    eq = np.asarray(eq_rows, dtype=np.float64).reshape(-1, 3)
    ineq = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    while True:
        basis = _null_basis(eq, sin_tol)
        k = basis.shape[1]
        if k == 0:
            return basis, ineq, None
        if len(ineq) == 0:
            return basis, ineq, basis[:, 0]
        reduced = ineq @ basis  # (m, k)
        # max s  s.t.  reduced·x ≥ s,  −1 ≤ x ≤ 1,  s ≤ 1   (variables x (k), s)
        a_ub = np.hstack([-reduced, np.ones((len(reduced), 1))])
        objective = np.zeros(k + 1)
        objective[-1] = 1.0
        s, x = _lp_max(objective, a_ub, np.zeros(len(reduced)), [(-1, 1)] * k + [(None, 1)])
        if s > interior_tol:
            centre = basis @ x[:k]
            return basis, ineq, centre / np.linalg.norm(centre)
        # No interior: the rows that can never be strictly positive are implicit equalities.
        implicit = np.zeros(len(reduced), dtype=bool)
        for i in range(len(reduced)):
            best, _ = _lp_max(reduced[i], -reduced, np.zeros(len(reduced)), [(-1, 1)] * k)
            implicit[i] = best <= interior_tol
        if not implicit.any():
            # Numerically degenerate: tighten to the single most constraining row.
            implicit[int(np.argmin(reduced @ x[:k]))] = True
        eq = np.vstack([eq, ineq[implicit]])
        ineq = ineq[~implicit]


def _feasible(directions: np.ndarray, basis: np.ndarray, ineq: np.ndarray, eps: float) -> np.ndarray:
    """Mask of `directions` inside the cone: in the subspace and on the right side of each row."""
    if basis.shape[1] == 0 or len(directions) == 0:
        return np.zeros(len(directions), dtype=bool)
    inside = np.ones(len(directions), dtype=bool)
    if basis.shape[1] < 3:
        residual = directions - (directions @ basis) @ basis.T
        inside &= np.linalg.norm(residual, axis=1) < 1e-6
    if len(ineq):
        inside &= np.all(directions @ ineq.T >= -eps, axis=1)
    return inside


def _candidates(basis: np.ndarray, ineq: np.ndarray, centre, special_in: np.ndarray, n_directions: int) -> tuple:
    """Lattice and injected directions in the cone's subspace, unfiltered."""
    k = basis.shape[1]
    special = [centre[None, :]] if centre is not None else []
    if k == 1:
        b = basis[:, 0]
        return np.zeros((0, 3)), np.vstack([b, -b])
    if k == 2:
        angles = np.linspace(0.0, 2 * np.pi, max(8, n_directions // 8), endpoint=False)
        lattice = np.outer(np.cos(angles), basis[:, 0]) + np.outer(np.sin(angles), basis[:, 1])
        if len(ineq):
            # Edges of a planar fan: in-plane perpendiculars of the projected normals.
            projected = (ineq @ basis) @ basis.T
            normal = np.cross(basis[:, 0], basis[:, 1])
            edges = np.cross(projected, normal)
            special.extend([edges, -edges])
    else:
        lattice = fibonacci_sphere(n_directions)
        if len(ineq) >= 2:
            # Edges of the intersection cone: a part in a slot or a channel leaves along one.
            i, j = np.triu_indices(len(ineq), 1)
            edges = np.cross(ineq[i], ineq[j])
            special.extend([edges, -edges])
    if len(special_in):
        # Constraint normals and world axes, projected into the subspace.
        special.append((special_in @ basis) @ basis.T)
    injected = np.vstack(special) if special else np.zeros((0, 3))
    return lattice, injected


def relative_space(
    part: str,
    relations,
    *,
    n_directions: int = 200,
    tolerances: Tolerances = TOLERANCES,
    extra: np.ndarray | None = None,
) -> RelativeSpace:
    """W_r and the sdof state of `part` given its relations to the parts still in place.

    Parameters
    ----------
    part : str
    relations : iterable of Relation
        Relations of the current assembly state; those not involving `part` are ignored.
    n_directions : int
        Size of the Fibonacci lattice for a full-dimensional cone (a planar fan gets an
        eighth as many on its circle).
    tolerances : Tolerances
        ``angle_deg`` merges nearly parallel normals and decides when a cone is too thin to
        have an interior; ``halfspace_eps`` is the slack of ``d·n ≥ −ε``.
    extra : (e, 3) float or None
        More directions to inject where feasible (the planner passes the part's own main
        face normals and their cross products: without relations, a slider in an exact
        slot has no other way to find its slot direction).

    Returns
    -------
    RelativeSpace
        Directions are unique within ``tolerances.angle_deg / 4`` and ordered injected first.

    Examples
    --------
    >>> from glare.model import Relation
    >>> rest = Relation("congruent", ("top", "bottom"), [0, 0, 1.0], [0, 0, 1.0])
    >>> space = relative_space("top", [rest])
    >>> space.sdof.value, space.dimension, bool((space.directions[:, 2] >= 0).all())
    ('agpp', 3, True)
    """
    cons = constraints_for(part, relations)
    zero = tolerances.zero
    extra = np.zeros((0, 3)) if extra is None else _unit_rows(extra, zero)
    if cons.empty:
        merge_cos = np.cos(np.radians(tolerances.angle_deg / 4))
        injected = _dedupe(np.vstack([WORLD_AXES, extra]), merge_cos)
        lattice = fibonacci_sphere(n_directions)
        lattice = lattice[np.max(lattice @ injected.T, axis=1) < merge_cos]
        directions = np.vstack([injected, lattice])
        special = np.r_[np.ones(len(injected), bool), np.zeros(len(lattice), bool)]
        return RelativeSpace(part, SDof.FREE, 3, directions, special)

    cos_tol = np.cos(np.radians(tolerances.angle_deg))
    normals = _dedupe(_unit_rows(cons.normals, zero), cos_tol)
    # Opposite normals (a part between two parallel faces) are one equality, not two
    # inequalities the LP would have to discover one at a time.
    eq_rows = []
    opposite = np.zeros(len(normals), dtype=bool)
    if len(normals) >= 2:
        dots = normals @ normals.T
        pairs = np.argwhere(np.triu(dots <= -cos_tol, 1))
        for i, j in pairs:
            opposite[[i, j]] = True
            eq_rows.append(normals[i])
    ineq = normals[~opposite]
    line_axes = [_unit_rows(cons.axes, zero)]
    screwed = len(cons.screw_axes) > 0
    if screwed:
        line_axes.append(_unit_rows(cons.screw_axes, zero))
        # Outward only: the thread axis is a ray, oriented the way the part leaves.
        ineq = np.vstack([ineq, _unit_rows(cons.screw_axes, zero)])
    for a in np.vstack(line_axes):
        # d ∥ a  ⇔  d ⟂ two vectors perpendicular to a.
        helper = np.eye(3)[int(np.argmin(np.abs(a)))]
        u = np.cross(a, helper)
        u /= np.linalg.norm(u)
        eq_rows.extend([u, np.cross(a, u)])
    eq = np.asarray(eq_rows, dtype=np.float64).reshape(-1, 3)

    basis, ineq, centre = _reduce_cone(ineq, eq, tolerances)
    dimension = basis.shape[1]
    special_in = np.vstack([WORLD_AXES, normals, -normals, np.vstack(line_axes), extra])
    lattice, injected = _candidates(basis, ineq, centre, special_in, n_directions)
    injected = _unit_rows(injected, 1e-6)
    eps = max(tolerances.halfspace_eps, 1e-9)
    inj_ok = injected[_feasible(injected, basis, ineq, eps)]
    lat_ok = lattice[_feasible(lattice, basis, ineq, eps)] if len(lattice) else np.zeros((0, 3))
    merge_cos = np.cos(np.radians(tolerances.angle_deg / 4))
    inj_ok = _dedupe(inj_ok, merge_cos)
    if len(inj_ok) and len(lat_ok):
        lat_ok = lat_ok[np.max(lat_ok @ inj_ok.T, axis=1) < merge_cos]
    directions = np.vstack([inj_ok, lat_ok]) if len(inj_ok) or len(lat_ok) else np.zeros((0, 3))
    special = np.r_[np.ones(len(inj_ok), bool), np.zeros(len(lat_ok), bool)]
    # Threads on two lines: a rigid part cannot turn about both (within a fit's radial gap
    # they are one line, as a stud screwed into two parts is).
    locked = screwed and not _one_line(_unit_rows(cons.screw_axes, zero), cons.screw_origins, cos_tol,
                                       tolerances.fit_clearance)
    if dimension == 0 or len(directions) == 0 or locked:
        sdof = SDof.FIX
        directions, special = np.zeros((0, 3)), np.zeros(0, bool)
        dimension = 0
    elif screwed:
        sdof = SDof.ROT
    elif dimension == 1:
        sdof = SDof.LIN
    elif dimension == 2:
        sdof = SDof.FITS
    elif len(ineq) and len(_dedupe(ineq, cos_tol)) == 1 and len(eq) == 0:
        sdof = SDof.AGPP
    else:
        sdof = SDof.FITS
    return RelativeSpace(part, sdof, dimension, directions, special, twist=screwed, locked=locked)
