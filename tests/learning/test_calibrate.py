"""Per-type confidence thresholds: the choice on scored proposals, storage, application."""

import numpy as np
import pytest

pytest.importorskip("torch")

from glare.errors import InputError
from glare.learning.calibrate import choose_threshold
from glare.learning.predict import extract_learned_relations
from glare.learning.sampling import SampleConfig
from glare.learning.train import RelationSegmenter

SMALL = SampleConfig(n_points=256, n_centres=(64, 16, 4), k=(16, 8, 4))


class TestChooseThreshold:
    def test_keeps_the_most_proposals_that_reach_the_target(self):
        conf = np.array([0.95, 0.9, 0.8, 0.7, 0.6, 0.5])
        correct = np.array([True, True, True, False, True, False])
        out = choose_threshold(conf, correct, n_true=5, target_precision=0.8)
        assert out["threshold"] == 0.6          # 4 of 5 kept are right; at 0.5, 4 of 6
        assert out["kept"] == 5 and out["reached"]
        assert out["recall"] == pytest.approx(0.8)

    def test_all_correct_keeps_everything(self):
        out = choose_threshold(np.array([0.2, 0.9]), np.array([True, True]), 2, 0.9)
        assert out["threshold"] == 0.0 and out["recall"] == 1.0

    def test_ties_are_kept_or_dropped_together(self):
        out = choose_threshold(np.array([0.9, 0.7, 0.7]), np.array([True, True, False]), 2, 0.9)
        assert out["threshold"] == 0.9 and out["kept"] == 1

    def test_unreachable_target_falls_back_to_best_f1(self):
        out = choose_threshold(np.array([0.9, 0.8, 0.7]), np.array([False, True, True]), 2, 1.0)
        assert not out["reached"]
        assert out["threshold"] == 0.0 and out["precision"] == pytest.approx(2 / 3)

    def test_no_proposals(self):
        out = choose_threshold(np.zeros(0), np.zeros(0, bool), 3, 0.9)
        assert out["threshold"] == 0.0 and out["recall"] == 0.0

    @pytest.mark.parametrize("kwargs, match", [
        ({"confidence": np.ones(2), "correct": np.ones(3, bool)}, "shapes"),
        ({"target_precision": 0.0}, "target_precision"),
    ])
    def test_bad_arguments(self, kwargs, match):
        args = {"confidence": np.ones(2), "correct": np.ones(2, bool), "n_true": 2, "target_precision": 0.9}
        with pytest.raises(InputError, match=match):
            choose_threshold(**{**args, **kwargs})


def test_thresholds_drop_proposals_below_them(stacked_boxes, monkeypatch):
    assembly, _ = stacked_boxes
    seg = RelationSegmenter(widths=(8, 16, 32), threads=1).initialize(SMALL)

    def congruent_everywhere(batch):      # the network says "congruent, 0.7" at every point
        probs = np.zeros((*batch["features"].shape[:2], 4), np.float32)
        probs[..., 0], probs[..., 1] = 0.3, 0.7
        return probs

    monkeypatch.setattr(seg, "predict_proba_batch", congruent_everywhere)
    every = extract_learned_relations(assembly, segmenter=seg)
    assert every.relations and all(r.confidence == pytest.approx(0.7) for r in every.relations)
    seg.thresholds_ = {"congruent": 0.75}
    assert extract_learned_relations(assembly, segmenter=seg).relations == ()
    for limits in ({"congruent": 0.65}, {}):
        kept = extract_learned_relations(assembly, segmenter=seg, thresholds=limits)
        assert len(kept.relations) == len(every.relations)


def test_thresholds_travel_in_the_checkpoint(tmp_path):
    seg = RelationSegmenter(widths=(8, 16, 32), threads=1).initialize(SMALL)
    seg.thresholds_ = {"congruent": 0.6, "screwed": 0.3}
    for resumable in (True, False):
        path = seg.save(tmp_path / f"m{resumable}.pt", resumable=resumable)
        assert RelationSegmenter.load(path).thresholds_ == {"congruent": 0.6, "screwed": 0.3}
