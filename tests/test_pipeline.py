"""glare.pipeline.run: one call from a path (or an assembly in memory) to a validated plan."""

from pathlib import Path

import pytest

from glare import examples
from glare.errors import InputError, UnknownPartError
from glare.io import write_relations
from glare.model import Plan, RelationalModel
from glare.pipeline import RelationsSource, Result, RunOptions, run


class TestRun:
    def test_example_end_to_end(self):
        result = run("example:stack", RunOptions(optimize=True))
        assert isinstance(result, Result)
        assert result.success and result.valid and result.final is result.optimized
        assert [s.part for s in result.plan.steps] == ["top", "middle", "bottom"]
        assert set(result.timings) == {"load_s", "relations_s", "plan_s", "stability_s", "optimize_s", "validate_s"}
        assert all(v >= 0 for v in result.timings.values())

    def test_up_none_plans_without_gravity(self):
        result = run("example:stack", RunOptions(up=None, validate=False))
        assert "stability_s" not in result.timings and result.stabilized is None
        assert result.final.up is None and all(s.support == "" for s in result.final.steps)

    def test_a_named_fixture_is_checked(self):
        with pytest.raises(UnknownPartError, match="fixture 'lid'"):
            run("example:stack", RunOptions(fixture="lid", validate=False))
        result = run("example:stack", RunOptions(fixture="middle", validate=False))
        # The bottom box must go first (the middle one sits on it) but rests on nothing, and
        # hangs under the clamped middle one after: a hand holds it throughout.
        assert result.final.fixture == "middle"
        assert [(s.part, s.support, s.hold) for s in reversed(result.final.steps)] == [
            ("bottom", "unheld", ("bottom",)), ("middle", "fixture", ("bottom",)), ("top", "supported", ("bottom",))]

    def test_computed_relations_are_timed_in_the_plan(self):
        result = run("example:stack", RunOptions(validate=False))
        timings = result.plan.timings
        assert timings.relations_s == result.timings["relations_s"] > 0
        assert timings.total_s >= timings.relations_s
        assert result.validation is None and result.valid is None and result.success

    def test_assembly_and_relations_in_memory(self):
        assembly, truth = examples.load("stack"), examples.truth("stack")
        result = run(assembly, RunOptions(strict=True), relations=truth)
        assert result.assembly is assembly and result.relations is truth
        assert "load_s" not in result.timings and result.plan.timings.relations_s == 0.0
        assert result.success

    def test_no_relations_is_an_empty_model(self):
        result = run("example:stack", RunOptions(validate=False), relations="none")
        assert isinstance(result.relations, RelationalModel) and len(result.relations) == 0

    def test_none_leaves_the_relations_to_the_planner(self):
        result = run("example:stack", RunOptions(validate=False), relations=None)
        assert result.relations is None and result.plan.timings.relations_s > 0

    def test_relations_file_is_read_against_the_whole_assembly(self, tmp_path):
        path = write_relations(examples.truth("bolted_plate"), tmp_path / "truth.json")
        result = run("example:bolted_plate", RunOptions(validate=False), relations=Path(path), exclude=["screw#4"])
        assert "screw#4" not in result.assembly.names and len(result.assembly) == 5
        assert all("screw#4" not in r.parts for r in result.relations.relations)

    def test_progress_names_each_stage(self):
        calls = []
        run("example:stack", RunOptions(optimize=True), progress=lambda *call: calls.append(call))
        labels = [label for _, _, label in calls]
        for stage in ("loading", "extracting relations", "planning", "removed top", "optimizing", "validating"):
            assert stage in labels
        assert (3, 3, "removed bottom") in calls

    def test_report_is_written(self, tmp_path):
        result = run("example:stack", RunOptions(validate=False), report=tmp_path / "report")
        assert result.report_index == tmp_path / "report" / "index.html" and result.report_index.is_file()
        assert "report_s" in result.timings


