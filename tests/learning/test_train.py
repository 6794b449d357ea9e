"""The network, one training step, checkpoints."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from glare.errors import CheckpointError, InputError
from glare.learning.pairs import sample_pair
from glare.learning.sampling import SampleConfig
from glare.learning.train import NotFittedError, RelationSegmenter

CONFIG = SampleConfig(n_points=256, n_centres=(64, 16, 4), k=(16, 8, 4))


@pytest.fixture(scope="module")
def batch(pin_in_plate, stacked_boxes):
    pairs = []
    for i, (assembly, truth) in enumerate([pin_in_plate, stacked_boxes] * 2):
        a, b = truth.relations[0].parts
        pairs.append(sample_pair(assembly, [a], [b], CONFIG, np.random.default_rng(i), truth.relations))
    return {
        "features": np.stack([p.features() for p in pairs]),
        "labels": np.stack([p.labels for p in pairs]).astype(np.int64),
        "centres": [np.stack([p.indices[l][0] for p in pairs]).astype(np.int64) for l in range(3)],
        "groups": [np.stack([p.indices[l][1] for p in pairs]).astype(np.int64) for l in range(3)],
    }


def test_one_training_step_lowers_the_loss(batch):
    seg = RelationSegmenter(widths=(8, 16, 32), lr=3e-3, threads=1).initialize(CONFIG)
    first = seg.train_step(batch)
    for _ in range(4):
        last = seg.train_step(batch)
    assert last < first


def test_predict_shapes_and_probabilities(pin_in_plate):
    assembly, truth = pin_in_plate
    seg = RelationSegmenter(widths=(8, 16, 32), threads=1).initialize(CONFIG)
    pair = sample_pair(assembly, ["pin"], ["plate"], CONFIG, np.random.default_rng(0))
    probs = seg.predict_proba(pair)
    assert probs.shape == (256, 4)
    assert np.allclose(probs.sum(axis=1), 1.0, atol=1e-5)
    assert seg.predict(pair).shape == (256,)


def test_checkpoint_round_trip(tmp_path, pin_in_plate):
    assembly, _ = pin_in_plate
    seg = RelationSegmenter(widths=(8, 16, 32), cross_features=True, threads=1).initialize(CONFIG)
    path = seg.save(tmp_path / "m.pt")
    again = RelationSegmenter.load(path)
    assert again.cross_features and again.widths == (8, 16, 32) and again.sample_config_ == CONFIG
    pair = sample_pair(assembly, ["pin"], ["plate"], CONFIG, np.random.default_rng(0))
    assert np.allclose(seg.predict_proba(pair), again.predict_proba(pair), atol=1e-6)


def test_missing_checkpoint(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist.*glare train"):
        RelationSegmenter.load(tmp_path / "none.pt")


def test_corrupt_checkpoint(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00not a torch file at all")
    with pytest.raises(CheckpointError, match="not a readable model checkpoint"):
        RelationSegmenter.load(bad)


def test_foreign_checkpoint(tmp_path):
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    with pytest.raises(CheckpointError, match="glare.segmenter/1"):
        RelationSegmenter.load(other)


def test_truncated_state(tmp_path):
    seg = RelationSegmenter(widths=(8, 16, 32), threads=1).initialize(CONFIG)
    state = seg.state()
    state["state_dict"] = {k: v for i, (k, v) in enumerate(state["state_dict"].items()) if i % 2}
    path = tmp_path / "cut.pt"
    torch.save(state, path)
    with pytest.raises(CheckpointError, match="does not fit"):
        RelationSegmenter.load(path)


def test_not_fitted(pin_in_plate):
    assembly, _ = pin_in_plate
    pair = sample_pair(assembly, ["pin"], ["plate"], CONFIG, np.random.default_rng(0))
    with pytest.raises(NotFittedError, match="fit"):
        RelationSegmenter().predict(pair)


@pytest.mark.parametrize("kwargs, match", [({"widths": (0, 4, 4)}, "widths"), ({"epochs": 0}, "epochs"),
                                           ({"device": "tpu"}, "device")])
def test_bad_parameters(kwargs, match):
    with pytest.raises(InputError, match=match):
        RelationSegmenter(**kwargs).initialize(CONFIG)


@pytest.mark.skipif(torch.cuda.is_available(), reason="a GPU exists here")
def test_cuda_without_gpu_is_a_clear_error():
    with pytest.raises(InputError, match="no GPU"):
        RelationSegmenter(device="cuda").initialize(CONFIG)


def test_exported_checkpoint_predicts_like_the_best_weights(tmp_path, pin_in_plate):
    assembly, _ = pin_in_plate
    seg = RelationSegmenter(widths=(8, 16, 32), threads=1).initialize(CONFIG)
    seg.best_state_ = {k: v.clone() for k, v in seg.model_.state_dict().items()}
    full = RelationSegmenter.load(seg.save(tmp_path / "full.pt"), best=True)
    small = RelationSegmenter.load(seg.save(tmp_path / "ship.pt", resumable=False))
    assert (tmp_path / "ship.pt").stat().st_size < (tmp_path / "full.pt").stat().st_size
    pair = sample_pair(assembly, ["pin"], ["plate"], CONFIG, np.random.default_rng(0))
    assert np.allclose(full.predict_proba(pair), small.predict_proba(pair), atol=1e-6)


def test_fit_checkpoint_and_resume(tmp_path, pin_in_plate, stacked_boxes):
    from glare.learning.dataset import PairDataset, build_dataset

    build_dataset([pin_in_plate, stacked_boxes], tmp_path / "d", config=CONFIG, fractions=(1.0, 0.0, 0.0),
                  augment=False, negatives=0)
    data = PairDataset(tmp_path / "d", "train")
    saved = []
    seg = RelationSegmenter(widths=(8, 16, 32), epochs=1, batch_size=2, threads=1)
    seg.fit(data, validation=data, on_epoch=lambda m, r: saved.append(m.save(tmp_path / "m.pt")))
    assert seg.epoch_ == 1 and len(saved) == 1 and "val_miou" in seg.history_[0]
    again = RelationSegmenter.load(tmp_path / "m.pt")
    again.epochs = 2
    again.fit(data, warm_start=True)
    assert again.epoch_ == 2 and [h["epoch"] for h in again.history_] == [1, 2]
