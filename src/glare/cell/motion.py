"""Motions in time: collision-free transfers (OMPL) and time-optimal timing (TOPP-RA).

A transfer (to the put-down table and back, between steps) is planned in joint space with
OMPL's RRT-Connect and shortened with its path simplifier; every segment, transfers and the
Cartesian approach, removal and insertion paths alike, is then timed by TOPP-RA along a cubic
spline through its waypoints, under the arm's joint speed and acceleration limits. Both are
the optional extra ``[robot]`` (``ompl``, ``toppra``), imported when called.

TOPP-RA meets the limits at its grid points; between them a spline may exceed them by a
little, so :func:`time_path` samples the result and slows the whole segment down uniformly
(speeds scale by 1/k, accelerations by 1/k²) until every sample it returns, and a grid five
times finer, is within the limits.
"""

from __future__ import annotations

import atexit
import gc
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import MissingDependencyError

__all__ = ["Trajectory", "plan_transfer", "time_path", "dwell", "SAMPLE_DT_S"]

#: Spacing of a trajectory's samples in a task file (s).
SAMPLE_DT_S = 0.02
_INSTALL = "pip install 'glare-planner[robot]'"
#: Largest joint step between the spline's knots (rad): a spline through knots this close
#: stays on the checked straight edges between a transfer's waypoints, except at corners.
_SPLINE_STEP_RAD = 0.05
_COLLECT_AT_EXIT: list[bool] = []
#: Wall seconds after which a transfer search stops whatever its budget says (a guard only).
_GUARD_S = 60.0


