"""GrRN (paper §3.2): Deformable DETR detecting the objects, plus the adjacency head.

    image → ResNet (strides 8/16/32) → level projections (+ stride-64 conv) → encoder → decoder
          → class and box heads per decoder layer (auxiliary outputs)
    (encoder input, encoder output, last boxes) → adjacency head → A_p logits (q × q)

`build(cfg)` makes the network of a config (perception.grrn.config).
"""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F
from torch import nn

from perception.grrn.adjacency_head import AdjacencyHead
from perception.grrn.backbone import PIXEL_MEAN, PIXEL_STD, ResNet
from perception.grrn.box_ops import inverse_sigmoid
from perception.grrn.config import GrrnConfig
from perception.grrn.position_encoding import PositionEmbeddingSine
from perception.grrn.transformer import DeformableTransformer, InputProjection


class MLP(nn.Module):
    """DETR's box head: `layers` linear layers with ReLU between."""

    def __init__(self, din: int, dhidden: int, dout: int, layers: int):
        super().__init__()
        dims = [din] + [dhidden] * (layers - 1) + [dout]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:], strict=True))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for i, layer in enumerate(self.layers):
            x = layer(x) if i == len(self.layers) - 1 else F.relu(layer(x))
        return x


def feature_shapes(cfg: GrrnConfig) -> list[tuple[int, int]]:
    """(H, W) of each level for the config's input size: every stride-2 layer rounds up."""

    def halve(n: int, times: int) -> int:
        for _ in range(times):
            n = (n + 1) // 2
        return n

    return [
        (halve(cfg.input_height, k), halve(cfg.input_width, k))
        for k in range(3, 3 + cfg.levels)  # strides 8, 16, 32, 64, …
    ]


def token_count(cfg: GrrnConfig) -> int:
    """e: the number of encoder tokens (all levels) at the config's input size."""
    return sum(h * w for h, w in feature_shapes(cfg))


class GrRN(nn.Module):
    def __init__(self, cfg: GrrnConfig):
        super().__init__()
        cfg.validate()
        if cfg.num_classes < 1:
            raise ValueError(f"config {cfg.name!r} has no categories; set them from the dataset first")
        self.cfg = cfg
        h = cfg.hidden
        self.backbone = ResNet(cfg.depth, cfg.width, cfg.norm)
        self.input_proj = InputProjection(self.backbone.num_channels, h, cfg.levels)
        self.position = PositionEmbeddingSine(h // 2)
        self.transformer = DeformableTransformer(
            d_model=h,
            heads=cfg.heads,
            enc_layers=cfg.enc_layers,
            dec_layers=cfg.dec_layers,
            d_ffn=cfg.ffn,
            dropout=cfg.dropout,
            levels=cfg.levels,
            points=cfg.points,
            queries=cfg.queries,
        )
        # Focal loss scores each class by a sigmoid; the paper's cross-entropy adds "no object".
        n_out = cfg.num_classes + (1 if cfg.cls_loss == "ce" else 0)
        class_embed = nn.Linear(h, n_out)
        if cfg.cls_loss == "focal":
            nn.init.constant_(class_embed.bias, -math.log((1 - 0.01) / 0.01))  # prior 0.01
        bbox_embed = MLP(h, h, 4, 3)
        nn.init.zeros_(bbox_embed.layers[-1].weight)
        nn.init.zeros_(bbox_embed.layers[-1].bias)
        n_heads = cfg.dec_layers if cfg.box_refine else 1
        self.class_embed = nn.ModuleList(copy.deepcopy(class_embed) for _ in range(n_heads))
        self.bbox_embed = nn.ModuleList(copy.deepcopy(bbox_embed) for _ in range(n_heads))
        # The first boxes start small around their reference points; refined ones start as their input.
        nn.init.constant_(self.bbox_embed[0].layers[-1].bias[2:], -2.0)
        self.adjacency_head = AdjacencyHead(token_count(cfg), h, cfg.queries, cfg.adj_hidden_layers)
        self.register_buffer("pixel_mean", torch.tensor(PIXEL_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("pixel_std", torch.tensor(PIXEL_STD).view(1, 3, 1, 1), persistent=False)

    def normalize(self, images: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) RGB in [0, 1] → ImageNet-normalised."""
        return (images - self.pixel_mean) / self.pixel_std

    def forward(self, images: torch.Tensor) -> dict:
        """images (B, 3, input_height, input_width), RGB in [0, 1] (normalised here).

        Returns pred_logits (B, q, classes[+1]), pred_boxes (B, q, 4) normalised cxcywh,
        adj_logits (B, q, q) with A_p = sigmoid(adj_logits), and aux_outputs: the class and box
        outputs of every earlier decoder layer."""
        cfg = self.cfg
        if images.dim() != 4 or tuple(images.shape[1:]) != (3, cfg.input_height, cfg.input_width):
            raise ValueError(
                f"GrRN {cfg.name!r} takes images of shape (B, 3, {cfg.input_height}, {cfg.input_width}), "
                f"got {tuple(images.shape)}"
            )
        return self.decode(self.encode(images))

    def encode(self, images: torch.Tensor) -> dict:
        """Backbone, level projections and encoder: src (B, S, C) I_e, memory (B, S, C) O_e and spatial_shapes,
        all that `decode` needs (a fine-tune of the decoder and heads keeps them: perception.grrn.decoder_tuning)."""
        feats = self.backbone(self.normalize(images))
        srcs = self.input_proj(feats)
        pos = [self.position(s) for s in srcs]
        return self.transformer.encode(srcs, pos)

    def decode(self, encoded: dict) -> dict:
        """Decoder, class and box heads and the adjacency head over `encode`'s output: forward's outputs."""
        cfg = self.cfg
        refine = self.bbox_embed if cfg.box_refine else None
        t = self.transformer.decode(encoded["memory"], encoded["spatial_shapes"], refine)
        logits, boxes = [], []
        for lid in range(cfg.dec_layers):
            head = min(lid, len(self.class_embed) - 1)
            reference = t["init_reference"] if lid == 0 else t["inter_references"][lid - 1]
            delta = self.bbox_embed[head](t["hs"][lid])
            if reference.shape[-1] == 4:
                box = (delta + inverse_sigmoid(reference)).sigmoid()
            else:
                box = torch.cat([delta[..., :2] + inverse_sigmoid(reference), delta[..., 2:]], -1).sigmoid()
            logits.append(self.class_embed[head](t["hs"][lid]))
            boxes.append(box)
        adj_logits = self.adjacency_head(encoded["src"], encoded["memory"], boxes[-1])
        return {
            "pred_logits": logits[-1],
            "pred_boxes": boxes[-1],
            "adj_logits": adj_logits,
            "aux_outputs": [{"pred_logits": a, "pred_boxes": b} for a, b in zip(logits[:-1], boxes[:-1], strict=True)],
        }

    def adjacency_parameters(self) -> list[nn.Parameter]:
        """The parameters phase 1 keeps frozen."""
        return list(self.adjacency_head.parameters())


def build(cfg: GrrnConfig) -> GrRN:
    """The GrRN network of a config (its categories must be set)."""
    return GrRN(cfg)
