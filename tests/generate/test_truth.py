"""The written truth agrees with relation extraction and with the planner's validator."""

import numpy as np
import pytest

from glare import relations
from glare.generate import truth_plan
from glare.generate.writer import write_generated
from glare.io import load_assembly, read_relations

from .conftest import SMALL

FAMILY_NAMES = sorted(SMALL)


@pytest.fixture(scope="module")
def written(samples, tmp_path_factory):
    root = tmp_path_factory.mktemp("truth")
    return {name: write_generated(gen, root) for name, gen in samples.items()}


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_step_has_one_named_solid_per_part(samples, written, family):
    gen = samples[family]
    folder = written[family]
    assembly = load_assembly(folder / f"{gen.name}.step")
    assert sorted(assembly.names) == sorted(gen.names)
    meshes = load_assembly(folder / "meshes")
    assert sorted(meshes.names) == sorted(gen.names)
    # STEP and OBJ describe the same solids in the same world frame
    for name in gen.names:
        assert np.allclose(assembly.part(name).bounds, meshes.part(name).bounds, atol=0.1)


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_extracted_relations_match_the_truth(samples, written, family):
    """Geometric extraction from the STEP finds exactly the true relations (no tolerance shift)."""
    gen = samples[family]
    folder = written[family]
    truth = read_relations(folder / "relations.json")
    assert truth.counts() == gen.relations.counts()
    predicted = relations.extract_relations(load_assembly(folder / f"{gen.name}.step"), threaded=truth.threaded)
    scores = relations.compare(predicted, truth)
    missed = [(r.type.value, r.parts) for r in scores["missed"]]
    extra = [(r.type.value, r.parts, round(r.clearance, 3)) for r in scores["extra"] if not _across_washer(r, truth)]
    assert scores["all"]["recall"] == 1.0, missed
    assert extra == []


def _across_washer(relation, truth) -> bool:
    """A congruent 'contact' between two parts that a thin washer keeps apart (see below)."""
    a, b = relation.parts
    between = {r.other(a) for r in truth.of_part(a) if r.type.value == "congruent"} & {
        r.other(b) for r in truth.of_part(b) if r.type.value == "congruent"}
    return relation.type.value == "congruent" and any(w.startswith("washer") for w in between)


def test_extraction_sees_no_contact_across_a_thin_washer(samples, written):
    gen = samples["flange"]
    truth = read_relations(written["flange"] / "relations.json")
    predicted = relations.extract_relations(load_assembly(written["flange"] / f"{gen.name}.step"),
                                          threaded=truth.threaded)
    assert not any(_across_washer(r, truth) for r in relations.compare(predicted, truth)["extra"])


@pytest.mark.parametrize("family", [f for f in FAMILY_NAMES if f != "interlocked"])
def test_planner_validates_the_true_sequence(samples, family):
    from glare import verify

    gen = samples[family]
    report = verify.validate(gen.assembly(), truth_plan(gen))
    assert report.valid, report.failures[:3]


def test_truth_plan_twists_screwed_parts(samples):
    plan = truth_plan(samples["bolted"])
    twisted = [s for s in plan.steps if s.primitives[0].type.value == "twist"]
    assert twisted and all(s.tool == "screwdriver" for s in twisted)
    assert plan.success and len(plan.steps) == len(plan.parts)


def test_interlocked_truth_admits_failure(samples):
    gen = samples["interlocked"]
    plan = truth_plan(gen)
    assert not plan.success
    assert {u.part for u in plan.unremoved} == set(gen.remaining)
