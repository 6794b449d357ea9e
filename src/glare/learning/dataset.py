"""Datasets of labelled pairs on disk, and the corpora they are built from.

On disk (``glare.pairs/1``): ``dataset.json`` plus ``.npz`` shards per split; the
split is by assembly, never by pair, so no assembly leaks from train into test.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import InputError, MissingPathError
from ..model.assembly import Assembly
from ..model.relation import RelationalModel
from .labels import CLASSES
from .ops import cross_part_features
from .pairs import Pair, augmentation_offsets, candidate_pairs, sample_pair
from .sampling import SampleConfig

__all__ = ["TOLERANCE_GROUPS", "FORMAT", "build_dataset", "PairDataset", "load_corpus_item", "corpus_folders"]

log = logging.getLogger(__name__)

#: Group of a sample: the unmoved pair ("none"), the ISO 2768 class of its shift, a pair
#: with a neighbouring part merged into side 1, or a nearby pair without relations.
TOLERANCE_GROUPS = ("none", "f", "m", "c", "v", "merged", "negative")
FORMAT = "glare.pairs/1"


def corpus_folders(source) -> list[Path]:
    """Assembly folders of a corpus (each holding ``relations.json``), sorted by name."""
    root = Path(source)
    if not root.is_dir():
        raise MissingPathError(f"corpus folder {root} does not exist; generate one with `glare generate -o {root}`")
    folders = sorted(p.parent for p in root.glob("*/relations.json"))
    if (root / "relations.json").is_file():
        folders = [root]
    if not folders:
        raise InputError(f"{root} holds no assembly folders with a relations.json (glare.relations/1)")
    return folders


def load_corpus_item(folder: Path) -> tuple[Assembly, RelationalModel]:
    """An assembly folder and its true relations.

    A single STEP file in the folder is preferred over the per-part meshes: its B-rep
    faces let extraction map points back to exact planes and cylinders.
    """
    from ..errors import RelationsFileError
    from ..io import load_assembly, read_relations

    folder = Path(folder)
    steps = sorted([*folder.glob("*.step"), *folder.glob("*.stp")])
    if len(steps) == 1:
        assembly = load_assembly(steps[0])
        try:
            return assembly, read_relations(folder / "relations.json", assembly)
        except RelationsFileError as exc:
            log.info("%s: STEP part names do not fit relations.json (%s); using the meshes", folder, exc)
    assembly = load_assembly(folder)
    return assembly, read_relations(folder / "relations.json", assembly)


_BASE_KEYS = ("xyz", "normals", "side", "labels")


class _ShardWriter:
    def __init__(self, root: Path, split: str, config: SampleConfig, shard_size: int):
        self.root, self.split, self.config, self.shard_size = root, split, config, shard_size
        self.files: list[str] = []
        self.counts = np.zeros(len(CLASSES), np.int64)
        self.n_samples = 0
        self._reset()

    def _reset(self) -> None:
        self.base = {k: [] for k in _BASE_KEYS}
        self.idx: list[list] = []
        self.meta: list[str] = []
        self.samples = {"base": [], "side": [], "offset": [], "tol": [], "cross": []}

    def add(self, pair: Pair, assembly_name: str, variants: list[tuple[int, str, np.ndarray]],
            kind: str = "none") -> None:
        b = len(self.meta)
        self.base["xyz"].append(pair.xyz)
        self.base["normals"].append(pair.normals.astype(np.float16))
        self.base["side"].append(pair.side)
        self.base["labels"].append(pair.labels)
        self.idx.append(pair.indices)
        self.meta.append(f"{assembly_name}|{'+'.join(pair.names[0])}|{'+'.join(pair.names[1])}")
        rows = [(-1, kind, np.zeros(3))] + variants
        for side, cls, offset in rows:
            xyz = pair.xyz.copy()
            shift = (offset / pair.scale).astype(np.float32)
            if side >= 0:
                xyz[pair.side == side] += shift
            self.samples["base"].append(b)
            self.samples["side"].append(side)
            self.samples["offset"].append(shift)
            self.samples["tol"].append(TOLERANCE_GROUPS.index(cls))
            self.samples["cross"].append(cross_part_features(xyz, pair.normals, pair.side).astype(np.float16))
            self.counts += np.bincount(pair.labels, minlength=len(CLASSES))
            self.n_samples += 1
        if len(self.meta) >= self.shard_size:
            self.flush()

    def flush(self) -> None:
        if not self.meta:
            return
        arrays = {k: np.stack(v) for k, v in self.base.items()}
        for level in range(len(self.config.n_centres)):
            arrays[f"centres{level}"] = np.stack([i[level][0] for i in self.idx])
            arrays[f"groups{level}"] = np.stack([i[level][1] for i in self.idx])
        arrays["meta"] = np.array(self.meta)
        arrays["sample_base"] = np.array(self.samples["base"], np.int32)
        arrays["sample_side"] = np.array(self.samples["side"], np.int8)
        arrays["sample_offset"] = np.stack(self.samples["offset"]).astype(np.float32)
        arrays["sample_tol"] = np.array(self.samples["tol"], np.int8)
        arrays["sample_cross"] = np.stack(self.samples["cross"])
        name = f"{self.split}-{len(self.files):04d}.npz"
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=self.root)
        with os.fdopen(fd, "wb") as handle:
            np.savez_compressed(handle, **arrays)
        os.chmod(tmp, 0o644)               # mkstemp makes it private; shards are shared data
        os.replace(tmp, self.root / name)
        self.files.append(name)
        self._reset()


def _neighbour(model: RelationalModel, a: str, b: str, rng: np.random.Generator) -> str | None:
    """A part related to `b` but not to `a`, to merge into side 1."""
    options = sorted({r.other(b) for r in model.of_part(b)} - {a} - {r.other(a) for r in model.of_part(a)})
    return options[int(rng.integers(len(options)))] if options else None


def build_dataset(source, out_dir, *, config: SampleConfig = SampleConfig(), seed: int = 0,
                  fractions: tuple[float, float, float] = (0.8, 0.1, 0.1), augment: bool = True,
                  neighbours: bool = True, negatives: int = 2, shard_size: int = 256,
                  max_pairs: int | None = None,
                  progress: Callable[[int, int, str], None] | None = None) -> dict:
    """Build a ``glare.pairs/1`` dataset from assemblies with true relations.

    Parameters
    ----------
    source : path or sequence of (Assembly, RelationalModel)
        A corpus folder (one sub-folder per assembly with ``relations.json``, as
        ``glare generate`` writes) or assemblies in memory.
    out_dir : path
        Created; shards and ``dataset.json`` go here.
    config : SampleConfig
    seed : int
        Seeds the split and all sampling.
    fractions : (float, float, float)
        Train, validation and test shares of the assemblies (by assembly, never by pair).
    augment : bool
        Add the 16 ISO 2768 variants of every related pair.
    neighbours : bool
        Add one sample per related pair with a neighbouring part merged into side 1.
    negatives : int
        Per assembly, up to this many nearby pairs without relations (all points none).
    max_pairs : int, optional
        Cap on related pairs per assembly (random subset), for very large assemblies.
    progress : callable(done, total, name), optional

    Returns
    -------
    dict
        The ``dataset.json`` content.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(source, (str, os.PathLike)):
        folders = corpus_folders(source)
        items = [(f.name, f) for f in folders]
    else:
        items = [(a.name, (a, m)) for a, m in source]
    if not items:
        raise InputError("build_dataset needs at least one assembly")
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(items))
    n_train = max(1, int(round(fractions[0] * len(items))))
    n_val = int(round(fractions[1] * len(items)))
    split_of = {}
    for rank, i in enumerate(order):
        split_of[i] = "train" if rank < n_train else "val" if rank < n_train + n_val else "test"
    writers = {s: _ShardWriter(out, s, config, shard_size) for s in ("train", "val", "test")}
    assemblies = {"train": [], "val": [], "test": []}
    skipped = []
    for done, (i, (name, item)) in enumerate(zip(range(len(items)), items)):
        if progress:
            progress(done, len(items), name)
        try:
            assembly, model = load_corpus_item(item) if isinstance(item, Path) else item
        except InputError as exc:
            log.warning("skipping %s: %s", name, exc)
            skipped.append(f"{name}: {exc}")
            continue
        split = split_of[i]
        assemblies[split].append(assembly.name)
        item_rng = np.random.default_rng([seed, i])
        _add_assembly(writers[split], assembly, model, config, item_rng, augment=augment,
                      neighbours=neighbours, negatives=negatives, max_pairs=max_pairs)
    for w in writers.values():
        w.flush()
    info = {
        "format": FORMAT,
        "config": config.to_dict(),
        "seed": seed,
        "classes": list(CLASSES),
        "tolerance_groups": list(TOLERANCE_GROUPS),
        "augment": augment, "neighbours": neighbours, "negatives": negatives,
        "splits": {
            s: {"shards": w.files, "samples": w.n_samples, "assemblies": assemblies[s],
                "point_counts": w.counts.tolist()}
            for s, w in writers.items()
        },
        "skipped": skipped,
    }
    (out / "dataset.json").write_text(json.dumps(info, indent=1) + "\n", encoding="utf-8")
    if progress:
        progress(len(items), len(items), "")
    return info


