"""The twin backend: position-controlled tracking, a force-limited friction grasp, RealSense-like frames."""

import numpy as np
import pytest

from robot.grasp_pose import top_down_grasp
from robot.kinematics import OBSERVE_Q, Kinematics
from robot.limits import load_limits
from robot.planning import plan_pick, plan_segment
from robot.types import RGBDFrame
from twin.backend import TwinBackend
from twin.camera import CameraModel, Lighting
from twin.objects import ObjectSpec, Shape
from twin.world import PILE_CENTER, World


@pytest.fixture
def twin():
    world = World(with_arm=True)
    backend = TwinBackend(world, CameraModel(), Lighting())
    backend.arm.reset(OBSERVE_Q)
    backend.clock.advance(0.2)
    yield world, backend
    world.close()


def _follow(backend, traj) -> float:
    """Execute and return the largest tracking error (rad) over the trajectory."""
    backend.arm.execute(traj)
    t0, worst = backend.clock.now(), 0.0
    while backend.arm.is_moving():
        backend.clock.advance(1 / 240)
        k = min(int(round((backend.clock.now() - t0) * 240)), len(traj.positions) - 1)
        worst = max(worst, float(np.abs(backend.arm.joint_state().position - traj.positions[k]).max()))
    return worst


def _hand_lowered_to(backend, grasp):
    """Plan a pick of grasp (dropping at a fixed point beside the pile) and follow it to the grasp: pre-grasp,
    approach. Returns the plan, for the lift and transfer."""
    plan = plan_pick(Kinematics.from_urdf(), backend.arm.joint_state().position, grasp,
                     top_down_grasp((0.3, 0.25, 0.13), 0.0), load_limits())
    for name in ("to_pregrasp", "approach"):
        _follow(backend, plan[name].trajectory)
    return plan


def test_the_arm_tracks_a_trajectory_within_two_degrees(twin):
    _, backend = twin
    goal = np.array([4.8047, 2.9248, 1.002, 4.2032, 1.4458, 1.3233])
    traj = plan_segment(OBSERVE_Q, goal, load_limits())
    t_start = backend.clock.now()
    assert np.degrees(_follow(backend, traj)) <= 2.0
    assert backend.clock.now() - t_start == pytest.approx(traj.duration, abs=0.05)  # simulated time
    np.testing.assert_allclose(backend.arm.joint_state().position, goal, atol=np.radians(0.5))


def test_a_friction_grasp_lifts_a_box_and_the_hand_reports_it(twin):
    world, backend = twin
    spec = ObjectSpec("box", 0, Shape("box", (0.02, 0.04, 0.025), mass=0.1))
    box = world.add_object(spec, np.array([PILE_CENTER[0], PILE_CENTER[1], 0.025]), np.array([0, 0, 0, 1.0]))
    world.settle(0.5)
    # close along x: 40 mm section
    plan = _hand_lowered_to(backend, top_down_grasp((PILE_CENTER[0], PILE_CENTER[1], 0.03), 0.0))
    backend.gripper.close(20.0)
    backend.clock.advance(1.2)
    fingers = backend.gripper.finger_positions()
    assert backend.gripper.is_holding()
    assert 0.085 - fingers.sum() == pytest.approx(0.04, abs=0.004)  # the fingers stopped on the 40 mm box
    _follow(backend, plan["lift"].trajectory)
    z = world.pose(box.body)[0][2]
    assert z > 0.12, "the box came up with the hand, held by friction alone"
    backend.gripper.open()
    backend.clock.advance(1.0)
    assert not backend.gripper.is_holding()


def test_the_camera_gives_a_realsense_like_frame(twin):
    _, backend = twin
    frame = backend.camera.capture()
    assert isinstance(frame, RGBDFrame)
    assert frame.color.shape == (480, 640, 3) and frame.color.dtype == np.uint8
    assert frame.depth_m.shape == (480, 640) and frame.depth_m.dtype == np.float32
    # the table plane z = 0 deprojects from the centre pixel
    k = frame.intrinsics
    p = frame.T_base_camera[:3, :3] @ k.deproject(k.cx, k.cy, float(frame.depth_m[int(k.cy), int(k.cx)]))
    p += frame.T_base_camera[:3, 3]
    assert abs(p[2]) < 0.003


