"""Training and inference: :class:`RelationSegmenter`, a scikit-learn-like estimator.

>>> seg = RelationSegmenter(widths=(16, 32, 64), epochs=5)   # doctest: +SKIP
>>> seg.fit(PairDataset("pairs", "train"))                    # doctest: +SKIP
>>> labels = seg.predict(pair)                                # doctest: +SKIP

``fit`` does no file I/O: checkpoints are written by the ``on_epoch`` callback (the
CLI's), and ``fit(..., warm_start=True)`` on a loaded estimator resumes training.
"""

from __future__ import annotations

import io
import logging
import math
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ..errors import CheckpointError, InputError
from .dataset import TOLERANCE_GROUPS, PairDataset
from .labels import CLASSES
from .pairs import Pair
from .sampling import SampleConfig
from .metrics import grouped_point_metrics
from .model import PointNet2Seg

__all__ = ["RelationSegmenter", "CHECKPOINT_FORMAT", "NotFittedError"]

log = logging.getLogger(__name__)

CHECKPOINT_FORMAT = "glare.segmenter/1"


class NotFittedError(InputError, AttributeError):
    """Raised by ``predict`` before ``fit`` or ``load``; subclass of the project's InputError."""


def _random_rotations(b: int, rng: np.random.Generator) -> np.ndarray:
    """(b, 3, 3) uniform random rotations (QR of Gaussian matrices, sign-fixed)."""
    q, r = np.linalg.qr(rng.standard_normal((b, 3, 3)))
    q = q * np.sign(np.diagonal(r, axis1=1, axis2=2))[:, None, :]
    det = np.linalg.det(q)
    q[:, :, 0] *= det[:, None]
    return q


