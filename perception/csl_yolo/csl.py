"""Circular smooth label (CSL) for the grasp angle (paper eq. 9).

180 bins, bin k ↔ θ = k − 90°, so bins are centred on the integer angles −90°, …, 89°.
For a true angle θ, CSL(x) = g(d) when the circular distance d between bin x and θ satisfies
|d| < r, else 0; distances wrap modulo 180° so −90° and 89° are neighbours (a grasp is the same
after a half turn). Windows g: Gaussian exp(−d²/(2r²)) (the paper's, r = 6), triangle
1 − |d|/r, rectangular 1. θ may be fractional (rotated training images): the window is then
evaluated at the exact distance.

Decoding takes the arg-max bin: θ = argmax − 90.
"""

from __future__ import annotations

import torch

from perception.csl_yolo.options import WINDOWS

NUM_BINS = 180


def circular_distance(theta_deg: torch.Tensor, num_bins: int = NUM_BINS) -> torch.Tensor:
    """Signed circular distance (…, num_bins) from each bin's angle to θ, in [−90°, 90°)."""
    bins = torch.arange(num_bins, dtype=torch.float64, device=theta_deg.device) - num_bins / 2
    d = bins - theta_deg.to(torch.float64).unsqueeze(-1)
    return torch.remainder(d + num_bins / 2, num_bins) - num_bins / 2


def encode(theta_deg: torch.Tensor | float, radius: float = 6.0, window: str = "gaussian") -> torch.Tensor:
    """CSL vectors (…, 180) float32 for angles θ (…) in degrees (any value; wrapped modulo 180)."""
    if window not in WINDOWS:
        raise ValueError(f"CSL window must be one of {WINDOWS}, got {window!r}")
    if not radius > 0:
        raise ValueError(f"CSL radius must be > 0, got {radius}")
    theta = torch.as_tensor(theta_deg, dtype=torch.float64)
    d = circular_distance(theta).abs()
    inside = d < radius
    if window == "gaussian":
        g = torch.exp(-(d**2) / (2 * radius**2))
    elif window == "triangle":
        g = 1 - d / radius
    else:
        g = torch.ones_like(d)
    return torch.where(inside, g, torch.zeros_like(g)).to(torch.float32)


def decode(logits: torch.Tensor) -> torch.Tensor:
    """Angles in degrees (…) from angle logits or CSL vectors (…, 180): arg-max bin − 90."""
    if logits.shape[-1] != NUM_BINS:
        raise ValueError(f"expected {NUM_BINS} angle bins in the last dimension, got {logits.shape[-1]}")
    return logits.argmax(-1).to(torch.float32) - NUM_BINS / 2
