"""GrRN's adjacency head (paper §3.2, Figure 3), exactly as written there.

    I_e (e × h, encoder input) + O_e (e × h, encoder output)     residual "visual enhancement"
    → reshaped h × 1 × e, a 1×1 convolution changes the depth e → q      I_a (h × 1 × q)
    → resized q × h, concatenated with the predicted boxes O'_d (q × 4)   I'_a (q × (h + 4))
    → two independent MLPs ((h+4) → (h+4), 3 hidden layers)              adj1, adj2 (q × (h + 4))
    → A_p = sigmoid(adj1 · adj2ᵀ)                                        (q × q)

A_p[i, j] is the probability that the object of query i rests on the object of query j; the rows
and columns of the matched (training) or kept (inference) queries give A_m. The convolution's
input depth is the token count e, which is why every image is resized to the config's input size.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


class AdjacencyMLP(nn.Module):
    """(h + 4) → (h + 4) with `hidden_layers` hidden layers of h + 4 units, ReLU between."""

    def __init__(self, dim: int, hidden_layers: int = 3):
        super().__init__()
        self.layers = nn.ModuleList(nn.Linear(dim, dim) for _ in range(hidden_layers + 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i < len(self.layers) - 1:
                x = F.relu(x)
        return x


class AdjacencyHead(nn.Module):
    def __init__(self, tokens: int, hidden: int, queries: int, hidden_layers: int = 3):
        super().__init__()
        self.tokens, self.hidden, self.queries = tokens, hidden, queries
        # "The convolution kernel size that changed dimensions was 1 × 1 × 300": the token axis is the
        # channel axis, so each of the q output rows is a learned mixture of the e tokens.
        self.token_conv = nn.Conv2d(tokens, queries, kernel_size=1)
        self.mlp1 = AdjacencyMLP(hidden + 4, hidden_layers)
        self.mlp2 = AdjacencyMLP(hidden + 4, hidden_layers)

    def forward(self, src: torch.Tensor, memory: torch.Tensor, boxes: torch.Tensor) -> torch.Tensor:
        """src = I_e, memory = O_e: (B, e, h); boxes = O'_d (B, q, 4) as normalised cxcywh.

        Returns the logits adj1 · adj2ᵀ (B, q, q); A_p is their sigmoid (kept as logits so the BCE
        of eq. 7 can be computed stably)."""
        b, e, h = memory.shape
        if e != self.tokens:
            raise ValueError(
                f"the adjacency head was built for {self.tokens} encoder tokens (the config's input size), got {e}"
            )
        visual = (src + memory).reshape(b, e, h, 1)  # the token axis as channels: "h × 1 × e"
        i_a = self.token_conv(visual).reshape(b, self.queries, h)  # "h × 1 × q" resized to q × h
        i_a = torch.cat([i_a, boxes], dim=-1)  # I'_a: q × (h + 4)
        adj1, adj2 = self.mlp1(i_a), self.mlp2(i_a)
        return adj1 @ adj2.transpose(1, 2)