class RelationSegmenter:
    """PointNet++ point labelling of part pairs: none, congruent, concentric, screwed.

    Parameters
    ----------
    widths : tuple of int
        Base width per set-abstraction level (see :class:`~glare.learning.model.PointNet2Seg`).
    cross_features : bool
        Add the 2 cross-part channels (distance to and normal alignment with the other part).
    epochs : int
    batch_size : int
    lr : float
        Adam learning rate, cosine-decayed per epoch to 5 % of it.
    weight_decay : float
    rotate : bool
        Rotate every training sample at random; sampling indices and cross features are
        rotation-invariant, so this augmentation is free.
    max_time_s : float, optional
        Stop training after this wall time (seconds); the epoch in progress ends early.
    epoch_size : int, optional
        Samples per epoch, drawn at random without replacement; default the whole
        dataset. Smaller epochs mean more frequent validation and checkpoints.
    device : {"cpu", "cuda"}
    threads : int, optional
        ``torch.set_num_threads`` during fit and predict; None leaves torch's default.
    seed : int

    Attributes
    ----------
    thresholds_ : dict of str to float
        Minimum confidence per relation type (``"congruent"``, ...) for learned
        extraction, set by :func:`glare.learning.calibrate.calibrate_thresholds` on a
        validation split and saved in the checkpoint; empty keeps every proposal.
    """

    def __init__(self, *, widths: tuple[int, ...] = (32, 64, 128), cross_features: bool = False, epochs: int = 20,
                 batch_size: int = 16, lr: float = 1e-3, weight_decay: float = 1e-4, rotate: bool = True,
                 max_time_s: float | None = None, epoch_size: int | None = None, device: str = "cpu",
                 threads: int | None = None, seed: int = 0):
        self.widths = tuple(widths)
        self.cross_features = cross_features
        self.epochs = epochs
        self.batch_size = batch_size
        self.lr = lr
        self.weight_decay = weight_decay
        self.rotate = rotate
        self.max_time_s = max_time_s
        self.epoch_size = epoch_size
        self.device = device
        self.threads = threads
        self.seed = seed

    _PARAMS = ("widths", "cross_features", "epochs", "batch_size", "lr", "weight_decay", "rotate",
               "max_time_s", "epoch_size", "device", "threads", "seed")

    def get_params(self) -> dict:
        return {k: getattr(self, k) for k in self._PARAMS}

    def __repr__(self) -> str:
        defaults = RelationSegmenter()
        changed = {k: v for k, v in self.get_params().items() if v != getattr(defaults, k)}
        return f"RelationSegmenter({', '.join(f'{k}={v!r}' for k, v in changed.items())})"

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        if not self.widths or any(int(w) < 1 for w in self.widths):
            raise InputError(f"widths must be positive integers, got {self.widths}")
        for name in ("epochs", "batch_size"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise InputError(f"{name} must be an integer >= 1, got {value!r}")
        if not self.lr > 0:
            raise InputError(f"lr must be > 0, got {self.lr}")
        if self.device not in ("cpu", "cuda") and not str(self.device).startswith("cuda:"):
            raise InputError(f"device must be 'cpu' or 'cuda', got {self.device!r}")
        if str(self.device).startswith("cuda") and not torch.cuda.is_available():
            raise InputError("device 'cuda' was asked for but torch sees no GPU; use --device cpu")

    def _torch_device(self) -> torch.device:
        self._validate()
        if self.threads:
            torch.set_num_threads(int(self.threads))
        return torch.device(self.device)

    def _new_model(self, config: SampleConfig) -> PointNet2Seg:
        if len(self.widths) != len(config.n_centres):
            raise InputError(
                f"widths has {len(self.widths)} levels but the dataset samples {len(config.n_centres)}; "
                "give one width per set-abstraction level"
            )
        return PointNet2Seg(in_channels=9 if self.cross_features else 7, n_classes=len(CLASSES),
                            widths=self.widths)

    def _tensors(self, batch: dict, device: torch.device) -> tuple:
        feats = torch.from_numpy(batch["features"]).to(device)
        centres = [torch.from_numpy(c).to(device) for c in batch["centres"]]
        groups = [torch.from_numpy(g).to(device) for g in batch["groups"]]
        return feats, centres, groups

    # ------------------------------------------------------------------ fit
    def fit(self, dataset: PairDataset, *, validation: PairDataset | None = None, warm_start: bool = False,
            on_step: Callable[[int, int, int, float], None] | None = None,
            on_epoch: Callable[["RelationSegmenter", dict], None] | None = None) -> "RelationSegmenter":
        """Train on `dataset`.

        Parameters
        ----------
        dataset : PairDataset
        validation : PairDataset, optional
            Scored after each epoch (at most 512 samples); the best epoch's weights
            by validation mIoU are kept in ``best_state_``.
        warm_start : bool
            Continue a fitted or loaded estimator from ``epoch_`` up to ``epochs``.
        on_step : callable(epoch, step, steps_per_epoch, loss), optional
        on_epoch : callable(self, record), optional
            After each epoch, with the history record; the place to save checkpoints.

        Returns
        -------
        self
        """
        device = self._torch_device()
        if len(dataset) == 0:
            raise InputError("the training dataset holds no samples")
        resume = warm_start and hasattr(self, "model_")
        if resume and self.sample_config_ != dataset.config:
            raise InputError("the dataset was sampled with another SampleConfig than the model; rebuild or retrain")
        if not resume:
            torch.manual_seed(self.seed)
            self.sample_config_ = dataset.config
            self.model_ = self._new_model(dataset.config).to(device)
            counts = dataset.class_counts().astype(float)
            freq = counts / max(counts.sum(), 1.0)
            # PointNet's semantic-segmentation weights: rare classes count more, bounded.
            self.class_weights_ = (1.0 / np.log(1.2 + freq)).tolist()
            self.optimizer_state_ = None
            self.epoch_ = 0
            self.history_ = []
            self.best_state_ = None
            self.best_score_ = -1.0
            self.thresholds_ = {}
        model = self.model_.to(device)
        optimizer = torch.optim.Adam(model.parameters(), lr=self.lr, weight_decay=self.weight_decay)
        if self.optimizer_state_ is not None:
            optimizer.load_state_dict(self.optimizer_state_)
        loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(self.class_weights_, dtype=torch.float32, device=device))
        rng = np.random.default_rng([self.seed, self.epoch_])
        started = time.perf_counter()
        per_epoch = len(dataset) if not self.epoch_size else min(self.epoch_size, len(dataset))
        steps = math.ceil(per_epoch / self.batch_size)
        while self.epoch_ < self.epochs:
            model.train()
            order = rng.permutation(len(dataset))[:per_epoch]
            total, seen, step_time, lr = 0.0, 0, 0.0, self.lr
            out_of_time = False
            for step in range(steps):
                index = order[step * self.batch_size:(step + 1) * self.batch_size]
                if len(index) < 2:          # BatchNorm needs two samples
                    continue
                lr = self._lr(self.epoch_ + step / steps, time.perf_counter() - started)
                for group in optimizer.param_groups:
                    group["lr"] = lr
                t0 = time.perf_counter()
                loss = self._train_step(model, optimizer, loss_fn, dataset.batch(index, self.cross_features),
                                        device, rng)
                step_time += time.perf_counter() - t0
                total += loss * len(index)
                seen += len(index)
                if on_step:
                    on_step(self.epoch_, step, steps, loss)
                if self.max_time_s is not None and time.perf_counter() - started > self.max_time_s:
                    out_of_time = True
                    break
            self.epoch_ += 1
            record = {"epoch": self.epoch_, "loss": total / max(seen, 1), "lr": lr, "samples": seen,
                      "step_s": step_time / max(1, math.ceil(seen / self.batch_size)),
                      "complete": not out_of_time}
            if validation is not None and len(validation):
                score = self.evaluate(validation, max_samples=512)["all"]
                record.update(val_miou=score["miou"], val_acc=score["overall_acc"])
                if score["miou"] > self.best_score_:
                    self.best_score_ = score["miou"]
                    self.best_state_ = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
            self.optimizer_state_ = optimizer.state_dict()
            self.history_.append(record)
            log.info("epoch %d: %s", self.epoch_, record)
            if on_epoch:
                on_epoch(self, record)
            if out_of_time:
                break
        return self

    def _lr(self, epochs_done: float, elapsed_s: float) -> float:
        """Cosine decay to 5 % over the run: by epochs, or by time when a time cap ends it first."""
        progress = epochs_done / self.epochs
        if self.max_time_s:
            progress = max(progress, elapsed_s / self.max_time_s)
        return self.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(progress, 1.0))))

    def _train_step(self, model, optimizer, loss_fn, batch: dict, device, rng) -> float:
        if self.rotate:
            rot = _random_rotations(len(batch["features"]), rng).astype(np.float32)
            f = batch["features"]
            f[..., 0:3] = np.einsum("bij,bnj->bni", rot, f[..., 0:3])
            f[..., 3:6] = np.einsum("bij,bnj->bni", rot, f[..., 3:6])
        feats, centres, groups = self._tensors(batch, device)
        labels = torch.from_numpy(batch["labels"]).to(device)
        optimizer.zero_grad(set_to_none=True)
        logits = model(feats, centres, groups)
        loss = loss_fn(logits.reshape(-1, logits.shape[-1]), labels.reshape(-1))
        loss.backward()
        optimizer.step()
        return float(loss.detach())

    def train_step(self, batch: dict) -> float:
        """One optimisation step on a prepared `batch` (see :meth:`PairDataset.batch`); for tests and timing."""
        self._check_fitted()
        device = self._torch_device()
        model = self.model_.to(device)
        if not hasattr(self, "_optimizer"):
            self._optimizer = torch.optim.Adam(model.parameters(), lr=self.lr, weight_decay=self.weight_decay)
        loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(self.class_weights_, dtype=torch.float32, device=device))
        model.train()
        saved, self.rotate = self.rotate, False
        try:
            return self._train_step(model, self._optimizer, loss_fn, {**batch, "features": batch["features"].copy()},
                                    device, None)
        finally:
            self.rotate = saved

    def initialize(self, config: SampleConfig) -> "RelationSegmenter":
        """An untrained network for `config` (uniform class weights); for tests and timing."""
        device = self._torch_device()
        torch.manual_seed(self.seed)
        self.sample_config_ = config
        self.model_ = self._new_model(config).to(device)
        self.class_weights_ = [1.0] * len(CLASSES)
        self.optimizer_state_, self.epoch_, self.history_ = None, 0, []
        self.best_state_, self.best_score_ = None, -1.0
        self.thresholds_ = {}
        return self

    # ------------------------------------------------------------------ inference
    def _check_fitted(self) -> None:
        if not hasattr(self, "model_"):
            raise NotFittedError("this RelationSegmenter is not fitted yet; call fit(dataset) or load a checkpoint")

    @torch.no_grad()
    def predict_proba_batch(self, batch: dict) -> np.ndarray:
        """(b, n, 4) float32 class probabilities for a prepared batch."""
        self._check_fitted()
        device = self._torch_device()
        model = self.model_.to(device)
        model.eval()
        feats, centres, groups = self._tensors(batch, device)
        return torch.softmax(model(feats, centres, groups), dim=-1).cpu().numpy()

    def predict_proba(self, pair: Pair) -> np.ndarray:
        """(n, 4) float32 class probabilities of the points of one sampled pair."""
        self._check_fitted()
        batch = {
            "features": pair.features(self.cross_features)[None],
            "centres": [c.astype(np.int64)[None] for c, _ in pair.indices],
            "groups": [g.astype(np.int64)[None] for _, g in pair.indices],
        }
        return self.predict_proba_batch(batch)[0]

    def predict(self, pair: Pair) -> np.ndarray:
        """(n,) int class per point of one sampled pair (index into ``CLASSES``)."""
        return self.predict_proba(pair).argmax(axis=1)

    def predict_dataset(self, dataset: PairDataset, max_samples: int | None = None,
                        batch_size: int = 32) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """True labels (s, n), predicted labels (s, n) and tolerance groups (s,) of a split."""
        self._check_fitted()
        index = np.arange(len(dataset))
        if max_samples is not None and len(index) > max_samples:
            index = np.random.default_rng(0).choice(index, max_samples, replace=False)
        truth, pred = [], []
        for start in range(0, len(index), batch_size):
            batch = dataset.batch(index[start:start + batch_size], self.cross_features)
            pred.append(self.predict_proba_batch(batch).argmax(axis=2))
            truth.append(batch["labels"])
        return np.concatenate(truth), np.concatenate(pred), dataset.tolerance_group[index]

    def evaluate(self, dataset: PairDataset, max_samples: int | None = None) -> dict:
        """Point metrics on `dataset`: ``{"all": ..., "none": ..., "f": ..., ...}`` per tolerance group."""
        truth, pred, groups = self.predict_dataset(dataset, max_samples)
        return grouped_point_metrics(truth, pred, groups, TOLERANCE_GROUPS, len(CLASSES))

    def use_best(self) -> "RelationSegmenter":
        """Switch to the weights of the best validation epoch, if one was recorded."""
        self._check_fitted()
        if self.best_state_ is not None:
            self.model_.load_state_dict(self.best_state_)
        return self

    # ------------------------------------------------------------------ checkpoints
    def state(self, *, resumable: bool = True) -> dict:
        """Everything a checkpoint holds (plain types and tensors, loadable with ``weights_only``).

        With ``resumable=False`` the optimiser state and the last epoch's weights are left
        out: the best validation weights alone, a third of the size, for shipping.
        """
        self._check_fitted()
        if not resumable:
            best = self.best_state_ or {k: v.detach().cpu() for k, v in self.model_.state_dict().items()}
            return {**self.state(), "state_dict": best, "best_state_dict": None, "optimizer": None}
        return {
            "format": CHECKPOINT_FORMAT,
            "params": {**self.get_params(), "widths": list(self.widths)},
            "sample_config": self.sample_config_.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in self.model_.state_dict().items()},
            "best_state_dict": self.best_state_,
            "best_score": self.best_score_,
            "optimizer": self.optimizer_state_,
            "epoch": self.epoch_,
            "history": self.history_,
            "class_weights": list(self.class_weights_),
            "thresholds": dict(self.thresholds_),
        }

    def save(self, path, *, resumable: bool = True) -> Path:
        """Write a checkpoint atomically (temporary file, then rename); see :meth:`state`."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        torch.save(self.state(resumable=resumable), buffer)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as handle:
                handle.write(buffer.getvalue())
            os.chmod(tmp, 0o644)           # mkstemp makes it private; a model file is shared
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    @classmethod
    def load(cls, path, *, device: str | None = None, best: bool = False) -> "RelationSegmenter":
        """Read a checkpoint written by :meth:`save`.

        Parameters
        ----------
        path : path
        device : str, optional
            Overrides the device the model was trained on.
        best : bool
            Load the best validation epoch's weights instead of the last ones.

        Raises
        ------
        CheckpointError
            When the file is missing, not a torch file, not a glare segmenter, or its
            weights do not fit the architecture it declares.
        """
        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"model checkpoint {path} does not exist; train one with `glare train --data DIR -o {path}`")
        try:
            data = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises pickle, zip and runtime errors alike
            raise CheckpointError(f"{path} is not a readable model checkpoint ({type(exc).__name__}: {exc}); "
                                  "retrain it or copy it again") from None
        if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
            found = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise CheckpointError(f"{path} is not a {CHECKPOINT_FORMAT} checkpoint (found {found!r})")
        try:
            params = dict(data["params"])
            params["widths"] = tuple(params["widths"])
            if device is not None:
                params["device"] = device
            seg = cls(**params)
            seg.sample_config_ = SampleConfig.from_dict(data["sample_config"])
            seg.model_ = seg._new_model(seg.sample_config_)
            seg.model_.load_state_dict(data["best_state_dict"] if best and data.get("best_state_dict") else data["state_dict"])
            seg.best_state_ = data.get("best_state_dict")
            seg.best_score_ = float(data.get("best_score", -1.0))
            seg.optimizer_state_ = data.get("optimizer")
            seg.epoch_ = int(data["epoch"])
            seg.history_ = list(data.get("history", []))
            seg.class_weights_ = list(data["class_weights"])
            seg.thresholds_ = {str(k): float(v) for k, v in data.get("thresholds", {}).items()}
        except (KeyError, TypeError, ValueError, RuntimeError) as exc:
            raise CheckpointError(f"{path} has a {CHECKPOINT_FORMAT} header but its content does not fit "
                                  f"({type(exc).__name__}: {exc}); retrain it") from None
        seg.model_.to(seg._torch_device())
        return seg
