"""Every validation rule fires on a trajectory crafted to break it; a good plan passes."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from robot.grasp_pose import leaning_grasp, top_down_grasp
from robot.kinematics import FINGERTIP_BEYOND_EE_M, HOME_Q, OBSERVE_Q, Kinematics
from robot.limits import DEFAULT_LIMITS, LimitsError, load_limits
from robot.planning import plan_segment
from robot.types import Trajectory
from robot.validation import validate


@pytest.fixture(scope="module")
def kin() -> Kinematics:
    return Kinematics.from_urdf()


@pytest.fixture(scope="module")
def limits():
    return load_limits()


@pytest.fixture(scope="module")
def good(limits) -> Trajectory:
    return plan_segment(OBSERVE_Q, HOME_Q, limits, "good")


def _copy(t: Trajectory) -> Trajectory:
    return Trajectory(t.times.copy(), t.positions.copy(), t.velocities.copy(), t.accelerations.copy(), list(t.segments))


def _hold(q: np.ndarray, n: int = 5, dt: float = 1 / 240) -> Trajectory:
    """Standing still at q: only the Cartesian rules can fire."""
    return Trajectory(np.arange(n) * dt, np.tile(q, (n, 1)), np.zeros((n, len(q))), np.zeros((n, len(q))))


def _ik(kin, t: np.ndarray) -> np.ndarray:
    res = kin.ik(t, OBSERVE_Q)
    assert res.ok, res.reason
    return res.q


def test_good_plan_passes(good, kin, limits):
    report = validate(good, OBSERVE_Q, limits, kin)
    assert report.ok and report.reasons == [] and report.rules == [], report.reasons


def _fired(traj, kin, limits, q_current=OBSERVE_Q, v_current=None) -> list[str]:
    report = validate(traj, q_current, limits, kin, v_current)
    assert not report.ok and len(report.reasons) >= len(report.rules) >= 1
    return report.rules


def test_shape_rule(good, kin, limits):
    bad = _copy(good)
    bad.velocities = bad.velocities[:-1]
    assert _fired(bad, kin, limits) == ["shape"]
    empty = Trajectory(np.zeros(0), np.zeros((0, 6)), np.zeros((0, 6)), np.zeros((0, 6)))
    assert "shape" in _fired(empty, kin, limits)


def test_finite_rule(good, kin, limits):
    bad = _copy(good)
    bad.positions[10, 2] = np.nan
    assert _fired(bad, kin, limits) == ["finite"]
    bad = _copy(good)
    bad.accelerations[3, 0] = np.inf
    assert _fired(bad, kin, limits) == ["finite"]


def test_sample_period_rule(good, kin, limits):
    bad = _copy(good)
    bad.times = bad.times * 2.0
    assert _fired(bad, kin, limits) == ["sample_period"]


def test_position_limit_rule(kin, limits):
    q0 = OBSERVE_Q.copy()
    q1 = q0.copy()
    q1[1] = kin.lower[1] - 0.05  # joint 2 below 47°
    traj = plan_segment(q0, q1, limits)
    assert "position_limit" in _fired(traj, kin, limits)
    # the continuous joints have no position limit: many turns of joint 6 are fine
    q2 = q0.copy()
    q2[5] += 4 * math.pi
    assert "position_limit" not in validate(plan_segment(q0, q2, limits), q0, limits, kin).rules


def test_velocity_and_acceleration_rules(good, kin, limits):
    bad = _copy(good)
    bad.velocities[50, 3] = 1.5 * limits.max_velocity[3]
    assert _fired(bad, kin, limits) == ["velocity_limit"]
    bad = _copy(good)
    bad.accelerations[40, 0] = -1.2 * limits.max_acceleration[0]
    assert _fired(bad, kin, limits) == ["acceleration_limit"]
    faster = plan_segment(OBSERVE_Q, HOME_Q, dataclasses.replace(limits, max_velocity=limits.max_velocity * 1.5))
    assert "velocity_limit" in _fired(faster, kin, limits)


def test_sample_jump_rule(good, kin, limits):
    bad = _copy(good)
    bad.positions[100:, 0] += 0.05  # a step the reported velocities do not show
    assert _fired(bad, kin, limits) == ["sample_jump"]


def test_start_continuity_and_end_at_rest_rules(good, kin, limits):
    q_elsewhere = OBSERVE_Q + np.array([0.0, 0.0, 0.0, 0.0, 0.05, 0.0])
    assert _fired(good, kin, limits, q_current=q_elsewhere) == ["start_continuity"]
    assert _fired(good, kin, limits, v_current=np.full(6, 0.2)) == ["start_continuity"]
    bad = _copy(good)
    bad.velocities[-1, 2] = 0.3
    assert _fired(bad, kin, limits) == ["end_at_rest"]


def test_workspace_rule(kin, limits):
    candle = np.array([0.0, math.pi, math.pi, 0.0, math.pi, 0.0])  # arm straight up: hand ~0.9 m high
    assert _fired(_hold(candle), kin, limits, q_current=candle) == ["workspace"]


def test_height_rules(kin, limits):
    low = _ik(kin, top_down_grasp([0.0, -0.5, 0.0], 0.0).matrix())  # grasp point on the table
    assert set(_fired(_hold(low), kin, limits, q_current=low)) == {"ee_height", "fingertip_height"}
    # grasp point above min_ee_height, but the pad tips 5 mm into the table
    tips = _ik(kin, top_down_grasp([0.0, -0.5, FINGERTIP_BEYOND_EE_M - 0.005], 0.0).matrix())
    assert FINGERTIP_BEYOND_EE_M - 0.005 >= limits.min_ee_height
    assert _fired(_hold(tips), kin, limits, q_current=tips) == ["fingertip_height"]
    side = np.eye(4)
    side[:3, :3] = np.column_stack([[1, 0, 0], [0, 0, 1], [0, -1, 0]])  # approach along −y, fingers level
    side[:3, 3] = [0.0, -0.6, 0.04]
    wrist_low = _ik(kin, side)  # the hand lies flat: wrist 4 cm above the table
    assert _fired(_hold(wrist_low), kin, limits, q_current=wrist_low) == ["wrist_height"]


def test_the_fingertip_rule_checks_the_pads_at_the_gap_the_hand_is_pre_shaped_to(kin, limits):
    # A hand leaning 37° with its grasp point 38 mm above the table: its downhill pad's outer corner is
    # 4 mm into the table with the hand fully open (85 mm), 3 mm above it pre-shaped to a 60 mm gap.
    q = _ik(kin, leaning_grasp([0.0, -0.5, 0.038], 0.0, np.radians(37.0)).matrix())
    assert _fired(_hold(q), kin, limits, q_current=q) == ["fingertip_height"]
    report = validate(_hold(q), q, limits, kin, pad_gap_m=0.060)
    assert report.ok, report.reasons
    assert not validate(_hold(q), q, limits, kin, pad_gap_m=0.085).ok


def test_limits_file_errors_name_the_field(tmp_path):
    data = json.loads(DEFAULT_LIMITS.read_text())
    data["max_jerk_rad_s3"] = [5.0, 5.0]
    path = tmp_path / "limits.json"
    path.write_text(json.dumps(data))
    with pytest.raises(LimitsError, match="max_jerk_rad_s3.*6 finite numbers"):
        load_limits(path)
    del data["max_jerk_rad_s3"]
    path.write_text(json.dumps(data))
    with pytest.raises(LimitsError, match="missing field 'max_jerk_rad_s3'"):
        load_limits(path)
    path.write_text("{ not json")
    with pytest.raises(LimitsError, match="line 1"):
        load_limits(path)
    with pytest.raises(LimitsError, match="cannot read"):
        load_limits(tmp_path / "absent.json")
