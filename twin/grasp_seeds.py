"""A seed rectangle for an object the grasp-label generator gives none (the oracle's option).

The label generator (twin.grasps) keeps only grasps it can prove from the object's geometry: a mug lying
on its side, wider than the open hand across its body, gets none, and neither does a duck whose sections
it cannot measure. The learned tree still clears such objects, because ComputeGraspPose searches the
depth image around whatever rectangle it is given (turned axes at the narrowest opening that clears,
centres moved along the pads). In the sixteenth session's oracle benchmark most of the 13 piles the
oracle did not clear ended with such an object and no rectangle at all to start from. A seed gives that
search a start: at the visible pixel nearest the centroid of the object's mask (a ring's or an L's
centroid may lie off it), closing across the mask's narrow direction, as wide as the mask is there.
It is no grasp label: nothing checks it fits; ComputeGraspPose does, in the depth image, or refuses it.
"""

from __future__ import annotations

import numpy as np

from perception.types import GraspRect, wrap_angle_deg

SEED_MIN_PIXELS = 40  # a mask this small gives no direction
SEED_PAD_PX = 20.0  # the rectangle's pad side: nominal (ComputeGraspPose uses the hand's own pads)


def seed_rect(mask: np.ndarray) -> GraspRect | None:
    """The seed rectangle for the object whose visible pixels are `mask` (H, W bool), score 0 (after any
    label); None when too little of it is seen."""
    v, u = np.nonzero(mask)
    if len(u) < SEED_MIN_PIXELS:
        return None
    pts = np.stack([u, v], axis=1).astype(float)
    centroid = pts.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov((pts - centroid).T))
    across = vectors[:, 0]  # the direction the mask is narrowest in: the closing axis
    extent = (pts - centroid) @ across
    nearest = pts[int(np.argmin(((pts - centroid) ** 2).sum(axis=1)))]
    theta = wrap_angle_deg(float(np.degrees(np.arctan2(across[1], across[0]))))
    return GraspRect(float(nearest[0]), float(nearest[1]), SEED_PAD_PX, float(extent.max() - extent.min()), theta,
                     score=0.0)