@dataclass(frozen=True)
class Trajectory:
    """Joint positions in time.

    Attributes
    ----------
    t : (m,) float
        Seconds from the segment's start, increasing, ``t[0] == 0``.
    q : (m, n) float
        Joint positions, rad.
    qd, qdd : (m, n) float
        Joint speeds (rad/s) and accelerations (rad/s²) at `t`.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def dwell(q, seconds: float) -> Trajectory:
    """Standing still at `q` (n,) for `seconds` (closing or opening the hand)."""
    q = np.asarray(q, dtype=np.float64)
    t = np.array([0.0, float(seconds)])
    zeros = np.zeros((2, len(q)))
    return Trajectory(t, np.vstack([q, q]), zeros, zeros.copy())


def time_path(waypoints, max_velocity, max_acceleration, *, dt: float = SAMPLE_DT_S) -> Trajectory:
    """Time-optimal timing of a joint path from rest to rest under speed and acceleration limits.

    Parameters
    ----------
    waypoints : (k, n) float
        Joint positions the path passes through, rad.
    max_velocity, max_acceleration : (n,) float
        rad/s, rad/s².
    dt : float
        Sample spacing of the result (s); the last sample is the path's end.

    Returns
    -------
    Trajectory
        Starts and ends at rest; every sample within the limits.
    """
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
    except ImportError as exc:
        raise MissingDependencyError(f"trajectory timing needs toppra: {_INSTALL}") from exc
    waypoints = np.asarray(waypoints, dtype=np.float64)
    vmax, amax = np.asarray(max_velocity, dtype=np.float64), np.asarray(max_acceleration, dtype=np.float64)
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    keep = np.concatenate([[True], steps > 1e-9])
    waypoints = waypoints[keep]
    if len(waypoints) < 2:
        return dwell(waypoints[0], 0.0)
    waypoints = _densified(waypoints, _SPLINE_STEP_RAD)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    s /= s[-1]
    path = toppra.SplineInterpolator(s, waypoints, bc_type="clamped")
    constraints = [toppra.constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
                   toppra.constraint.JointAccelerationConstraint(np.column_stack([-amax, amax]))]
    gridpoints = np.linspace(0.0, 1.0, max(100, 20 * len(waypoints)))
    instance = toppra.algorithm.TOPPRA(constraints, path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    trajectory = instance.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        raise RuntimeError("TOPP-RA found no timing for a joint path; the limits may be zero")
    duration = float(trajectory.duration)
    # The samples a task keeps, in TOPP-RA's time u; they and a five times finer grid must
    # be within the limits once time is stretched by k (t = k u).
    u = np.linspace(0.0, duration, max(2, int(np.ceil(duration / dt)) + 1))
    fine = np.concatenate([u, np.linspace(0.0, duration, 5 * len(u))])
    speed = np.max(np.abs(trajectory(fine, 1)) / vmax)
    accel = np.max(np.abs(trajectory(fine, 2)) / amax)
    k = max(1.0, speed, np.sqrt(accel)) * (1.0 + 1e-9)
    q = trajectory(u)
    q[0], q[-1] = waypoints[0], waypoints[-1]
    return Trajectory(u * k, q, trajectory(u, 1) / k, trajectory(u, 2) / k ** 2)


def plan_transfer(start, goal, lower, upper, is_valid: Callable[[np.ndarray], bool], *,
                  checks: int = 20_000, resolution_rad: float = 0.02, seed: int = 0) -> np.ndarray | None:
    """A collision-free joint path from `start` to `goal`, or None when none was found within
    the budget.

    OMPL searches checking edges at ``2.5 * resolution_rad`` (so the search explores more),
    and every edge of the simplified path is then checked at `resolution_rad`; a path that
    fails that check is searched for again at the fine resolution, with other seeds, until
    two searches' budget (``2 * checks``) is spent. The budget counts collision checks, not
    seconds: the same input gives the same path however loaded the machine is.

    Parameters
    ----------
    start, goal : (n,) float
        Joint configurations, rad; both must be valid.
    lower, upper : (n,) float
        Joint limits.
    is_valid : callable (n,) float -> bool
        True when the arm (and what it carries) is clear at a configuration.
    checks : int
        Calls of `is_valid` allowed per search (RRT-Connect); its path simplification may
        spend a quarter as many more. 20,000 take about 4 s on one core of this project's
        2-core machine (0.2 ms a check on the Panda); the toy truck's and the pump's 146
        transfers needed at most 7,000, simplification included.
    resolution_rad : float
        Largest joint-space step between two checked configurations along an edge.
    seed : int
        OMPL's random seed.

    Returns
    -------
    (k, n) float or None
        Waypoints from `start` to `goal`, every edge checked at `resolution_rad`.
    """
    start, goal = np.asarray(start, dtype=np.float64), np.asarray(goal, dtype=np.float64)
    if not (is_valid(start) and is_valid(goal)):
        return None  # OMPL would wait for a valid goal without checking anything (no budget spent)
    if _edge_valid(start, goal, is_valid, resolution_rad):
        return np.vstack([start, goal])
    # OMPL spaces its checks along an edge's length, the check here along its largest joint
    # step: a path OMPL found clear may graze something between its checks. Searches with
    # other seeds then go on at the fine resolution, within two searches' budget in all.
    left = 2 * checks
    search, attempt = 2.5 * resolution_rad, 0
    while left > 0:
        path, used = _search(start, goal, lower, upper, is_valid, min(checks, left), search, seed + attempt)
        left -= used
        if path is None:
            return None
        if all(_edge_valid(p, q, is_valid, resolution_rad) for p, q in zip(path[:-1], path[1:], strict=True)):
            return path
        search, attempt = resolution_rad, attempt + 1
    return None


def _search(start, goal, lower, upper, is_valid, checks: int, resolution_rad: float, seed: int):
    """One RRT-Connect search within `checks` calls of `is_valid`, then a simplification within
    a quarter as many, edges checked at `resolution_rad`: ``(path or None, calls spent)``."""
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:
        raise MissingDependencyError(f"transfer planning needs ompl: {_INSTALL}") from exc
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(seed) + 1)
    n = len(start)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    spent = [0]

    def counted(state) -> bool:
        spent[0] += 1
        return bool(is_valid(np.array([state[i] for i in range(n)])))

    setup.setStateValidityChecker(counted)
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(resolution_rad / space.getMaximumExtent())
    a, b = space.allocState(), space.allocState()
    for i in range(n):
        a[i], b[i] = float(start[i]), float(goal[i])
    setup.setStartAndGoalStates(a, b)
    setup.setPlanner(og.RRTConnect(info))
    path = None
    # Evaluated in this thread at every iteration (no period: no watcher thread). The clock is
    # only a guard against a search that stops checking (far above the budget's few seconds).
    guard = time.perf_counter() + _GUARD_S
    if (setup.solve(ob.PlannerTerminationCondition(lambda: spent[0] >= checks or time.perf_counter() > guard))
            and setup.haveExactSolutionPath()):
        simplify_until = spent[0] + checks // 4
        setup.simplifySolution(ob.PlannerTerminationCondition(
            lambda: spent[0] >= simplify_until or time.perf_counter() > guard))
        solution = setup.getSolutionPath()
        path = np.array([[solution.getState(k)[i] for i in range(n)] for k in range(solution.getStateCount())])
    # nanobind reports OMPL objects still alive at interpreter exit as leaks; the setup and
    # its validity checker form a cycle only the garbage collector frees, so collect once at exit.
    if not _COLLECT_AT_EXIT:
        atexit.register(gc.collect)
        _COLLECT_AT_EXIT.append(True)
    return path, spent[0]


def _edge_valid(a: np.ndarray, b: np.ndarray, is_valid, resolution_rad: float) -> bool:
    count = max(1, int(np.ceil(np.abs(b - a).max() / resolution_rad)))
    return all(is_valid(a + (b - a) * k / count) for k in range(count + 1))


def _densified(waypoints: np.ndarray, step: float) -> np.ndarray:
    out = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        count = max(1, int(np.ceil(np.abs(b - a).max() / step)))
        out.append(a + (b - a) * (np.arange(1, count + 1)[:, None] / count))
    return np.vstack(out)
