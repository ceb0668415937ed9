"""GrRN on a twin dataset, scored with the paper's relationship metrics (perception.metrics)."""

from __future__ import annotations

import sys
from pathlib import Path

from tqdm import tqdm

from perception.grrn.data import load_index, read_scene
from perception.grrn.detector import GrrnDetector
from perception.metrics.relationship import RelationshipMetrics, evaluate_image


def evaluate(detector: GrrnDetector, root: str | Path, limit: int = 0, progress: bool = True) -> dict:
    """{"OR", "OP", "RR", "RP", "IA", "IA_by_count": {"2": [correct, total], …}, "images"} over the
    dataset's scenes (the first `limit` if > 0). Ground truth is read in full-image pixels."""
    root = Path(root)
    index = load_index(root)
    scene_ids = index.scene_ids[:limit] if limit > 0 else index.scene_ids
    metrics = RelationshipMetrics()
    for scene_id in tqdm(scene_ids, desc="GrRN eval", disable=not (progress and sys.stderr.isatty())):
        scene = read_scene(root, scene_id, detector.categories)
        graph = detector.predict(scene.rgb)
        metrics.add(
            evaluate_image(
                graph,
                scene.boxes_xyxy,
                [detector.categories[k] for k in scene.labels],
                scene.adjacency,
                score_threshold=detector.score_threshold,
            )
        )
    return metrics.summary()
