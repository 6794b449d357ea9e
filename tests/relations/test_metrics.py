"""compare(): precision and recall per type on known cases."""

import numpy as np
import pytest

from glare import examples
from glare.errors import InputError
from glare.model import Region, Relation
from glare.relations import compare, relation_error

UP = (0.0, 0.0, 1.0)


def rel(kind, a, b, origin, direction=UP, **kw):
    return Relation(kind, (a, b), origin, direction, **kw)


def test_truth_against_itself_is_perfect():
    truth = examples.truth("bolted_plate")
    scores = compare(truth, truth)
    for kind in ("congruent", "concentric", "screwed", "all"):
        assert scores[kind]["precision"] == scores[kind]["recall"] == 1.0
    assert scores["missed"] == [] and scores["extra"] == []


def test_swapped_pair_matches_and_flipped_normal_does_not():
    truth = rel("congruent", "plate", "base", (0, 0, 20))
    assert compare([truth.swapped()], [truth])["congruent"]["tp"] == 1
    flipped = rel("congruent", "plate", "base", (0, 0, 20), (0, 0, -1))
    assert compare([flipped], [truth])["congruent"]["tp"] == 0


def test_axial_matches_up_to_sign_and_anywhere_on_the_axis():
    truth = rel("concentric", "pin", "block", (0, 0, 5))
    moved_along = rel("concentric", "pin", "block", (0, 0, 25), (0, 0, -1))
    assert compare([moved_along], [truth])["concentric"]["recall"] == 1.0
    off_axis = rel("concentric", "pin", "block", (1.5, 0, 5))
    assert compare([off_axis], [truth], max_distance=1.0)["concentric"]["recall"] == 0.0
    assert compare([off_axis], [truth], max_distance=2.0)["concentric"]["recall"] == 1.0


def test_angle_threshold():
    truth = rel("concentric", "pin", "block", (0, 0, 0))
    tilted = rel("concentric", "pin", "block", (0, 0, 0), (np.sin(np.radians(4)), 0, np.cos(np.radians(4))))
    assert compare([tilted], [truth], max_angle_deg=5)["all"]["tp"] == 1
    assert compare([tilted], [truth], max_angle_deg=3)["all"]["tp"] == 0


def test_congruent_origin_anywhere_in_the_true_region():
    square = np.array([[-10, -10, 0], [10, -10, 0], [10, 10, 0], [-10, 10, 0]], float)
    truth = rel("congruent", "a", "b", (0, 0, 0), region=Region(polygon=square, area=400.0))
    inside = rel("congruent", "a", "b", (8, 8, 0.1))
    outside = rel("congruent", "a", "b", (14, 0, 0))
    assert compare([inside], [truth])["congruent"]["tp"] == 1
    assert compare([outside], [truth], max_distance=1.0)["congruent"]["tp"] == 0
    assert relation_error(inside, truth)[0] == pytest.approx(0.1)


def test_type_or_pair_mismatch_never_matches():
    truth = rel("screwed", "screw", "base", (0, 0, 0))
    assert relation_error(rel("concentric", "screw", "base", (0, 0, 0)), truth) is None
    assert relation_error(rel("screwed", "screw", "plate", (0, 0, 0)), truth) is None


def test_counts_per_type_with_one_to_one_matching():
    truth = [rel("congruent", "a", "b", (0, 0, 0)), rel("concentric", "a", "c", (0, 0, 0)),
             rel("screwed", "d", "c", (5, 0, 0))]
    predicted = [rel("congruent", "a", "b", (0, 0, 0.2)), rel("congruent", "a", "b", (0, 0, 0.1)),  # one is extra
                 rel("screwed", "a", "c", (0, 0, 0)),  # concentric confused with screwed
                 rel("screwed", "d", "c", (5, 0, 3))]
    scores = compare(predicted, truth)
    assert scores["congruent"] == {"precision": 0.5, "recall": 1.0, "tp": 1, "predicted": 2, "truth": 1}
    assert scores["concentric"]["recall"] == 0.0 and scores["concentric"]["predicted"] == 0
    assert scores["screwed"]["precision"] == 0.5 and scores["screwed"]["recall"] == 1.0
    assert scores["all"]["tp"] == 2 and scores["all"]["precision"] == 0.5
    assert [r.origin[2] for r in scores["extra"] if r.type.value == "congruent"] == [0.2]  # the nearer one matched


def test_empty():
    assert compare([], [])["all"] == {"precision": 1.0, "recall": 1.0, "tp": 0, "predicted": 0, "truth": 0}
    truth = [rel("congruent", "a", "b", (0, 0, 0))]
    assert compare([], truth)["all"]["recall"] == 0.0 and compare([], truth)["all"]["precision"] == 0.0


@pytest.mark.parametrize("kwargs", [{"max_distance": 0}, {"max_angle_deg": -1}])
def test_bad_thresholds(kwargs):
    with pytest.raises(InputError, match="thresholds must be positive"):
        compare([], [], **kwargs)


def test_bad_input():
    with pytest.raises(InputError, match="predicted must"):
        compare(5, [])