def test_the_hand_pre_shapes_to_a_given_opening(twin):
    _, backend = twin
    backend.gripper.open(0.05)
    backend.clock.advance(1.0)
    gap = 0.085 - backend.gripper.finger_positions().sum()
    assert gap == pytest.approx(0.05, abs=0.001)
    assert not backend.gripper.commanded_shut and not backend.gripper.is_holding()
    backend.gripper.open()
    backend.clock.advance(1.0)
    assert 0.085 - backend.gripper.finger_positions().sum() == pytest.approx(0.085, abs=0.001)


def test_a_held_box_stays_between_the_fingers_through_the_transfer(twin):
    """Stalled fingers hold where they stopped (the KG-2's worm gears): the box cannot float sideways
    between two saturated fingers and slip out while the arm swings to the drop zone."""
    world, backend = twin
    spec = ObjectSpec("can", 0, Shape("cylinder", radius=0.028, height=0.07, mass=0.15))
    can = world.add_object(spec, np.array([PILE_CENTER[0], PILE_CENTER[1], 0.035]), np.array([0, 0, 0, 1.0]))
    world.settle(0.5)
    backend.gripper.open(0.076)
    plan = _hand_lowered_to(backend, top_down_grasp((PILE_CENTER[0], PILE_CENTER[1], 0.05), 0.0))
    backend.gripper.close(20.0)
    backend.clock.advance(1.2)
    start = backend.gripper.finger_positions()
    worst = 0.0
    for name in ("lift", "transfer"):
        backend.arm.execute(plan[name].trajectory)
        while backend.arm.is_moving():
            backend.clock.advance(1 / 240)
            worst = max(worst, float(np.abs(backend.gripper.finger_positions() - start).max()))
    assert backend.gripper.is_holding()
    assert worst < 0.004, f"a finger was pushed {worst * 1000:.1f} mm while carrying"
    p = world.pose(can.body)[0]
    assert np.linalg.norm(p[:2] - np.array([0.3, 0.25])) < 0.03, "the can arrived above the drop zone"

    # Opening lets go at once: no squeeze first, and the hand reports moving until the fingers are open,
    # so a Release waiting for still fingers cannot finish before the object is free.
    gap_held = 0.085 - backend.gripper.finger_positions().sum()
    backend.gripper.open()
    backend.clock.advance(2 / 240)
    assert backend.gripper.is_moving()
    backend.clock.advance(0.1)
    assert 0.085 - backend.gripper.finger_positions().sum() > gap_held + 0.003, "the fingers began to open"
    waited = 0.0
    while backend.gripper.is_moving() and waited < 2.0:
        backend.clock.advance(1 / 240)
        waited += 1 / 240
    assert 0.085 - backend.gripper.finger_positions().sum() == pytest.approx(0.085, abs=0.002)
    backend.clock.advance(0.5)
    assert world.in_tray(can.body), "the released can fell into the tray"


def _close_on_offset_box(world, backend, forces: list[float]) -> float:
    """A 40 mm box on the table, the hand lowered round it 12 mm off its middle along the closing axis,
    then closed at each force in turn: how far (m) the box was pushed across the table."""
    spec = ObjectSpec("box", 0, Shape("box", (0.02, 0.04, 0.025), mass=0.05))
    box = world.add_object(spec, np.array([PILE_CENTER[0], PILE_CENTER[1], 0.025]), np.array([0, 0, 0, 1.0]))
    world.settle(0.5)
    start = world.pose(box.body)[0].copy()
    _hand_lowered_to(backend, top_down_grasp((PILE_CENTER[0] + 0.012, PILE_CENTER[1], 0.03), 0.0))  # closes along x
    for force in forces:
        backend.gripper.close(force)
        backend.clock.advance(0.2)
        while backend.gripper.is_moving():
            backend.clock.advance(1 / 240)
    backend.clock.advance(0.2)
    assert backend.gripper.is_holding()
    return float(np.linalg.norm(world.pose(box.body)[0][:2] - start[:2]))


def test_a_grip_off_centre_pushes_the_box_by_the_offset(twin):
    world, backend = twin
    assert _close_on_offset_box(world, backend, [20.0]) == pytest.approx(0.012, abs=0.002)


def test_a_light_touch_before_the_grip_leaves_the_box_where_it_was(twin):
    """Closed at 0.3 N first, the finger that arrives first stalls on the box instead of pushing it (the
    box's friction on the table is more than that), and latches; the second grip squeezes from both sides."""
    world, backend = twin
    assert _close_on_offset_box(world, backend, [0.3, 20.0]) < 0.002
