"""PointNet++ SSG semantic segmentation in pure PyTorch, on precomputed indices.

Qi et al. 2017, single-scale grouping: set-abstraction levels (sample centres, group a
ball around each, shared MLP, max-pool) then feature propagation back to every point
(inverse-distance interpolation from the 3 nearest coarse points, skip links, MLP).
Farthest point sampling and ball query, the slow parts on a CPU, come precomputed with
each sample (:func:`glare.learning.ops.precompute_indices`); only the cheap 3-NN
interpolation runs here. No custom CUDA ops, so ``device="cuda"`` works where a GPU
exists and nothing needs one.
"""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["PointNet2Seg", "gather_points"]


def gather_points(values: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """Rows of `values` per batch element.

    Parameters
    ----------
    values : (b, n, c) tensor
    index : (b, ...) int64 tensor
        Into the n axis.

    Returns
    -------
    (b, ..., c) tensor
    """
    b = values.shape[0]
    batch = torch.arange(b, device=values.device).view(b, *([1] * (index.dim() - 1)))
    return values[batch, index]


class _SharedMLP(nn.Module):
    """Linear + BatchNorm + ReLU layers applied to the last axis of any-rank input."""

    def __init__(self, channels: list[int]):
        super().__init__()
        layers: list[nn.Module] = []
        for c_in, c_out in zip(channels[:-1], channels[1:]):
            layers += [nn.Linear(c_in, c_out, bias=False), nn.BatchNorm1d(c_out), nn.ReLU(inplace=True)]
        self.net = nn.Sequential(*layers)
        self.out_channels = channels[-1]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        shape = x.shape
        return self.net(x.reshape(-1, shape[-1])).reshape(*shape[:-1], self.out_channels)


class PointNet2Seg(nn.Module):
    """PointNet++ SSG segmentation network for part pairs.

    Parameters
    ----------
    in_channels : int
        7 (xyz, normal, side label) or 9 with the cross-part channels.
    n_classes : int
        4: none, congruent, concentric, screwed.
    widths : tuple of int
        Base width per set-abstraction level; level l's MLP is ``(w, w, 2w)`` and the
        propagation MLPs mirror them. ``(32, 64, 128)`` has about 0.4 M parameters.
    dropout : float
        Before the classifier.

    Notes
    -----
    ``forward(features, centres, groups)`` takes ``features`` (b, n, in_channels) whose
    first three channels are the normalised xyz, and per level ``centres[l]`` (b, m_l)
    and ``groups[l]`` (b, m_l, k_l) indexing level l - 1. It returns logits
    (b, n, n_classes).
    """

    def __init__(self, in_channels: int = 7, n_classes: int = 4, widths: tuple[int, ...] = (32, 64, 128),
                 dropout: float = 0.3):
        super().__init__()
        self.in_channels, self.n_classes, self.widths = in_channels, n_classes, tuple(widths)
        self.sa = nn.ModuleList()
        skip = [in_channels]
        c = in_channels
        for w in widths:
            self.sa.append(_SharedMLP([c + 3, w, w, 2 * w]))
            c = 2 * w
            skip.append(c)
        self.fp = nn.ModuleList()
        # Propagate from the deepest level down to the input points.
        for level in range(len(widths), 0, -1):
            out = skip[level - 1] if level > 1 else 2 * widths[0]
            out = max(out, 2 * widths[0])
            self.fp.append(_SharedMLP([c + skip[level - 1], out, out]))
            c = out
        self.head = nn.Sequential(
            nn.Linear(c, c, bias=False), nn.BatchNorm1d(c), nn.ReLU(inplace=True),
            nn.Dropout(dropout), nn.Linear(c, n_classes),
        )

    def forward(self, features: torch.Tensor, centres: list[torch.Tensor], groups: list[torch.Tensor]) -> torch.Tensor:
        xyz = [features[..., :3]]
        feats = [features]
        for level, mlp in enumerate(self.sa):
            prev_xyz, prev_feat = xyz[-1], feats[-1]
            centre_xyz = gather_points(prev_xyz, centres[level])                  # (b, m, 3)
            grouped_xyz = gather_points(prev_xyz, groups[level]) - centre_xyz.unsqueeze(2)
            grouped = torch.cat([grouped_xyz, gather_points(prev_feat, groups[level])], dim=-1)
            feats.append(mlp(grouped).max(dim=2).values)                        # (b, m, c)
            xyz.append(centre_xyz)
        x = feats[-1]
        for step, mlp in enumerate(self.fp):
            level = len(self.sa) - step                                         # coarse level
            x = torch.cat([_interpolate(xyz[level - 1], xyz[level], x), feats[level - 1]], dim=-1)
            x = mlp(x)
        b, n, c = x.shape
        return self.head(x.reshape(b * n, c)).reshape(b, n, self.n_classes)


def _interpolate(fine_xyz: torch.Tensor, coarse_xyz: torch.Tensor, coarse_feat: torch.Tensor) -> torch.Tensor:
    """Inverse-distance weighted features of the 3 nearest coarse points, at fine points."""
    k = min(3, coarse_xyz.shape[1])
    dist = torch.cdist(fine_xyz, coarse_xyz)                                    # (b, n, m)
    d, idx = dist.topk(k, dim=-1, largest=False)
    weight = 1.0 / (d + 1e-8)
    weight = weight / weight.sum(dim=-1, keepdim=True)
    return (gather_points(coarse_feat, idx) * weight.unsqueeze(-1)).sum(dim=2)