def _add_assembly(writer: _ShardWriter, assembly: Assembly, model: RelationalModel, config: SampleConfig,
                  rng: np.random.Generator, *, augment: bool, neighbours: bool, negatives: int,
                  max_pairs: int | None) -> None:
    related = sorted({tuple(r.parts) for r in model.relations})
    if max_pairs is not None and len(related) > max_pairs:
        related = [related[i] for i in sorted(rng.choice(len(related), max_pairs, replace=False))]
    for a, b in related:
        pair_relations = model.between(a, b)
        pair = sample_pair(assembly, [a], [b], config, rng, pair_relations)
        variants = augmentation_offsets(assembly, pair_relations, a, b, rng) if augment else []
        writer.add(pair, assembly.name, variants)
        if neighbours:
            c = _neighbour(model, a, b, rng)
            if c is not None:
                merged = sample_pair(assembly, [a], [b, c], config, rng, model.relations)
                writer.add(merged, assembly.name, [], "merged")
    if negatives:
        linked = {frozenset(r.parts) for r in model.relations}
        unrelated = [p for p in candidate_pairs(assembly) if frozenset(p) not in linked]
        for k in rng.permutation(len(unrelated))[:negatives]:
            a, b = unrelated[k]
            writer.add(sample_pair(assembly, [a], [b], config, rng, ()), assembly.name, [], "negative")


