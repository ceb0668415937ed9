"""Ruckig segments and the pick-and-place plan: limits, synchronisation, continuity, straight lines."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from robot.grasp_pose import (
    approach_direction,
    leaning_grasp,
    offset_along_approach,
    offset_vertical,
    tilted_grasp,
    top_down_grasp,
)
from robot.kinematics import HOME_Q, OBSERVE_Q, Kinematics
from robot.limits import load_limits
from robot.planning import (
    PlanError,
    calculate_segment,
    plan_back_out,
    plan_cartesian,
    plan_pick,
    plan_segment,
    sample_segment,
)
from robot.types import Pose
from robot.validation import pad_tip_heights, validate

DROP = top_down_grasp([0.40, -0.20, 0.15], 0.0)


@pytest.fixture(scope="module")
def kin() -> Kinematics:
    return Kinematics.from_urdf()


@pytest.fixture(scope="module")
def limits():
    return load_limits()


def test_segment_is_rest_to_rest_within_limits_at_the_physics_rate(limits):
    q0, q1 = OBSERVE_Q, HOME_Q + np.array([0.3, -0.2, 0.4, 1.0, -0.5, 2.0])
    traj = plan_segment(q0, q1, limits, "move")
    dt = 1 / 240
    assert traj.segments == [("move", 0, len(traj.times))]
    np.testing.assert_allclose(traj.times, np.arange(len(traj.times)) * dt, atol=1e-12)
    np.testing.assert_allclose(traj.positions[0], q0, atol=1e-12)
    np.testing.assert_allclose(traj.positions[-1], q1, atol=1e-9)
    assert np.all(traj.velocities[[0, -1]] == 0.0) and np.all(np.abs(traj.accelerations[[0, -1]]) < 1e-9)
    assert np.all(np.abs(traj.velocities) <= limits.max_velocity * (1 + 1e-6))
    assert np.all(np.abs(traj.accelerations) <= limits.max_acceleration * (1 + 1e-6))
    jerk = np.abs(np.diff(traj.accelerations, axis=0)) / dt
    assert np.all(jerk <= limits.max_jerk * 1.001)
    # at least one joint runs at a limit: the move is time-optimal, not needlessly slow
    assert np.max(np.abs(traj.velocities) / limits.max_velocity) > 0.99
    # phase synchronisation: every sample lies on the straight joint-space line from q0 to q1
    s = (traj.positions - q0) @ (q1 - q0) / float((q1 - q0) @ (q1 - q0))
    np.testing.assert_allclose(traj.positions, q0 + s[:, None] * (q1 - q0), atol=1e-9)


def test_vectorised_sampling_equals_ruckig_at_time(limits):
    rng = np.random.default_rng(9)
    for _ in range(5):
        q0, q1 = rng.uniform(1.0, 5.0, 6), rng.uniform(1.0, 5.0, 6)
        ruck = calculate_segment(q0, q1, limits)
        traj = sample_segment(ruck, limits)
        assert traj.duration == pytest.approx(ruck.duration, abs=1e-9)
        for k in range(0, len(traj.times) - 1, 13):
            p, v, a = ruck.at_time(traj.times[k])
            np.testing.assert_allclose(traj.positions[k], p, atol=1e-12)
            np.testing.assert_allclose(traj.velocities[k], v, atol=1e-12)
            np.testing.assert_allclose(traj.accelerations[k], a, atol=1e-12)


def test_zero_length_and_bad_input(limits):
    still = plan_segment(HOME_Q, HOME_Q, limits)
    assert len(still.times) == 1 and still.duration == 0.0
    with pytest.raises(PlanError, match="non-finite"):
        plan_segment(HOME_Q, np.full(6, np.nan), limits)
    with pytest.raises(PlanError, match="6 joint values"):
        plan_segment(HOME_Q, HOME_Q[:3], limits)


def _pile_grasp(i: int, rng: np.random.Generator):
    r, a = 0.15 * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi)
    c = [r * math.cos(a), -0.5 + r * math.sin(a), rng.uniform(0.03, 0.08)]
    yaw = rng.uniform(-math.pi / 2, math.pi / 2)
    if i % 3 == 2:
        return leaning_grasp(c, yaw, rng.choice([-1, 1]) * rng.uniform(0.35, 0.6))
    return top_down_grasp(c, yaw) if i % 3 == 0 else tilted_grasp(c, yaw, rng.uniform(0.0, 0.3))


def test_pick_plan_segments_are_ordered_continuous_and_valid(kin, limits):
    rng = np.random.default_rng(42)
    for i in range(6):
        grasp = _pile_grasp(i, rng)
        plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits)
        assert plan.names == ["to_pregrasp", "approach", "lift", "transfer", "retreat"]
        assert [s.gripper_after for s in plan.segments] == [None, "close", None, "open", None]
        q_before = OBSERVE_Q
        for seg in plan.segments:
            np.testing.assert_allclose(seg.trajectory.positions[0], q_before, atol=1e-12)
            assert validate(seg.trajectory, q_before, limits, kin).ok
            q_before = seg.trajectory.positions[-1]
        # the approach ends at the grasp pose; the lift retraces it (straight up when top-down); the transfer
        # ends at the drop
        grasp_t = kin.fk(plan["approach"].trajectory.positions[-1])
        np.testing.assert_allclose(grasp_t[:3, 3], plan.grasp_pose.position, atol=1e-3)
        np.testing.assert_allclose(grasp_t[:3, 2], approach_direction(plan.grasp_pose), atol=1e-2)
        lift_t = kin.fk(plan["lift"].trajectory.positions[-1])
        back_out = plan.grasp_pose.position - 0.15 * approach_direction(plan.grasp_pose)
        np.testing.assert_allclose(lift_t[:3, 3], back_out, atol=1e-3)
        np.testing.assert_allclose(kin.fk(plan.q_drop)[:3, 3], DROP.position, atol=1e-3)


def test_a_test_lift_splits_the_lift_and_the_set_down_leads_back_to_the_grasp(kin, limits):
    rng = np.random.default_rng(7)
    for i in range(3):
        grasp = _pile_grasp(i, rng)
        plain = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits)
        plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, probe_height=0.012)
        assert plan.names == ["to_pregrasp", "approach", "test_lift", "lift", "transfer", "retreat"]
        assert [b.name for b in plan.branches] == ["set_down"] and not plain.branches
        q_before = OBSERVE_Q
        for seg in plan.segments:  # still one chain, each segment valid from where the last one ends
            np.testing.assert_allclose(seg.trajectory.positions[0], q_before, atol=1e-12)
            assert validate(seg.trajectory, q_before, limits, kin).ok
            q_before = seg.trajectory.positions[-1]
        up = approach_direction(plan.grasp_pose)
        probe_end = plan["test_lift"].trajectory.positions[-1]
        np.testing.assert_allclose(kin.fk(probe_end)[:3, 3], plan.grasp_pose.position - 0.012 * up, atol=1e-3)
        # The lift still ends 15 cm back along the approach; set_down starts at the test lift's end and ends
        # at the grasp pose, valid from there.
        np.testing.assert_allclose(kin.fk(plan["lift"].trajectory.positions[-1])[:3, 3],
                                   plan.grasp_pose.position - 0.15 * up, atol=1e-3)
        down = plan["set_down"].trajectory
        np.testing.assert_allclose(down.positions[0], probe_end, atol=1e-12)
        assert validate(down, probe_end, limits, kin).ok
        np.testing.assert_allclose(kin.fk(down.positions[-1])[:3, 3], plan.grasp_pose.position, atol=1e-3)
    with pytest.raises(PlanError, match="probe_height"):
        plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, lift_height=0.01, probe_height=0.012)
    with pytest.raises(KeyError, match="set_down"):
        plain["set_down"]


def test_shake_off_turns_the_open_hand_at_the_drop_then_retreats_straight_up(kin, limits):
    rng = np.random.default_rng(11)
    for i in range(3):
        grasp = _pile_grasp(i, rng)
        plain = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits)
        plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, shake_off_rad=math.pi)
        assert plan.names == plain.names  # no new segment: the turn is the retreat's start
        retreat = plan["retreat"].trajectory
        q_drop = plan.q_drop
        np.testing.assert_allclose(retreat.positions[0], q_drop, atol=1e-12)
        assert validate(retreat, q_drop, limits, kin).ok
        # Half-way through, only the wrist roll has moved, by π towards joint 6's zero, and the hand is
        # still at the drop with its approach straight down.
        roll = q_drop[5] - math.copysign(math.pi, q_drop[5])
        turned = int(np.argmin(np.abs(retreat.positions[:, 5] - roll)))
        assert abs(retreat.positions[turned, 5] - roll) < 1e-9
        np.testing.assert_allclose(retreat.positions[: turned + 1, :5], np.tile(q_drop[:5], (turned + 1, 1)), atol=1e-9)
        t = kin.fk(retreat.positions[turned])
        np.testing.assert_allclose(t[:3, 3], DROP.position, atol=1e-3)
        np.testing.assert_allclose(t[:3, 2], [0, 0, -1], atol=1e-3)
        # Then straight up, by the same 10 cm as without the turn, fingers still square to the drop pose's.
        end, plain_end = kin.fk(retreat.positions[-1]), kin.fk(plain["retreat"].trajectory.positions[-1])
        np.testing.assert_allclose(end[:3, 3], plain_end[:3, 3], atol=1e-3)
        np.testing.assert_allclose(end[:3, 0], -plain_end[:3, 0], atol=1e-3)
        assert retreat.duration > plain["retreat"].trajectory.duration + 2.0  # half a turn at ≤ 0.84 rad/s


def test_approach_and_lift_follow_straight_lines(kin, limits):
    grasp = top_down_grasp([0.08, -0.55, 0.04], math.radians(35))
    plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits)
    for name, direction in (("approach", [0, 0, -1]), ("lift", [0, 0, 1])):
        frames = kin.frames_batch(plan[name].trajectory.positions)[:, -1]
        pts = frames[:, :3, 3]
        start = pts[0]
        along = (pts - start) @ np.array(direction, dtype=float)
        off_line = np.linalg.norm((pts - start) - along[:, None] * np.array(direction, dtype=float), axis=1)
        assert off_line.max() <= limits.max_line_deviation + 1e-6
        assert np.all(np.diff(along) >= -1e-9)  # never moves backwards along the line
        # the hand keeps pointing down along the whole line
        assert np.degrees(np.arccos(np.clip(-frames[:, 2, 2], -1, 1))).max() < 0.5


def test_a_leaning_grasp_out_of_reach_along_its_approach_lifts_out_to_the_pregrasp_then_straight_up(kin, limits):
    grasp = leaning_grasp([0.06, -0.58, 0.06], 0.8, -0.5)
    plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, opening_m=0.06)
    with pytest.raises(PlanError, match="lift"):  # 15 cm out along the tilted approach: beyond the arm
        plan_cartesian(kin, plan.q_grasp, offset_along_approach(grasp, -0.15), limits, "lift")
    pts = kin.frames_batch(plan["lift"].trajectory.positions)[:, -1, :3, 3]
    pregrasp = offset_along_approach(grasp, -0.10).position
    # it passes the pre-grasp, and ends straight above it with the grasp point 15 cm above the grasp
    assert np.linalg.norm(pts - pregrasp, axis=1).min() < 0.002
    assert np.allclose(pts[-1, :2], pregrasp[:2], atol=0.002)
    assert pts[-1, 2] == pytest.approx(grasp.position[2] + 0.15, abs=0.002)


def test_a_leaning_grasp_at_the_edge_of_the_reach_backs_out_a_shorter_way_before_it_lifts(kin, limits):
    # Pile 3,300,048's book leaning 38° on a duck, half a metre out: neither 15 cm out along the approach
    # nor up from the pre-grasp (10 cm out) is reachable; 5 cm out and then up is.
    grasp = Pose(np.array([-0.0027, -0.5348, 0.0388]), np.array([0.86497, -0.37831, -0.30209, -0.13212]))
    plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, opening_m=0.06)
    grasp = plan.grasp_pose
    for back_out in (0.15, 0.10):
        with pytest.raises(PlanError, match="lift"):
            out = offset_along_approach(grasp, -back_out)
            _, q_out = plan_cartesian(kin, plan.q_grasp, out, limits, "lift")
            plan_cartesian(kin, q_out, offset_vertical(out, grasp.position[2] + 0.15 - out.position[2]), limits, "lift")
    pts = kin.frames_batch(plan["lift"].trajectory.positions)[:, -1, :3, 3]
    out = offset_along_approach(grasp, -0.05).position
    assert np.linalg.norm(pts - out, axis=1).min() < 0.002
    assert np.allclose(pts[-1, :2], out[:2], atol=0.002)
    assert pts[-1, 2] == pytest.approx(grasp.position[2] + 0.15, abs=0.002)
    assert plan["lift"].report.ok


def test_the_pads_are_checked_against_the_table_at_the_gap_the_hand_is_pre_shaped_to(kin, limits):
    # Leaning 37° with the grasp point 40 mm up: fully open, the downhill pad would reach into the table.
    grasp = leaning_grasp([0.0, -0.45, 0.040], -math.pi / 2, math.radians(37.0))
    with pytest.raises(PlanError, match="fingertip_height"):
        plan_pick(kin, OBSERVE_Q, grasp, DROP, limits)
    plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, opening_m=0.060)
    assert plan["approach"].report.ok


def test_with_a_transit_height_the_hand_reaches_the_pregrasp_from_straight_above(kin, limits):
    # A can's grasp 3 cm up, a book standing 12 cm tall beside it: the pre-grasp's pads (10 cm up, 12 mm
    # below the end-effector point) would be at 11.8 cm, under the book's top.
    grasp = top_down_grasp([-0.15, -0.53, 0.03], 0.4)
    transit_z = 0.15
    pregrasp = offset_along_approach(grasp, -0.10).position

    def pads_away_from_the_column(plan):
        """The pads' lowest corner at the samples where the hand is more than 1 cm off the pre-grasp's vertical."""
        frames = np.array([kin.fk(q) for q in plan["to_pregrasp"].trajectory.positions])
        away = np.hypot(frames[:, 0, 3] - pregrasp[0], frames[:, 1, 3] - pregrasp[1]) > 0.01
        return pad_tip_heights(frames[away])

    plain = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits)
    assert pads_away_from_the_column(plain).min() < transit_z - 0.02  # swept in sideways, low
    plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, transit_z=transit_z)
    assert pads_away_from_the_column(plan).min() >= transit_z - 1e-3
    end = kin.fk(plan["to_pregrasp"].trajectory.positions[-1])
    np.testing.assert_allclose(end[:3, 3], pregrasp, atol=1e-3)
    np.testing.assert_allclose(plan["approach"].trajectory.positions[0], plan["to_pregrasp"].trajectory.positions[-1])
    assert validate(plan["to_pregrasp"].trajectory, OBSERVE_Q, limits, kin).ok
    # A transit height the pre-grasp already clears changes nothing.
    low = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, transit_z=0.05)
    np.testing.assert_allclose(low["to_pregrasp"].trajectory.positions, plain["to_pregrasp"].trajectory.positions)


def test_with_a_carry_height_the_object_clears_the_pile_all_the_way_to_above_the_drop(kin, limits):
    # A can gripped 5 cm up (its bottom on the table), a neighbour standing 20 cm tall within reach of the sweep:
    # lifted the plain 15 cm, the can's bottom (at the pads' height less the 5 cm it hangs below them) passes
    # under the neighbour's top, and the joint move to the drop sags lower still.
    grasp = top_down_grasp([0.05, -0.52, 0.05], 0.3)
    carry_z = 0.23
    hang = 0.05  # the can's bottom below the end-effector point

    def lowest_bottom_over_the_pile(plan):
        """The can's bottom, at the lift's end and along the transfer while the hand is within 30 cm of the grasp."""
        qs = np.vstack([plan["lift"].trajectory.positions[-1:], plan["transfer"].trajectory.positions])
        frames = np.array([kin.fk(q) for q in qs])
        near = np.hypot(frames[:, 0, 3] - 0.05, frames[:, 1, 3] + 0.52) <= 0.30
        return (frames[near, 2, 3] - hang).min()

    plain = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits)
    assert lowest_bottom_over_the_pile(plain) < carry_z - 0.05
    plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, carry_z=carry_z)
    assert lowest_bottom_over_the_pile(plan) >= carry_z - 0.005
    lift_end = kin.fk(plan["lift"].trajectory.positions[-1])[:3, 3]
    np.testing.assert_allclose(lift_end, [0.05, -0.52, 0.05 + carry_z], atol=2e-3)
    # The transfer ends at the drop pose, straight below where the level part ended, and is validated.
    drop_end = kin.fk(plan["transfer"].trajectory.positions[-1])
    np.testing.assert_allclose(drop_end[:3, 3], DROP.position, atol=1e-3)
    assert plan["transfer"].report.ok and plan["transfer"].gripper_after == "open"
    # A carry height the plain lift already reaches changes the lift not at all.
    low = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, carry_z=0.10)
    np.testing.assert_allclose(low["lift"].trajectory.positions, plain["lift"].trajectory.positions)


def test_a_leaning_grasp_with_a_carry_height_backs_out_along_its_approach_then_rises_straight_up_to_it(kin, limits):
    # Leaning 35°: backed out 23 cm along the approach, the grasp point rises only 23·cos 35° = 18.8 cm.
    grasp = leaning_grasp([0.0, -0.45, 0.06], 0.0, math.radians(35.0))
    carry_z = 0.23
    plain = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, opening_m=0.06, lift_height=carry_z)
    plain_end = kin.fk(plain["lift"].trajectory.positions[-1])[:3, 3]
    assert plain_end[2] - grasp.position[2] == pytest.approx(carry_z * math.cos(math.radians(35.0)), abs=2e-3)
    plan = plan_pick(kin, OBSERVE_Q, grasp, DROP, limits, opening_m=0.06, carry_z=carry_z)
    pts = kin.frames_batch(plan["lift"].trajectory.positions)[:, -1, :3, 3]
    out = offset_along_approach(plan.grasp_pose, -carry_z).position
    assert np.linalg.norm(pts - out, axis=1).min() < 0.002  # out along the approach first, as far as before
    np.testing.assert_allclose(pts[-1], [out[0], out[1], grasp.position[2] + carry_z], atol=2e-3)  # then up
    assert plan["lift"].report.ok and plan["transfer"].report.ok


def test_cartesian_refines_until_straight(kin, limits):
    q_pre = kin.ik(top_down_grasp([0.0, -0.5, 0.14], 0.0).matrix(), OBSERVE_Q).q
    goal = top_down_grasp([0.0, -0.5, 0.04], 0.0)
    strict = dataclasses.replace(limits, max_line_deviation=0.0002)
    loose, _ = plan_cartesian(kin, q_pre, goal, limits, "approach")
    tight, _ = plan_cartesian(kin, q_pre, goal, strict, "approach")
    assert tight.duration > loose.duration  # more chained stops for the stricter line


def test_unreachable_grasp_names_segment_and_waypoint(kin, limits):
    with pytest.raises(PlanError) as err:
        plan_pick(kin, OBSERVE_Q, top_down_grasp([0.0, -1.3, 0.05], 0.0), DROP, limits)
    assert err.value.segment == "to_pregrasp" and err.value.waypoint == "pregrasp"
    assert "unreachable" in str(err.value)


def test_grasp_below_the_table_is_rejected_with_reasons(kin, limits):
    with pytest.raises(PlanError) as err:
        plan_pick(kin, OBSERVE_Q, top_down_grasp([0.0, -0.5, 0.01], 0.0), DROP, limits)
    assert err.value.segment == "approach"
    assert any(r.startswith("fingertip_height") for r in err.value.reasons)


@pytest.mark.parametrize(
    "grasp", [top_down_grasp([0.05, -0.52, 0.03], 0.4), leaning_grasp([0.0, -0.48, 0.05], 0.2, 0.6)]
)
def test_back_out_retraces_the_approach_up_to_the_clear_height(kin, limits, grasp):
    q_grasp = kin.ik(grasp.matrix(), OBSERVE_Q).q
    traj, q_out = plan_back_out(kin, q_grasp, limits, clear_z=0.20)
    assert validate(traj, q_grasp, limits, kin).ok
    pts = kin.frames_batch(traj.positions)[:, -1, :3, 3]
    back = -approach_direction(grasp)  # the way the hand came down, reversed
    along = (pts - pts[0]) @ back
    off_line = np.linalg.norm((pts - pts[0]) - along[:, None] * back, axis=1)
    assert off_line.max() <= limits.max_line_deviation + 1e-6  # no sideways swing through the pile
    assert np.all(np.diff(along) >= -1e-9) and np.all(np.diff(pts[:, 2]) >= -1e-9)
    assert kin.fk(q_out)[2, 3] == pytest.approx(0.20, abs=1e-3)
    np.testing.assert_allclose(kin.fk(q_out)[:3, :3], kin.fk(q_grasp)[:3, :3], atol=1e-3)  # same hand orientation


def test_back_out_is_nothing_when_the_hand_is_already_clear(kin, limits):
    assert kin.fk(np.asarray(OBSERVE_Q))[2, 3] > 0.20
    assert plan_back_out(kin, OBSERVE_Q, limits, clear_z=0.20) is None
    q_grasp = kin.ik(top_down_grasp([0.05, -0.52, 0.03], 0.4).matrix(), OBSERVE_Q).q
    assert plan_back_out(kin, q_grasp, limits, clear_z=0.0) is None
