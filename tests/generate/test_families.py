"""Every family makes sound assemblies: no overlaps, nothing floating, a feasible truth."""

import numpy as np
import pytest

from glare.generate import FAMILIES, check_generated
from glare.generate.checks import sweep_blockers
from glare.model.relation import RelationType

from .conftest import SMALL

FAMILY_NAMES = sorted(SMALL)


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_sample_passes_self_check(samples, family):
    gen = samples[family]
    report = check_generated(gen, validate=False)
    assert report.overlaps == []
    assert report.floating == []
    assert report.components == 1
    assert report.empty_relations == []
    assert report.blocked_steps == []
    assert report.free_remaining == []
    assert report.ok


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_sample_is_what_the_family_promises(samples, family):
    gen = samples[family]
    lo, hi = SMALL[family]
    assert lo <= len(gen.parts) <= hi
    assert len(set(gen.names)) == len(gen.parts)
    assert set(gen.relations.parts()) <= set(gen.names)
    # the design is turned away from the axes, so nothing downstream may assume axis-aligned input
    # (gravity turns about z only: +z stays up)
    assert not np.allclose(np.abs(gen.rotation), np.eye(3), atol=1e-3)
    if family == "interlocked":
        assert not gen.translational and gen.remaining
    else:
        assert gen.translational and not gen.remaining
        # a group step moves several parts; every part leaves exactly once
        assert sorted(p for s in gen.sequence for p in s.parts) == sorted(gen.names)
    for step in gen.sequence:
        assert np.linalg.norm(step.direction) == pytest.approx(1.0)


def test_fasteners_are_threaded_and_screwed(samples):
    gen = samples["shaft"]
    screwed = [r for r in gen.relations if r.type is RelationType.SCREWED]
    assert screwed and all(r.parts[0] in gen.relations.threaded for r in screwed)
    # the true sequence twists exactly the screwed parts out
    twisted = {s.part for s in gen.sequence if s.twist}
    assert twisted == {r.parts[0] for r in screwed}


def test_puzzle_needs_several_non_axis_directions(samples):
    gen = samples["puzzle"]
    design = np.array([gen.rotation.T @ s.direction for s in gen.sequence[:-1]])
    assert len(design) >= 2
    # no slide runs along a design axis, and no two share a direction
    assert np.all(np.abs(design).max(axis=1) < 0.999)
    cos = np.abs(design @ design.T)[np.triu_indices(len(design), 1)]
    assert np.all(cos < 0.999)


def test_a_part_moved_into_another_is_caught(samples):
    """The check can fail: push a peg down into the board and it overlaps and is blocked."""
    gen = samples["pegboard"]
    peg = next(n for n in gen.names if n.startswith("peg"))
    down = -(gen.rotation @ np.array([0.0, 0.0, 1.0]))
    vertices, triangles = gen.meshes[peg]
    assert sweep_blockers(gen, peg, down, gen.names) == ["board"]
    moved = dict(gen.meshes)
    moved[peg] = (vertices + 2.0 * down, triangles)
    from dataclasses import replace

    from glare.generate.csg import Placed, rigid

    parts = tuple(replace(p, shape=Placed(p.shape, rigid(None, 2.0 * down))) if p.name == peg else p for p in gen.parts)
    report = check_generated(replace(gen, meshes=moved, parts=parts), validate=False)
    assert any(peg in pair[:2] for pair in report.overlaps)


def test_every_family_is_sampled():
    assert set(SMALL) == set(FAMILIES)
