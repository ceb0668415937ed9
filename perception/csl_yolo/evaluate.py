"""Evaluate a GraspDetector on a twin dataset with the rectangle metric (perception.metrics.grasp)."""

from __future__ import annotations

import sys
from pathlib import Path

from perception.csl_yolo.data import load_scene_truth, read_rgb
from perception.csl_yolo.detector import GraspDetector
from perception.csl_yolo.truth_predictions import truth_predictions
from perception.dataset.layout import DatasetIndex
from perception.metrics.grasp import GraspScore


def evaluate(detector: GraspDetector | None, root: str | Path, limit: int = 0, progress: bool = True,
             ground_truth: str = "", flip_average: bool = False) -> dict:
    """{"image_top1", "object_top1", "images", "objects", "objects_by_outcome", "by_category"} over the dataset's
    scenes (the first `limit` if > 0). With `ground_truth` (a mode of perception.csl_yolo.truth_predictions) the labels
    themselves are scored instead of the detector's predictions: the metric's ceiling on the data. With `flip_average`
    the detector averages its outputs over each image's flips (GraspDetector.predict).
    ValueError names the dataset file that could not be read."""
    from tqdm import tqdm

    root = Path(root)
    scene_ids = DatasetIndex.load(root).scene_ids
    if limit > 0:
        scene_ids = scene_ids[:limit]
    score = GraspScore()
    for sid in tqdm(scene_ids, desc="eval csl-yolo", disable=not progress, file=sys.stderr, dynamic_ncols=True):
        truth = load_scene_truth(root, sid)
        if ground_truth:
            preds = truth_predictions(truth, ground_truth)
        else:
            preds = detector.predict(read_rgb(truth.image), flip_average=flip_average)
        score.add(preds, [(o.box_xyxy, o.rects) for o in truth.objects], [o.category for o in truth.objects])
    return {**score.result(), "objects_by_outcome": score.outcomes(), "by_category": score.by_category()}
