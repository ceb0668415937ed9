"""Deformable DETR's multi-scale transformer: level projections, encoder, decoder with reference points.

Levels: the backbone's stride-8/16/32 maps, each projected to `hidden` channels by a 1×1 conv +
GroupNorm(32), and further levels made by a 3×3 stride-2 conv on the last map (the 4th level at
stride 64). The encoder's queries are the flattened tokens of all levels, each with its pixel
centre as reference point; the decoder's object queries carry learned reference points, which
iterative box refinement (optional) replaces layer by layer with the boxes predicted so far.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from perception.grrn.box_ops import inverse_sigmoid
from perception.grrn.deformable_attention import MSDeformAttn


class InputProjection(nn.Module):
    """Backbone maps → `levels` maps of `hidden` channels; the extra ones by 3×3 stride-2 convs."""

    def __init__(self, in_channels: list[int], hidden: int, levels: int):
        super().__init__()
        layers = []
        for c in in_channels[:levels]:
            layers.append(nn.Sequential(nn.Conv2d(c, hidden, 1), nn.GroupNorm(32, hidden)))
        cin = in_channels[-1]
        for _ in range(levels - len(layers)):
            layers.append(nn.Sequential(nn.Conv2d(cin, hidden, 3, stride=2, padding=1), nn.GroupNorm(32, hidden)))
            cin = hidden
        self.layers = nn.ModuleList(layers)
        for proj in self.layers:
            nn.init.xavier_uniform_(proj[0].weight, gain=1)
            nn.init.zeros_(proj[0].bias)

    def forward(self, feats: list[torch.Tensor]) -> list[torch.Tensor]:
        n_direct = min(len(feats), len(self.layers))
        out = [self.layers[i](feats[i]) for i in range(n_direct)]
        prev = feats[-1]
        for i in range(n_direct, len(self.layers)):
            prev = self.layers[i](prev)
            out.append(prev)
        return out


class FFN(nn.Module):
    def __init__(self, d_model: int, d_ffn: int, dropout: float):
        super().__init__()
        self.linear1 = nn.Linear(d_model, d_ffn)
        self.linear2 = nn.Linear(d_ffn, d_model)
        self.dropout1 = nn.Dropout(dropout)
        self.dropout2 = nn.Dropout(dropout)
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.norm(x + self.dropout2(self.linear2(self.dropout1(F.relu(self.linear1(x))))))


class EncoderLayer(nn.Module):
    def __init__(self, d_model: int, d_ffn: int, dropout: float, levels: int, heads: int, points: int):
        super().__init__()
        self.self_attn = MSDeformAttn(d_model, levels, heads, points)
        self.dropout = nn.Dropout(dropout)
        self.norm = nn.LayerNorm(d_model)
        self.ffn = FFN(d_model, d_ffn, dropout)

    def forward(self, src, pos, reference_points, spatial_shapes):
        attn = self.self_attn(src + pos, reference_points, src, spatial_shapes)
        return self.ffn(self.norm(src + self.dropout(attn)))


class DecoderLayer(nn.Module):
    def __init__(self, d_model: int, d_ffn: int, dropout: float, levels: int, heads: int, points: int):
        super().__init__()
        self.self_attn = nn.MultiheadAttention(d_model, heads, dropout=dropout, batch_first=True)
        self.dropout_self = nn.Dropout(dropout)
        self.norm_self = nn.LayerNorm(d_model)
        self.cross_attn = MSDeformAttn(d_model, levels, heads, points)
        self.dropout_cross = nn.Dropout(dropout)
        self.norm_cross = nn.LayerNorm(d_model)
        self.ffn = FFN(d_model, d_ffn, dropout)

    def forward(self, tgt, query_pos, reference_points, memory, spatial_shapes):
        q = k = tgt + query_pos
        tgt = self.norm_self(tgt + self.dropout_self(self.self_attn(q, k, tgt, need_weights=False)[0]))
        attn = self.cross_attn(tgt + query_pos, reference_points, memory, spatial_shapes)
        tgt = self.norm_cross(tgt + self.dropout_cross(attn))
        return self.ffn(tgt)


def encoder_reference_points(spatial_shapes: list[tuple[int, int]], levels: int, batch: int, device) -> torch.Tensor:
    """Each token's pixel centre, normalised to [0, 1], repeated for every level: (B, S, L, 2)."""
    refs = []
    for h, w in spatial_shapes:
        ys, xs = torch.meshgrid(
            (torch.arange(h, dtype=torch.float32, device=device) + 0.5) / h,
            (torch.arange(w, dtype=torch.float32, device=device) + 0.5) / w,
            indexing="ij",
        )
        refs.append(torch.stack([xs.reshape(-1), ys.reshape(-1)], -1))
    ref = torch.cat(refs, 0)  # (S, 2)
    return ref[None, :, None, :].expand(batch, -1, levels, -1)


