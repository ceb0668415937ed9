"""CSL-YOLO: oriented grasp detection with a circular-smooth-label angle classifier (paper §3.3).

Public surface (imported lazily, so `perception.csl_yolo.rotated` stays torch-free):
`build`, `CslYolo`, `CslYoloConfig` (model), `GraspDetector` (detector), `encode`/`decode` (csl),
`rotated_iou`/`rotated_nms` (rotated), `load_weights`/`save_weights` (weights).
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "build": "model",
    "CslYolo": "model",
    "CslYoloConfig": "model",
    "GraspDetector": "detector",
    "encode": "csl",
    "decode": "csl",
    "rotated_iou": "rotated",
    "rotated_nms": "rotated",
    "load_weights": "weights",
    "save_weights": "weights",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"perception.csl_yolo.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'perception.csl_yolo' has no attribute {name!r}")
