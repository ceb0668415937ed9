"""The 2-finger hand's geometry as the grasp planner and the label generator see it.

The twin models the KG-2 hand with prismatic fingers (documented in the URDF): each finger travels
0 … 42.5 mm towards the centre, for an 85 mm opening. The pads are boxes; the end-effector point lies on the
closing axis between the pads, 12 mm above their lower ends (near the fingertips), so a grasp pose
puts that point where the pads should meet the object.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class GripperGeometry:
    max_opening_m: float = 0.085
    pad_thickness_m: float = 0.012  # along the closing axis
    pad_width_m: float = 0.020  # across the closing axis: the rectangle's h
    pad_length_m: float = 0.045  # along the approach axis
    pad_below_ee_m: float = 0.012  # the pads reach this far below the end-effector point (fingertips)
    clearance_m: float = 0.010  # free space kept on each side of the object when the hand descends
    min_floor_gap_m: float = 0.004  # pad bottom stays this far above whatever lies under the finger
    min_pad_overlap_m: float = 0.015  # the pads reach at least this far down the object's side from its top


KG2 = GripperGeometry()
