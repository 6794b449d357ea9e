"""The collision world keeps pair verdicts (sweeps, nudges, hand pieces) between queries: a
world asked again, about smaller states and other directions, answers as a fresh world does."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from glare import examples
from glare.geometry.sweep import CollisionWorld, ConvexPiece

_DIRECTIONS = np.vstack([np.eye(3), -np.eye(3), [[1.0, 0.0, 1.0]], [[0.0, -1.0, 1.0]]])
_DIRECTIONS = _DIRECTIONS / np.linalg.norm(_DIRECTIONS, axis=1, keepdims=True)


@pytest.fixture(scope="module", params=["stack", "peg_in_hole", "bolted_plate"])
def assembly(request):
    return examples.load(request.param)


def _states(names):
    """Every state of at least two parts, largest first (a planner's states shrink)."""
    return [set(c) for k in range(len(names), 1, -1) for c in itertools.combinations(names, k)][:6]


def test_a_used_world_sweeps_as_a_fresh_one(assembly):
    used = CollisionWorld(assembly)
    for state in _states(assembly.names):
        for first in (True, False):
            fresh = CollisionWorld(assembly)  # asked each pair once
            for part in sorted(state):
                for d in _DIRECTIONS:
                    again = used.sweep(part, d, state, stop_at_first=first)
                    assert again == fresh.sweep(part, d, state, stop_at_first=first), (part, d, sorted(state), first)


def test_a_used_world_nudges_as_a_fresh_one(assembly):
    used = CollisionWorld(assembly)
    fresh = CollisionWorld(assembly)  # asked about every part in place, once per direction
    travel = 0.05 * assembly.diagonal
    for part in assembly.names:
        for d in _DIRECTIONS:
            everything = set(fresh.nudge(part, d, travel, assembly.names))
            for state in _states(assembly.names):
                assert set(used.nudge(part, d, travel, state)) == everything & state, (part, d, sorted(state))
        # The same direction with its last bits changed, as another up frame writes it.
        assert used.nudge(part, _DIRECTIONS[0] + 1e-15, travel, assembly.names) == \
            fresh.nudge(part, _DIRECTIONS[0], travel, assembly.names)


def test_a_hand_piece_is_judged_in_each_world_on_its_own(assembly):
    """A piece that met a part in one world is asked of a world of a subset (other insets,
    other part indices): it answers as a new piece does there."""
    full = CollisionWorld(assembly)
    kept = list(assembly.names[1:])
    sub = CollisionWorld(assembly.subset(kept))
    # In the middle of the second part: it meets that part, index 1 of one world and 0 of the other.
    lo, hi = assembly.part(assembly.names[1]).bounds
    middle, half = (lo + hi) / 2.0, (hi - lo) / 4.0
    piece = ConvexPiece(np.array(list(itertools.product(*zip(middle - half, middle + half)))))
    assert (1, assembly.names[1]) in [(full.index[n], n) for _, n in full.convex_hits([piece], assembly.names)]
    for world, obstacles in ((full, assembly.names), (sub, kept), (full, kept), (sub, kept[1:])):
        expected = world.convex_hits([ConvexPiece(piece.points)], obstacles)
        assert world.convex_hits([piece], obstacles) == expected
        assert world.convex_hits([piece], set(obstacles)) == expected


class _WholeSilhouette(CollisionWorld):
    """The sweep as it was before it was cut to the obstacle: every parallelogram of the
    silhouette in the BVH, whatever the obstacle."""

    def _swept(self, part, d, against, vertices=None, tag=""):
        corners = np.array(list(itertools.product(*zip(self._hull_points.min(axis=0) - self.scale,
                                                        self._hull_points.max(axis=0) + self.scale))))
        return super()._swept(part, d, corners, vertices, tag)


def test_a_sweep_cut_to_its_obstacle_judges_as_the_whole_silhouette(assembly, monkeypatch):
    whole, cut = _WholeSilhouette(assembly), CollisionWorld(assembly)
    sizes = {}
    real = CollisionWorld._swept

    def counted(self, part, d, against, vertices=None, tag=""):
        model = real(self, part, d, against, vertices, tag)
        sizes.setdefault(type(self) is CollisionWorld, []).append(0 if model is None else model.num_tris)
        return model

    monkeypatch.setattr(CollisionWorld, "_swept", counted)
    for part, other in itertools.permutations(assembly.names, 2):
        for d in _DIRECTIONS:
            end = 2.0 * assembly.diagonal
            assert cut._pair_hits(part, other, d, end) == whole._pair_hits(part, other, d, end), (part, other, d)
    # Coal was asked the same pairs, and the cut sweeps left parallelograms out.
    assert len(sizes[True]) == len(sizes[False]) > 0
    assert sum(sizes[True]) < sum(sizes[False])


def test_nudge_verdicts_move_from_one_world_to_another(assembly, monkeypatch):
    """A worker's verdicts, handed to the parent's world, answer there as the parent's own."""
    worker, parent = CollisionWorld(assembly), CollisionWorld(assembly)
    travel = 0.05 * assembly.diagonal
    expected = {(p, tuple(d)): worker.nudge(p, d, travel, assembly.names) for p in assembly.names
                for d in _DIRECTIONS}
    found = worker.new_nudge_verdicts()
    assert found and worker.new_nudge_verdicts() == {}  # each verdict is handed on once
    parent.learn_nudge_verdicts(found)

    def judged(*args):
        raise AssertionError("a verdict handed on was judged again")

    monkeypatch.setattr(parent, "_nudge_hits", judged)
    for (p, d), blockers in expected.items():
        assert parent.nudge(p, np.array(d), travel, assembly.names) == blockers
        assert parent.nudge(p, np.array(d), travel, set(assembly.names)) == blockers