def _partial_planner(assembly, relations, *, seed=0):
    """A stand-in planner that gives up at once."""
    return Plan(assembly.name, assembly.source, tuple(assembly.names), False, seed=seed)


class TestOtherPlannerAndValidator:
    def test_partial_plans_can_skip_validation(self):
        seen = []
        result = run("example:stack", RunOptions(validate_partial=False), planner=_partial_planner, validator=lambda a, p: seen.append(p))
        assert seen == [] and result.validation is None and not result.success

    def test_validator_is_called_with_the_final_plan(self):
        seen = []

        class Verdict:
            valid = False

        def validator(assembly, plan):
            seen.append(plan)
            return Verdict()

        result = run("example:stack", RunOptions(optimize=True), validator=validator)
        assert seen == [result.optimized] and result.valid is False and not result.success

    @pytest.mark.parametrize("option", [{"strict": True}, {"interference": 0.1}, {"n_directions": 50}])
    def test_glare_plan_options_refused_with_another_planner(self, option):
        with pytest.raises(InputError, match="options of glare.plan"):
            run("example:stack", RunOptions(**option), planner=_partial_planner)


class TestBadArguments:
    def test_unknown_relations_source(self):
        with pytest.raises(InputError, match="relations must be one of extract, learned, hybrid, none"):
            run("example:stack", relations="guess")

    def test_relations_sources_are_strings(self):
        assert [s.value for s in RelationsSource] == ["extract", "learned", "hybrid", "none"]

    def test_exclude_unknown_part(self):
        with pytest.raises(UnknownPartError):
            run("example:stack", exclude=["nope"])

    def test_exclude_every_part(self):
        with pytest.raises(InputError, match="leaves no part"):
            run("example:stack", exclude=["top", "middle", "bottom"])


class TestRunOptions:
    def test_options_are_one_frozen_value(self):
        import dataclasses

        options = RunOptions(optimize=True)
        with pytest.raises(dataclasses.FrozenInstanceError):
            options.optimize = False
        assert dataclasses.replace(options, seed=3) == RunOptions(optimize=True, seed=3)

    @pytest.mark.parametrize("bad, match", [({"up": "sideways"}, "up must be a 3-vector, None or 'auto'"),
                                            ({"task_order": "backwards"}, "task_order must be"),
                                            ({"n_directions": 0}, "n_directions must be at least 1")])
    def test_bad_options_are_refused_when_made(self, bad, match):
        with pytest.raises(InputError, match=match):
            RunOptions(**bad)

    def test_options_in_place_of_a_run_options_are_refused(self):
        with pytest.raises(InputError, match="options must be a glare.RunOptions"):
            run("example:stack", {"optimize": True})


def test_bare_meshes_are_segmented_once_for_relations_and_grasps(monkeypatch):
    """The relations segment a part without faces into patches; the grasps start from those
    patches instead of segmenting again, and plan as they did."""
    from glare import pipeline
    from glare.cell import grasps
    from glare.io.plan_json import plan_to_dict
    from glare.relations import extract, mesh_patches

    calls = []

    def counted(part, **kwargs):
        calls.append(part.name)
        return mesh_patches.segment_patches(part, **kwargs)

    monkeypatch.setattr(extract, "segment_patches", counted)
    monkeypatch.setattr(grasps, "segment_patches", counted)

    def plan_of(result):
        data = plan_to_dict(result.final)
        data.pop("timings")
        return data

    options = RunOptions(workers=1, validate=False)
    once = run("example:beam", options)
    parts = once.assembly.names
    assert not any(p.faces for p in once.assembly.parts)
    assert sorted(calls) == sorted(parts) and all(s.grasp is not None for s in once.final.steps[:-1])
    # As before: the grasps segment each part they hold themselves.
    real = pipeline._relations
    monkeypatch.setattr(pipeline, "_relations", lambda *args: real(*args)[:2] + (None,))
    calls.clear()
    twice = run("example:beam", options)
    assert len(calls) > len(parts)
    assert plan_of(twice) == plan_of(once)