class PairDataset:
    """One split of a ``glare.pairs/1`` dataset, held in memory.

    Parameters
    ----------
    root : path
        The dataset folder (with ``dataset.json``).
    split : {"train", "val", "test"}

    Attributes
    ----------
    config : SampleConfig
    tolerance_group : (s,) int8
        Index into :data:`TOLERANCE_GROUPS` per sample.
    meta : (b,) str
        ``assembly|side0|side1`` per base pair.
    sample_base : (s,) int
        Base pair of each sample.
    """

    def __init__(self, root, split: str = "train"):
        root = Path(root)
        info_path = root / "dataset.json"
        if not info_path.is_file():
            raise MissingPathError(f"{root} is not a dataset (no dataset.json); build one with `glare dataset`")
        try:
            info = json.loads(info_path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise InputError(f"{info_path} is not valid JSON: {exc}") from None
        if info.get("format") != FORMAT:
            raise InputError(f"{info_path}: format must be {FORMAT!r}, got {info.get('format')!r}")
        if split not in info["splits"]:
            raise InputError(f"unknown split {split!r}; use one of {', '.join(info['splits'])}")
        self.root, self.split, self.info = root, split, info
        self.config = SampleConfig.from_dict(info["config"])
        levels = len(self.config.n_centres)
        parts: dict[str, list] = {}
        offset = 0
        for name in info["splits"][split]["shards"]:
            try:
                with np.load(root / name, allow_pickle=False) as shard:
                    data = {k: shard[k] for k in shard.files}
            except (OSError, ValueError, KeyError) as exc:
                raise InputError(f"dataset shard {root / name} is unreadable ({exc}); rebuild the dataset") from None
            data["sample_base"] = data["sample_base"] + offset
            offset += len(data["meta"])
            for k, v in data.items():
                parts.setdefault(k, []).append(v)
        if not parts:
            raise InputError(f"split {split!r} of {root} is empty; use more assemblies or other fractions")
        arrays = {k: np.concatenate(v) for k, v in parts.items()}
        self.xyz, self.normals = arrays["xyz"], arrays["normals"].astype(np.float32)
        self.side, self.labels = arrays["side"], arrays["labels"]
        # int16 in memory too; batches widen them to int64 for torch's indexing.
        self.centres = [arrays[f"centres{l}"] for l in range(levels)]
        self.groups = [arrays[f"groups{l}"] for l in range(levels)]
        self.meta = arrays["meta"]
        self.sample_base, self.sample_side = arrays["sample_base"], arrays["sample_side"]
        self.sample_offset, self.tolerance_group = arrays["sample_offset"], arrays["sample_tol"]
        self.cross = arrays["sample_cross"]

    def __len__(self) -> int:
        return len(self.sample_base)

    @property
    def assemblies(self) -> list[str]:
        return list(self.info["splits"][self.split]["assemblies"])

    def class_counts(self) -> np.ndarray:
        """(4,) int: points per class over all samples."""
        return np.bincount(self.labels[self.sample_base].reshape(-1), minlength=len(CLASSES))

    def batch(self, index, cross: bool = False) -> dict:
        """Arrays of the samples `index` for the network.

        Returns
        -------
        dict
            ``features`` (b, n, 7 or 9) float32, ``labels`` (b, n) int64,
            ``centres`` list of (b, m_l) int64, ``groups`` list of (b, m_l, k_l) int64,
            ``tolerance`` (b,) int.
        """
        index = np.asarray(index, dtype=np.int64)
        base = self.sample_base[index]
        xyz = self.xyz[base].copy()
        side = self.side[base]
        moved = (side == self.sample_side[index][:, None])          # side -1 matches nothing
        xyz += moved[:, :, None] * self.sample_offset[index][:, None, :]
        features = [xyz, self.normals[base], side[:, :, None].astype(np.float32)]
        if cross:
            features.append(self.cross[index].astype(np.float32))
        return {
            "features": np.concatenate(features, axis=2),
            "labels": self.labels[base].astype(np.int64),
            "centres": [c[base].astype(np.int64) for c in self.centres],
            "groups": [g[base].astype(np.int64) for g in self.groups],
            "tolerance": self.tolerance_group[index],
        }
