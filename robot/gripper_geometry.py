"""The 2-finger hand's geometry as the grasp planner and the label generator see it.

The twin models the KG-2 hand with prismatic fingers (documented in the URDF): each finger travels
0 … 42.5 mm towards the centre, for an 85 mm opening. The pads are boxes; the end-effector point lies on the
closing axis between the pads, 12 mm above their lower ends (near the fingertips), so a grasp pose
puts that point where the pads should meet the object.

Above the pads sits the hand's body (the URDF's link_6 collision shapes): a palm plate whose underside
lies 40 mm above the end-effector point, 118 mm long along the closing axis and 50 mm wide, and over it
the wrist, a cylinder of 40 mm radius from 50 mm up. Whatever stands under them higher than that when
the pads reach their grasp is hit on the way down.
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
    palm_above_ee_m: float = 0.040  # the palm plate's underside, up the approach from the end-effector point
    palm_half_length_m: float = 0.059  # along the closing axis
    palm_half_width_m: float = 0.025  # across the closing axis
    wrist_above_ee_m: float = 0.050  # the wrist cylinder's lower end
    wrist_radius_m: float = 0.040


KG2 = GripperGeometry()
