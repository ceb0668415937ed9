"""executive.grasp_geometry: from a rectangle and the depth image to a grasp that fits."""

import pytest

from executive.grasp_geometry import grasp_pose_from_rect
from perception.types import GraspRect
from tests.executive.nodes.fake_world import CAMERA_HEIGHT, frame_with_boxes, pixel_box


def _rect(box, width_m) -> GraspRect:
    """A rectangle across box (x, y, half_x, half_y, height), closing along base x, `width_m` wide."""
    x1, y1, x2, y2 = pixel_box(*box)
    return GraspRect((x1 + x2) / 2, (y1 + y2) / 2, 12, width_m * 600.0 / (CAMERA_HEIGHT - box[4]), 0.0)


@pytest.mark.parametrize("height", [0.0281, 0.0273, 0.05, 0.061])
def test_a_shallow_grasp_on_a_lone_object_fits_at_any_height(height):
    # At 28.1 and 27.3 mm the aim and the limit of a shallow grasp, written as two different sums, used to
    # differ in the last bit, and the grasp was refused with "fingers would land on something".
    box = (0.10, -0.45, 0.02, 0.02, height)
    g = grasp_pose_from_rect(_rect(box, 0.06), frame_with_boxes([box]), shallow=True)
    assert g.ok, g.reason
    # the pads reach the minimum overlap (15 mm) down the side, no deeper
    assert g.center[2] - 0.012 == pytest.approx(height - 0.015, abs=0.002)
