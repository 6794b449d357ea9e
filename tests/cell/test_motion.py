"""Timing and transfers: limits hold at every sample, transfers avoid what is in the way."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("toppra")
pytest.importorskip("ompl")

from glare.cell.motion import dwell, plan_transfer, time_path  # noqa: E402


@pytest.mark.parametrize("seed", [0, 1])
def test_time_path_respects_speed_and_acceleration_limits(seed):
    rng = np.random.default_rng(seed)
    waypoints = np.cumsum(rng.uniform(-0.8, 0.8, (5, 4)), axis=0)
    vmax, amax = np.array([2.0, 1.0, 3.0, 0.5]), np.array([10.0, 4.0, 20.0, 2.0])
    trajectory = time_path(waypoints, vmax, amax)
    assert trajectory.t[0] == 0.0 and np.all(np.diff(trajectory.t) > 0)
    assert np.allclose(trajectory.q[0], waypoints[0]) and np.allclose(trajectory.q[-1], waypoints[-1])
    assert np.all(np.abs(trajectory.qd) <= vmax * (1 + 1e-6))
    assert np.all(np.abs(trajectory.qdd) <= amax * (1 + 1e-6))
    # What a controller reads from the samples: finite differences stay within the limits too.
    speed = np.abs(np.diff(trajectory.q, axis=0)) / np.diff(trajectory.t)[:, None]
    assert np.all(speed <= vmax * (1 + 1e-3))
    # Time-optimal, not merely slow: some joint runs at its limit somewhere.
    assert max(np.abs(trajectory.qd / vmax).max(), np.abs(trajectory.qdd / amax).max()) > 0.95
    # The path is followed: every waypoint is passed within a sample's reach.
    step = np.abs(np.diff(trajectory.q, axis=0)).max()
    for w in waypoints:
        assert np.abs(trajectory.q - w).max(axis=1).min() <= step


def test_dwell_stands_still():
    d = dwell([0.1, 0.2], 0.5)
    assert d.duration == 0.5 and np.all(d.q == [0.1, 0.2])


def test_transfer_goes_around_an_obstacle():
    def valid(q):
        return np.linalg.norm(q - 0.5) > 0.35

    path = plan_transfer(np.zeros(3), np.ones(3), -np.ones(3), 2 * np.ones(3), valid, seed=0)
    assert path is not None
    assert np.allclose(path[0], 0) and np.allclose(path[-1], 1)
    for a, b in zip(path[:-1], path[1:], strict=True):
        for s in np.linspace(0, 1, 50):
            assert valid(a + s * (b - a))


def test_transfer_without_a_way_gives_none_within_its_budget():
    calls = []

    def valid(q):  # a wall across the whole joint space between start and goal
        calls.append(1)
        return not 0.4 < q[0] < 0.6

    path = plan_transfer(np.zeros(2), np.ones(2), -np.ones(2), 2 * np.ones(2), valid, checks=500)
    assert path is None
    # Start, goal and the straight edge's checks, then one search of 500 (no path to simplify).
    assert 500 <= len(calls) <= 500 + 100


def test_a_transfer_is_the_same_path_whatever_the_load():
    """The budget counts checks, not seconds: a checker at 1 ms a check (a loaded machine;
    a budget of seconds would cut the simplification short) gets the same path as a fast one."""
    import time

    def valid(q):
        return np.linalg.norm(q - 0.5) > 0.35

    def slow(q):
        time.sleep(1e-3)
        return valid(q)

    fast_path = plan_transfer(np.zeros(3), np.ones(3), -np.ones(3), 2 * np.ones(3), valid, seed=3, checks=4000)
    slow_path = plan_transfer(np.zeros(3), np.ones(3), -np.ones(3), 2 * np.ones(3), slow, seed=3, checks=4000)
    assert fast_path is not None and np.array_equal(fast_path, slow_path)