class DeformableTransformer(nn.Module):
    """Encoder over all levels' tokens, decoder of `queries` object queries with reference points."""

    def __init__(
        self,
        d_model: int = 256,
        heads: int = 8,
        enc_layers: int = 6,
        dec_layers: int = 6,
        d_ffn: int = 1024,
        dropout: float = 0.1,
        levels: int = 4,
        points: int = 4,
        queries: int = 300,
    ):
        super().__init__()
        self.d_model, self.levels = d_model, levels
        self.encoder = nn.ModuleList(
            [EncoderLayer(d_model, d_ffn, dropout, levels, heads, points) for _ in range(enc_layers)]
        )
        self.decoder = nn.ModuleList(
            [DecoderLayer(d_model, d_ffn, dropout, levels, heads, points) for _ in range(dec_layers)]
        )
        self.level_embed = nn.Parameter(torch.empty(levels, d_model))
        self.query_embed = nn.Embedding(queries, 2 * d_model)  # query position ‖ query content
        self.reference_points = nn.Linear(d_model, 2)
        self._reset_parameters()

    def _reset_parameters(self) -> None:
        for p in self.parameters():
            if p.dim() > 1:
                nn.init.xavier_uniform_(p)
        for m in self.modules():
            if isinstance(m, MSDeformAttn):
                m.reset_parameters()
        nn.init.xavier_uniform_(self.reference_points.weight, gain=1.0)
        nn.init.zeros_(self.reference_points.bias)
        nn.init.normal_(self.level_embed)
        nn.init.normal_(self.query_embed.weight)

    def forward(
        self, srcs: list[torch.Tensor], pos_embeds: list[torch.Tensor], bbox_embed: nn.ModuleList | None = None
    ) -> dict:
        """srcs / pos_embeds: `levels` maps (B, C, Hₗ, Wₗ); bbox_embed: the model's per-layer box heads
        for iterative box refinement (passed in, not owned, so each tensor is saved once). Returns
        src (B, S, C) the encoder input I_e, memory (B, S, C) its output O_e, spatial_shapes,
        hs (D, B, q, C) every decoder layer's output, init_reference (B, q, 2) and
        inter_references (D, B, q, 2|4) the reference each next layer starts from."""
        encoded = self.encode(srcs, pos_embeds)
        return {**encoded, **self.decode(encoded["memory"], encoded["spatial_shapes"], bbox_embed)}

    def encode(self, srcs: list[torch.Tensor], pos_embeds: list[torch.Tensor]) -> dict:
        """The encoder alone: src (B, S, C) its input I_e, memory (B, S, C) its output O_e, spatial_shapes."""
        batch = srcs[0].shape[0]
        spatial_shapes = [(int(s.shape[2]), int(s.shape[3])) for s in srcs]
        src = torch.cat([s.flatten(2).transpose(1, 2) for s in srcs], 1)
        pos = torch.cat(
            [p.flatten(2).transpose(1, 2) + self.level_embed[lvl][None, None] for lvl, p in enumerate(pos_embeds)], 1
        )
        enc_ref = encoder_reference_points(spatial_shapes, self.levels, batch, src.device)
        memory = src
        for layer in self.encoder:
            memory = layer(memory, pos, enc_ref, spatial_shapes)
        return {"src": src, "memory": memory, "spatial_shapes": spatial_shapes}

    def decode(
        self, memory: torch.Tensor, spatial_shapes: list[tuple[int, int]], bbox_embed: nn.ModuleList | None = None
    ) -> dict:
        """The decoder alone, over the encoder's output: hs, init_reference and inter_references (forward's)."""
        batch = memory.shape[0]
        query_pos, tgt = self.query_embed.weight.split(self.d_model, dim=1)
        query_pos = query_pos[None].expand(batch, -1, -1)
        tgt = tgt[None].expand(batch, -1, -1)
        reference = self.reference_points(query_pos).sigmoid()
        init_reference = reference
        hs, inter_refs = [], []
        for lid, layer in enumerate(self.decoder):
            tgt = layer(tgt, query_pos, reference[:, :, None].expand(-1, -1, self.levels, -1), memory, spatial_shapes)
            if bbox_embed is not None:
                delta = bbox_embed[lid](tgt)
                if reference.shape[-1] == 4:
                    new_ref = (delta + inverse_sigmoid(reference)).sigmoid()
                else:
                    new_ref = torch.cat([delta[..., :2] + inverse_sigmoid(reference), delta[..., 2:]], -1).sigmoid()
                # The next layer starts from this box, but gradients stay within each layer.
                reference = new_ref.detach()
            hs.append(tgt)
            inter_refs.append(reference)
        return {"hs": torch.stack(hs), "init_reference": init_reference, "inter_references": torch.stack(inter_refs)}
