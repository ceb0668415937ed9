"""The paper's evaluation metrics."""

from perception.metrics.relationship import (
    ImageResult,
    RelationshipMetrics,
    evaluate_image,
    match_detections,
    predicted_relation,
)

__all__ = ["ImageResult", "RelationshipMetrics", "evaluate_image", "match_detections", "predicted_relation"]
