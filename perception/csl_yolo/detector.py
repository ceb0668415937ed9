"""GraspDetector: RGB image in, oriented grasp rectangles (full-image pixels) out.

letterbox (§3.3) → CSL-YOLO → objectness threshold → θ = arg-max angle bin − 90° → rotated NMS
(exact polygon IoU) → back to image pixels, best score first. The score is the objectness. With
`flip_average`, the network's outputs are the mean over the image and its three flips
(perception.csl_yolo.flip_average). With `threads`, every forward pass runs on that many torch threads
(perception.threads).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from perception.csl_yolo.flip_average import flip_averaged
from perception.csl_yolo.letterbox import letterbox
from perception.csl_yolo.model import CslYolo
from perception.csl_yolo.rotated import rotated_nms
from perception.csl_yolo.weights import load_weights
from perception.threads import check_threads, torch_threads
from perception.types import GraspRect, wrap_angle_deg


def _check_conf(threshold: float) -> float:
    if not 0.0 <= threshold < 1.0:
        raise ValueError(f"conf_threshold must be in [0, 1), got {threshold}")
    return threshold


class GraspDetector:
    def __init__(self, model: CslYolo, card: dict | None = None, conf_threshold: float = 0.25,
                 iou_threshold: float = 0.4, max_det: int = 100, pre_nms: int = 1000, threads: int | None = None):
        _check_conf(conf_threshold)
        self.threads = check_threads(threads)
        if not 0.0 < iou_threshold <= 1.0:
            raise ValueError(f"iou_threshold must be in (0, 1], got {iou_threshold}")
        self.model = model.eval()
        self.card = card or {}
        self.img_size = model.config.img_size
        self.conf_threshold = conf_threshold
        self.iou_threshold = iou_threshold
        self.max_det = max_det
        self.pre_nms = pre_nms

    @classmethod
    def load(cls, weights_path: str | Path, fuse: bool = True, **kwargs) -> GraspDetector:
        """Load shipped weights (safetensors + card); ValueError naming the file if they are bad."""
        model, card = load_weights(weights_path)
        if fuse:
            model.fuse()
        return cls(model, card, **kwargs)

    @staticmethod
    def check_image(rgb: np.ndarray) -> None:
        if not isinstance(rgb, np.ndarray):
            raise ValueError(f"rgb must be a numpy array (H, W, 3) uint8, got {type(rgb).__name__}")
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"rgb must have shape (H, W, 3), got {rgb.shape}")
        if rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be uint8, got {rgb.dtype}")
        if rgb.shape[0] < 8 or rgb.shape[1] < 8:
            raise ValueError(f"rgb must be at least 8×8 pixels, got {rgb.shape[1]}×{rgb.shape[0]}")

    @torch.inference_mode()
    def predict(self, rgb: np.ndarray, conf_threshold: float | None = None,
                flip_average: bool = False) -> list[GraspRect]:
        """Grasp rectangles in full-image pixels, sorted by score (highest first), after rotated NMS.
        Rectangles scoring ≤ conf_threshold (the detector's own when None) are dropped before the NMS. With
        flip_average, each anchor's outputs are averaged over the image and its three flips first."""
        self.check_image(rgb)
        threshold = self.conf_threshold if conf_threshold is None else _check_conf(float(conf_threshold))
        img, lb = letterbox(rgb, self.img_size)
        x = torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).unsqueeze(0).float().div_(255.0)
        with torch_threads(self.threads):
            boxes, obj, ang = flip_averaged(self.model, x) if flip_average else self.model.decode(self.model(x))
        scores = obj[0].sigmoid()
        keep = torch.nonzero(scores > threshold).flatten()
        if keep.numel() == 0:
            return []
        if keep.numel() > self.pre_nms:
            keep = keep[scores[keep].topk(self.pre_nms).indices]
        b = boxes[0, keep].double().numpy()
        s = scores[keep].double().numpy()
        theta = (ang[0, keep].argmax(-1).double() - 90.0).numpy()
        rects = np.stack([b[:, 0], b[:, 1], b[:, 3], b[:, 2], theta], 1)  # [cx, cy, h, w, θ]
        kept = rotated_nms(rects, s, self.iou_threshold, self.max_det)
        out = []
        for k in kept:
            cx, cy, h, w, t = rects[k]
            out.append(lb.to_image(GraspRect(float(cx), float(cy), float(h), float(w), wrap_angle_deg(t), float(s[k]))))
        return out
