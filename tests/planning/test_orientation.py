"""``--up auto``: the up axis and fixture with the fewest held steps, then the largest base."""

import json

import numpy as np
import pytest
from build123d import Align, Box, Pos

import glare
from glare import examples
from glare.cli import main
from glare.io.step import write_step
from glare.planning.orientation import _Trials, fixture_base_area, rank_ups, up_candidates
from glare.planning.stability import StabilityChecker, check_order, stable_order

_ON_Y = (Align.CENTER, Align.MIN, Align.CENTER)


@pytest.fixture(scope="module")
def y_up(tmp_path_factory):
    """A 60 x 60 plate modelled along y (5 thick), a 20 mm block on it and a 10 mm cap on that."""
    plate = Box(60, 5, 60, align=_ON_Y)
    block = Pos(0, 5, 0) * Box(20, 20, 20, align=_ON_Y)
    cap = Pos(0, 25, 0) * Box(10, 10, 10, align=_ON_Y)
    return write_step([(n, s.solid().wrapped) for n, s in (("plate", plate), ("block", block), ("cap", cap))],
                      tmp_path_factory.mktemp("y_up") / "y_up.step")


def test_auto_picks_y_for_a_model_built_along_y(y_up, tmp_path, capsys):
    out = tmp_path / "p.json"
    assert main(["plan", str(y_up), "--up", "auto", "--json", "-o", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    choice = summary["up_choice"]
    assert choice["chosen"]["label"] in ("+y", "-y") and choice["chosen"]["holds"] == 0
    # Standing on the plate beats hanging from the cap: the larger fixture base wins the tie.
    assert choice["chosen"]["label"] == "+y" and choice["chosen"]["fixture"] == "plate"
    assert choice["chosen"]["base_area"] == pytest.approx(3600.0, rel=1e-6)
    # Lying on its side (+z, the default) the block and the cap hang off the plate.
    plus_z = next(t for t in choice["trials"] if t["label"] == "+z")
    assert plus_z["holds"] > 0
    assert "up +y: 0 step(s) need a hand" in choice["reason"]
    plan = json.loads(out.read_text())
    assert plan["stability"]["up"] == [0.0, 1.0, 0.0] and not plan["stability"]["holds"]
    # auto is glare plan's default; an explicit up is taken as given, with no choice to report.
    assert main(["plan", str(y_up), "--json", "-o", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["up_choice"]["chosen"]["label"] == "+y"
    assert main(["plan", str(y_up), "--up", "0,0,1", "--json", "-o", str(out)]) == 0
    given = json.loads(capsys.readouterr().out)
    assert given["up_choice"] is None and given["stability"]["up"] == [0.0, 0.0, 1.0]
    assert given["stability"]["holds"]


def test_auto_keeps_z_where_z_is_up():
    result = glare.run("example:stack", glare.RunOptions(up="auto", validate=False))
    assert result.up_choice.chosen.label == "+z" and result.final.up == (0.0, 0.0, 1.0)
    assert [t.label for t in result.up_choice.trials][0] == "+z"


def test_candidates_add_the_largest_flat_base_off_the_axes():
    tilt = np.radians(30.0)
    rotation = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    assembly = examples.load("stack").rotated(rotation)
    labels = dict(up_candidates(assembly))
    assert list(labels)[:6] == ["+z", "-z", "+x", "-x", "+y", "-y"]
    # The stack's widest face, its bottom, now faces down along the tilted -z.
    assert labels["base"] @ (rotation @ [0, 0, 1.0]) == pytest.approx(1.0, abs=1e-6)
    assert "base" not in dict(up_candidates(examples.load("stack")))


def test_fixture_base_area_is_the_footprint_of_its_lowest_faces():
    assembly = examples.load("stack")
    bottom = assembly.part("bottom")
    size = np.ptp(bottom.bounds, axis=0)
    assert fixture_base_area(assembly, "bottom", [0, 0, 1]) == pytest.approx(size[0] * size[1], rel=1e-6)
    assert fixture_base_area(assembly, "bottom", [1, 0, 0]) == pytest.approx(size[1] * size[2], rel=1e-6)


def test_a_bad_up_is_refused():
    with pytest.raises(glare.errors.InputError, match="auto"):
        glare.run("example:stack", glare.RunOptions(up="sideways", validate=False))


def test_axes_that_cannot_win_are_given_up_with_a_lower_bound(y_up):
    planned = glare.run(str(y_up), glare.RunOptions(up=(0.0, 0.0, 1.0), validate=False))
    assembly, relations, plan = planned.assembly, planned.relations, planned.plan
    candidates = up_candidates(assembly)
    work = _Trials(plan, assembly, relations, None, glare.TOLERANCES, 0.0, None)
    full = {label: work.trial(label, up) for label, up in candidates}
    best = min(t.holds for t in full.values())
    assert full["+y"].holds == best == 0 and full["+z"].holds > best
    for workers in (1, 2):
        ranked = rank_ups(plan, assembly, relations, candidates, workers=workers)
        assert ranked[0] == full["+y"]
        for trial in ranked:
            exact = full[trial.label]
            assert (trial.fixture, trial.base_area) == (exact.fixture, exact.base_area)
            if exact.holds <= best or trial.label == "+z":  # the first candidate is counted in full
                assert trial == exact
            else:
                assert trial.pruned and trial.holds == best + 1 < exact.holds + 1


def test_a_bounded_stable_order_gives_up_only_where_it_needs_more_holds():
    # Lying on its side (up +y), the shaft and its bearings need three holds.
    planned = glare.run("example:shaft_bearings", glare.RunOptions(up=(0.0, 1.0, 0.0), validate=False))
    plan = planned.plan
    checker = StabilityChecker(planned.assembly, planned.relations, up=(0.0, 1.0, 0.0), interfering=plan.interfering)
    whole = stable_order(plan, checker)
    holds = sum(bool(s.hold) for s in whole.steps)
    assert holds >= 2
    bounded = [stable_order(plan, checker, most_holds=k) for k in range(holds + 1)]
    # Each step placed unheld is one hold for sure: the bound gives up below that many and
    # changes nothing where it does not.
    unheld = sum(s.support == "unheld" for s in whole.steps)
    assert all(b is None for b in bounded[:unheld]) and all(b == whole for b in bounded[unheld:])


@pytest.mark.parametrize("source", ["y_up", "example:stack"])
def test_the_stability_stage_reuses_only_the_chosen_axis_check(source, request):
    # The run reuses its check of the chosen axis (+y planned again, or +z kept): the order
    # and verdicts equal a fresh checker's under the final up axis.
    path = str(request.getfixturevalue("y_up")) if source == "y_up" else source
    result = glare.run(path, glare.RunOptions(up="auto", validate=False, workers=1))
    plan = result.plan
    fresh = StabilityChecker(result.assembly, result.relations, up=plan.up, interfering=plan.interfering)
    assert plan.up == ((0.0, 1.0, 0.0) if source == "y_up" else (0.0, 0.0, 1.0))
    assert (result.stabilized or plan) == stable_order(plan, fresh)
    assert plan == check_order(plan, fresh)
