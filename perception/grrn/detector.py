"""GrRN as a detector: an RGB image in, a `StackGraph` (detections + adjacency) out.

    detector = GrrnDetector.load("perception/weights/grrn-twin-small.safetensors")
    graph = detector.predict(rgb)          # rgb: (H, W, 3) uint8
    graph.adjacency[i, j]                  # P(detection i rests on detection j)

The image is resized to the config's input size; boxes come back in the full image's pixels.
Detections with score ≥ score_threshold are kept, best first; object_id is the list index. With
`threads`, every forward pass runs on that many torch threads (perception.threads: the same image, the
same bits, on any machine of the same CPU kind).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from perception.grrn import weights as weights_io
from perception.grrn.box_ops import box_cxcywh_to_xyxy
from perception.grrn.data import resize_rgb, to_tensor
from perception.grrn.grrn import GrRN
from perception.threads import check_threads, torch_threads
from perception.types import Detection, StackGraph


class GrrnDetector:
    def __init__(self, model: GrRN, card: dict | None = None, score_threshold: float = 0.5, threads: int | None = None):
        if not 0.0 <= score_threshold <= 1.0:
            raise ValueError(f"score_threshold {score_threshold}: expected a value in [0, 1]")
        self.threads = check_threads(threads)
        self.model = model.eval()
        self.card = card or {}
        self.cfg = model.cfg
        self.categories = list(model.cfg.categories)
        self.score_threshold = score_threshold

    @classmethod
    def load(cls, weights_path: str | Path, score_threshold: float = 0.5, threads: int | None = None) -> GrrnDetector:
        """Weights + card (perception.grrn.weights); a WeightsError names any problem with them."""
        model, card = weights_io.load(weights_path)
        return cls(model, card, score_threshold, threads)

    def _check(self, rgb: np.ndarray) -> None:
        if not isinstance(rgb, np.ndarray):
            raise ValueError(f"GrRN input: expected an (H, W, 3) uint8 RGB numpy array, got {type(rgb).__name__}")
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.shape[0] < 16 or rgb.shape[1] < 16:
            raise ValueError(f"GrRN input: expected an (H, W, 3) RGB image of at least 16×16, got shape {rgb.shape}")
        if rgb.dtype != np.uint8:
            raise ValueError(f"GrRN input: expected dtype uint8, got {rgb.dtype}")

    @torch.inference_mode()
    def predict(self, rgb: np.ndarray, score_threshold: float | None = None) -> StackGraph:
        """Detections scoring ≥ score_threshold (the detector's own when None), with their adjacency."""
        self._check(rgb)
        threshold = self.score_threshold if score_threshold is None else float(score_threshold)
        h0, w0 = rgb.shape[:2]
        cfg = self.cfg
        image = to_tensor(resize_rgb(rgb, cfg.input_width, cfg.input_height).astype(np.float32) / 255.0)[None]
        with torch_threads(self.threads):
            out = self.model(image)
        logits = out["pred_logits"][0]
        if cfg.cls_loss == "focal":
            probs = logits.sigmoid()
        else:
            probs = logits.softmax(-1)[:, :-1]  # drop "no object"
        scores, labels = probs.max(-1)
        keep = torch.nonzero(scores >= threshold).flatten()
        keep = keep[torch.argsort(scores[keep], descending=True)]
        scale = torch.tensor([w0, h0, w0, h0], dtype=torch.float32)
        boxes = box_cxcywh_to_xyxy(out["pred_boxes"][0][keep]) * scale
        boxes[:, 0::2] = boxes[:, 0::2].clamp(0, w0)
        boxes[:, 1::2] = boxes[:, 1::2].clamp(0, h0)
        adjacency = out["adj_logits"][0].sigmoid()[keep][:, keep].double().numpy().copy()
        np.fill_diagonal(adjacency, 0.0)  # an object never rests on itself (eq. 1)
        detections = [
            Detection(
                box_xyxy=tuple(float(v) for v in boxes[k].tolist()),
                label=self.categories[int(labels[q])],
                score=float(scores[q]),
                object_id=k,
            )
            for k, q in enumerate(keep.tolist())
        ]
        return StackGraph(detections=detections, adjacency=adjacency)
