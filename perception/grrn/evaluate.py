"""GrRN on a twin dataset, scored with the paper's relationship metrics (perception.metrics)."""

from __future__ import annotations

import sys
from pathlib import Path

from tqdm import tqdm

from perception.grrn.data import load_index, read_scene
from perception.grrn.detector import GrrnDetector
from perception.metrics.object_outcomes import OUTCOMES, object_outcomes
from perception.metrics.relationship import RelationshipMetrics, evaluate_image


def evaluate(detector: GrrnDetector, root: str | Path, limit: int = 0, progress: bool = True) -> dict:
    """{"OR", "OP", "RR", "RP", "IA", "IA_by_count": {"2": [correct, total], …}, "images",
    "objects_by_outcome": {"found": n, "low_score": n, …}} over the dataset's scenes (the first `limit`
    if > 0); the outcomes say why objects are missed (perception.metrics.object_outcomes). Ground truth
    is read in full-image pixels."""
    root = Path(root)
    index = load_index(root)
    scene_ids = index.scene_ids[:limit] if limit > 0 else index.scene_ids
    metrics = RelationshipMetrics()
    outcomes = dict.fromkeys(OUTCOMES, 0)
    for scene_id in tqdm(scene_ids, desc="GrRN eval", disable=not (progress and sys.stderr.isatty())):
        scene = read_scene(root, scene_id, detector.categories)
        # Every detection, whatever its score: the metrics keep those at the threshold themselves, and
        # the outcomes tell an object found below the threshold from one not found at all.
        graph = detector.predict(scene.rgb, score_threshold=0.0)
        labels = [detector.categories[k] for k in scene.labels]
        metrics.add(
            evaluate_image(graph, scene.boxes_xyxy, labels, scene.adjacency, score_threshold=detector.score_threshold)
        )
        for outcome in object_outcomes(graph, scene.boxes_xyxy, labels, score_threshold=detector.score_threshold):
            outcomes[outcome] += 1
    return {**metrics.summary(), "objects_by_outcome": outcomes}
