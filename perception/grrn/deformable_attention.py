"""Multi-scale deformable attention (Zhu et al., Deformable DETR), in pure PyTorch.

Each query looks at only `points` locations per head and level, placed around its reference
point by learned offsets, and sums the bilinearly sampled values with learned weights
(softmax over levels × points). Sampling is `F.grid_sample` or, without gradients, one `F.embedding_bag`,
so no compiled kernel is needed.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

# The four bilinear corners of a sample, as offsets from its floor cell: (x, y) = (0,0), (1,0), (0,1), (1,1).
_CORNER_DX = (0.0, 1.0, 0.0, 1.0)
_CORNER_DY = (0.0, 0.0, 1.0, 1.0)


def ms_deform_attn(
    value: torch.Tensor,
    spatial_shapes: list[tuple[int, int]],
    sampling_locations: torch.Tensor,
    attention_weights: torch.Tensor,
) -> torch.Tensor:
    """The attention core.

    value (N, S, M, D) with S = Σ Hₗ·Wₗ; sampling_locations (N, Lq, M, L, P, 2) as (x, y) in [0, 1];
    attention_weights (N, Lq, M, L, P), already softmaxed over L·P. Returns (N, Lq, M·D).

    Bilinear sampling as `F.grid_sample(align_corners=False, padding_mode="zeros")` does it: pixel centres at
    (k + 0.5) / size, corners outside the map count zero. Two ways to the same sums (they agree to float
    rounding): when a gradient is wanted, grid_sample level by level; otherwise one `F.embedding_bag`.
    On one CPU thread the bag is 3× faster forward (the encoder's 1,020 queries: 6.5 against 21 ms a layer),
    but its backward sorts a million indices and a training step of 4 images took 10 % longer with it.
    """
    if torch.is_grad_enabled() and any(t.requires_grad for t in (value, sampling_locations, attention_weights)):
        return _sampled_level_by_level(value, spatial_shapes, sampling_locations, attention_weights)
    return _one_weighted_sum(value, spatial_shapes, sampling_locations, attention_weights)


def _sampled_level_by_level(
    value: torch.Tensor,
    spatial_shapes: list[tuple[int, int]],
    sampling_locations: torch.Tensor,
    attention_weights: torch.Tensor,
) -> torch.Tensor:
    """grid_sample each level at its samples, weight them and sum (training: the faster backward)."""
    n, _, m, d = value.shape
    _, lq, _, n_levels, p, _ = sampling_locations.shape
    values = value.split([h * w for h, w in spatial_shapes], dim=1)
    grids = 2 * sampling_locations - 1  # grid_sample wants [−1, 1]
    weights = attention_weights.transpose(1, 2).reshape(n * m, 1, lq, n_levels, p)
    out = None
    for lvl, (h, w) in enumerate(spatial_shapes):
        v = values[lvl].flatten(2).transpose(1, 2).reshape(n * m, d, h, w)
        g = grids[:, :, :, lvl].transpose(1, 2).flatten(0, 1)  # (N·M, Lq, P, 2)
        sampled = F.grid_sample(v, g, mode="bilinear", padding_mode="zeros", align_corners=False)  # (N·M, D, Lq, P)
        # Weighting level by level (rather than stacking all levels first) halves the time on CPU.
        term = (sampled * weights[:, :, :, lvl]).sum(-1)  # (N·M, D, Lq)
        out = term if out is None else out + term
    return out.view(n, m * d, lq).transpose(1, 2).contiguous()


def _one_weighted_sum(
    value: torch.Tensor,
    spatial_shapes: list[tuple[int, int]],
    sampling_locations: torch.Tensor,
    attention_weights: torch.Tensor,
) -> torch.Tensor:
    """Every sample's four corners, weighted by their bilinear weight times the sample's attention weight,
    in one weighted sum per query and head: `F.embedding_bag` over the flattened values (inference)."""
    n, s, m, d = value.shape
    _, lq, _, n_levels, p, _ = sampling_locations.shape
    dtype = sampling_locations.dtype
    if n * m * s > 2.0 / torch.finfo(dtype).eps:  # integers stay exact up to 2 / eps (2²⁴ in float32)
        raise ValueError(f"{n}·{m}·{s} value rows: too many to index exactly in {dtype}")
    table = value.permute(0, 2, 1, 3).reshape(n * m * s, d)  # row (n·M + m)·S + token
    # Per level, as (L, 1, 1) to broadcast over (…, L, P, 4); row numbers are exact integers in `dtype`.
    sizes = torch.tensor(spatial_shapes, dtype=dtype, device=value.device)
    h, w = sizes[:, 0].view(n_levels, 1, 1), sizes[:, 1].view(n_levels, 1, 1)
    tokens = [hl * wl for hl, wl in spatial_shapes]
    starts = torch.tensor([sum(tokens[:k]) for k in range(n_levels)], dtype=dtype, device=value.device)
    starts = starts.view(n_levels, 1, 1)
    dx = torch.tensor(_CORNER_DX, dtype=dtype, device=value.device)
    dy = torch.tensor(_CORNER_DY, dtype=dtype, device=value.device)
    # One bag per (n, m, query): L·P samples × 4 corners.
    loc = sampling_locations.permute(0, 2, 1, 3, 4, 5)  # (N, M, Lq, L, P, 2)
    attn = attention_weights.permute(0, 2, 1, 3, 4)[..., None]  # (N, M, Lq, L, P, 1)
    x = loc[..., 0, None] * w - 0.5
    y = loc[..., 1, None] * h - 0.5
    xi, yi = x.floor() + dx, y.floor() + dy  # (N, M, Lq, L, P, 4)
    bilinear = (1 - (x - xi).abs()) * (1 - (y - yi).abs())
    inside = (xi >= 0) & (xi <= w - 1) & (yi >= 0) & (yi <= h - 1)
    weights = torch.where(inside, bilinear * attn, 0.0)
    # A corner outside the map (or of a NaN location) reads its bag's first row, with weight 0.
    rows = (torch.arange(n * m, dtype=dtype, device=value.device) * s).view(n, m, 1, 1, 1, 1)
    rows = rows + torch.where(inside, starts + yi * w + xi, 0.0)
    per_bag = n_levels * p * 4
    out = F.embedding_bag(
        rows.long().reshape(-1, per_bag), table, per_sample_weights=weights.reshape(-1, per_bag), mode="sum"
    )  # (N·M·Lq, D)
    return out.view(n, m, lq, d).permute(0, 2, 1, 3).reshape(n, lq, m * d)


class MSDeformAttn(nn.Module):
    """Deformable attention over `levels` feature maps with `heads` heads and `points` samples."""

    def __init__(self, d_model: int = 256, levels: int = 4, heads: int = 8, points: int = 4):
        super().__init__()
        if d_model % heads:
            raise ValueError(f"d_model {d_model} must be divisible by heads {heads}")
        self.d_model, self.levels, self.heads, self.points = d_model, levels, heads, points
        self.sampling_offsets = nn.Linear(d_model, heads * levels * points * 2)
        self.attention_weights = nn.Linear(d_model, heads * levels * points)
        self.value_proj = nn.Linear(d_model, d_model)
        self.output_proj = nn.Linear(d_model, d_model)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        # Offsets start as a circle of directions, one per head, the k-th point k steps out;
        # attention weights start at zero, so every sample counts the same at first.
        nn.init.zeros_(self.sampling_offsets.weight)
        thetas = torch.arange(self.heads, dtype=torch.float32) * (2.0 * math.pi / self.heads)
        grid = torch.stack([thetas.cos(), thetas.sin()], -1)
        grid = grid / grid.abs().max(-1, keepdim=True)[0]
        grid = grid.view(self.heads, 1, 1, 2).repeat(1, self.levels, self.points, 1)
        for k in range(self.points):
            grid[:, :, k, :] *= k + 1
        with torch.no_grad():
            self.sampling_offsets.bias.copy_(grid.view(-1))
        nn.init.zeros_(self.attention_weights.weight)
        nn.init.zeros_(self.attention_weights.bias)
        nn.init.xavier_uniform_(self.value_proj.weight)
        nn.init.zeros_(self.value_proj.bias)
        nn.init.xavier_uniform_(self.output_proj.weight)
        nn.init.zeros_(self.output_proj.bias)

    def forward(
        self,
        query: torch.Tensor,
        reference_points: torch.Tensor,
        value_input: torch.Tensor,
        spatial_shapes: list[tuple[int, int]],
    ) -> torch.Tensor:
        """query (N, Lq, C); reference_points (N, Lq, L, 2) points or (N, Lq, L, 4) boxes, in [0, 1];
        value_input (N, S, C) the flattened levels. Returns (N, Lq, C)."""
        n, lq, _ = query.shape
        s = value_input.shape[1]
        if s != sum(h * w for h, w in spatial_shapes):
            raise ValueError(f"value has {s} tokens, spatial shapes {spatial_shapes} give a different count")
        m, lv, p = self.heads, self.levels, self.points
        value = self.value_proj(value_input).view(n, s, m, self.d_model // m)
        offsets = self.sampling_offsets(query).view(n, lq, m, lv, p, 2)
        weights = self.attention_weights(query).view(n, lq, m, lv * p).softmax(-1).view(n, lq, m, lv, p)
        if reference_points.shape[-1] == 2:
            # Offsets are in pixels of each level: divide by (W, H).
            normaliser = torch.tensor([[w, h] for h, w in spatial_shapes], dtype=query.dtype, device=query.device)
            loc = reference_points[:, :, None, :, None, :] + offsets / normaliser[None, None, None, :, None, :]
        elif reference_points.shape[-1] == 4:
            # Offsets are relative to the reference box: ±half its size at the outermost point.
            loc = (
                reference_points[:, :, None, :, None, :2]
                + offsets / p * reference_points[:, :, None, :, None, 2:] * 0.5
            )
        else:
            raise ValueError(f"reference_points must end in 2 or 4 values, got {tuple(reference_points.shape)}")
        return self.output_proj(ms_deform_attn(value, spatial_shapes, loc, weights))
