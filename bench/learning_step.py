"""Training-step and inference time of the PointNet++ relation segmenter.

    python bench/learning_step.py --points 1024 --batch 16 --widths 32,64,128 --threads 1 --json step.json
    python bench/learning_step.py --data pairs/ --device cuda

Times, per configuration: sampling one pair with its FPS/ball-query indices (numpy, done
once per sample at dataset build time), one optimisation step on a batch (forward,
backward, Adam), and one inference forward pass. The batch comes from ``--data`` (a
``glare dataset`` folder) or is sampled from the built-in ``bolted_plate`` example.
Explicit seeds; prints a table and writes JSON with the command, commit and CPU.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from _provenance import git_commit as _git_commit, cpu as _cpu


def _example_batch(config, batch_size: int, seed: int):
    from glare import examples
    from glare.learning.pairs import sample_pair

    assembly, truth = examples.load("bolted_plate"), examples.truth("bolted_plate")
    pairs_names = sorted({tuple(r.parts) for r in truth.relations})
    rng = np.random.default_rng(seed)
    pairs, sample_s = [], []
    for i in range(batch_size):
        a, b = pairs_names[i % len(pairs_names)]
        t0 = time.perf_counter()
        pairs.append(sample_pair(assembly, [a], [b], config, rng, truth.between(a, b)))
        sample_s.append(time.perf_counter() - t0)
    levels = len(config.n_centres)
    batch = {
        "features": np.stack([p.features() for p in pairs]),
        "labels": np.stack([p.labels for p in pairs]).astype(np.int64),
        "centres": [np.stack([p.indices[l][0] for p in pairs]).astype(np.int64) for l in range(levels)],
        "groups": [np.stack([p.indices[l][1] for p in pairs]).astype(np.int64) for l in range(levels)],
    }
    return batch, statistics.median(sample_s)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, help="dataset folder (default: sample bolted_plate pairs)")
    parser.add_argument("--points", type=int, default=1024)
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--widths", default="16,32,64;32,64,128", help="';'-separated width sets")
    parser.add_argument("--cross-features", action="store_true")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)

    import torch

    from glare.learning.dataset import PairDataset
    from glare.learning.sampling import SampleConfig
    from glare.learning.train import RelationSegmenter

    torch.manual_seed(args.seed)
    if args.data:
        data = PairDataset(args.data, "train")
        config = data.config
        batch = data.batch(np.arange(min(args.batch, len(data))), args.cross_features)
        sample_s = float("nan")
    else:
        config = SampleConfig(n_points=args.points)
        batch, sample_s = _example_batch(config, args.batch, args.seed)
        if args.cross_features:
            raise SystemExit("--cross-features needs --data (the example batch has 7 channels)")
    rows = []
    for spec in args.widths.split(";"):
        widths = tuple(int(w) for w in spec.split(","))
        seg = RelationSegmenter(widths=widths, cross_features=args.cross_features, threads=args.threads,
                                device=args.device).initialize(config)
        params = sum(p.numel() for p in seg.model_.parameters())
        seg.train_step(batch)                       # warm-up: allocator, autograd graph
        steps = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            seg.train_step(batch)
            if args.device.startswith("cuda"):
                torch.cuda.synchronize()
            steps.append(time.perf_counter() - t0)
        infer = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            seg.predict_proba_batch(batch)
            infer.append(time.perf_counter() - t0)
        rows.append({"widths": list(widths), "parameters": params, "train_step_s": statistics.median(steps),
                     "inference_s": statistics.median(infer), "samples_per_s": len(batch["features"]) / statistics.median(steps)})
    print(f"{len(batch['features'])} x {config.n_points} points, {args.threads} thread(s), {args.device}; "
          f"sampling + indices per pair {sample_s:.3f} s")
    print(f"{'widths':>14} {'params':>9} {'train step s':>13} {'infer s':>9} {'samples/s':>10}")
    for r in rows:
        print(f"{','.join(map(str, r['widths'])):>14} {r['parameters']:>9} {r['train_step_s']:>13.3f} "
              f"{r['inference_s']:>9.3f} {r['samples_per_s']:>10.1f}")
    if args.json:
        args.json.write_text(json.dumps({
            "command": " ".join([sys.executable, *sys.argv]), "commit": _git_commit(), "cpu": _cpu(),
            "torch": torch.__version__, "batch": len(batch["features"]), "points": config.n_points,
            "threads": args.threads, "device": args.device, "sample_pair_s": sample_s, "rows": rows,
        }, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
