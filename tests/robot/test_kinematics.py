"""Numpy FK against PyBullet, the Jacobian, IK round trips, unreachable poses and grasp poses."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from robot.grasp_pose import (
    approach_direction,
    closing_axis,
    flipped,
    leaning_grasp,
    offset_along_approach,
    offset_vertical,
    prefer_symmetric,
    tilted_grasp,
    top_down_grasp,
    yaw_nearest,
)
from robot.kinematics import DEFAULT_URDF, HOME_Q, OBSERVE_Q, Kinematics, rotation_error, wrap_to_pi


@pytest.fixture(scope="module")
def kin() -> Kinematics:
    return Kinematics.from_urdf()


def _errors(kin: Kinematics, q: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    t = kin.fk(q)
    position = float(np.linalg.norm(t[:3, 3] - target[:3, 3]))
    return position, float(np.linalg.norm(rotation_error(target[:3, :3], t[:3, :3])))


def test_chain_read_from_the_urdf(kin):
    assert kin.joint_names == [f"j2n6s200_joint_{i}" for i in range(1, 7)]
    assert kin.continuous.tolist() == [True, False, False, True, True, True]
    assert kin.lower[1:3] == pytest.approx([math.radians(47), math.radians(19)])
    assert kin.upper[1:3] == pytest.approx([math.radians(313), math.radians(341)])
    # Kinova's Home puts the end effector at about (0.2125, −0.2568, 0.507)
    assert kin.fk(HOME_Q)[:3, 3] == pytest.approx([0.2125, -0.2568, 0.507], abs=2e-3)


def test_numpy_fk_equals_pybullet(kin):
    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(DEFAULT_URDF), useFixedBase=True, physicsClientId=cid)
        infos = [p.getJointInfo(body, i, physicsClientId=cid) for i in range(p.getNumJoints(body, physicsClientId=cid))]
        index = {info[1].decode(): info[0] for info in infos}
        ee = next(info[0] for info in infos if info[12].decode() == "j2n6s200_end_effector")
        rng = np.random.default_rng(11)
        qs = np.array([kin.random_configuration(rng) for _ in range(50)])
        batch = kin.frames_batch(qs)[:, -1]
        for q, tb in zip(qs, batch, strict=True):
            for name, qi in zip(kin.joint_names, q, strict=True):
                p.resetJointState(body, index[name], float(qi), physicsClientId=cid)
            st = p.getLinkState(body, ee, computeForwardKinematics=True, physicsClientId=cid)
            t = kin.fk(q)
            np.testing.assert_allclose(t[:3, 3], st[4], atol=1e-6)
            np.testing.assert_allclose(t[:3, :3], np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3), atol=1e-6)
            np.testing.assert_allclose(tb, t, atol=1e-12)
    finally:
        p.disconnect(cid)


def test_jacobian_matches_finite_differences(kin):
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = kin.random_configuration(rng)
        j = kin.jacobian(q)
        t0 = kin.fk(q)
        h = 1e-6
        for i in range(kin.dof):
            dq = np.zeros(kin.dof)
            dq[i] = h
            t1 = kin.fk(q + dq)
            np.testing.assert_allclose((t1[:3, 3] - t0[:3, 3]) / h, j[:3, i], atol=1e-5)
            np.testing.assert_allclose(rotation_error(t1[:3, :3], t0[:3, :3]) / h, j[3:, i], atol=1e-5)


def test_ik_round_trip_on_random_reachable_poses(kin):
    """FK(IK(pose)) within 1 mm / 1° for 240 poses; seeds alternate between near and unrelated configurations."""
    rng = np.random.default_rng(2024)
    for i in range(240):
        q_true = kin.random_configuration(rng)
        target = kin.fk(q_true)
        seed = q_true + rng.normal(0.0, 0.4, kin.dof) if i % 2 else kin.random_configuration(rng)
        seed = np.clip(seed, kin.lower, kin.upper)
        res = kin.ik(target, seed)
        assert res.ok, (i, res.reason)
        pe, oe = _errors(kin, res.q, target)
        assert pe <= 1e-3 and math.degrees(oe) <= 1.0, (i, pe, oe)
        assert res.position_error_m == pytest.approx(pe, abs=1e-9)
        assert kin.within_limits(res.q)
        cont = kin.continuous
        assert np.all(np.abs(res.q[cont] - seed[cont]) <= math.pi + 1e-9), "continuous joints not unwrapped"


def test_ik_prefers_the_current_branch_and_unwraps_continuous_joints(kin):
    q = np.array([0.3, 2.6, 1.2, 4.0, 1.5, 2.0])
    target = kin.fk(q)
    res = kin.ik(target, q + 0.02)
    assert res.ok and np.allclose(res.q, q, atol=1e-3)
    shifted = q + np.array([2, 0, 0, -2, 4, 2]) * math.pi  # same pose, continuous joints turned by whole turns
    res = kin.ik(target, shifted + 0.02)
    assert res.ok and np.allclose(res.q, shifted, atol=1e-3)


def test_unreachable_poses_are_reported_not_answered(kin):
    far = top_down_grasp([2.0, 0.0, 0.2], 0.0).matrix()
    res = kin.ik(far, OBSERVE_Q)
    assert not res.ok and res.q is None and "unreachable" in res.reason
    # Within the reach bound, but the joint 2/3 limits forbid it (no seed of 200 random ones reaches it).
    hard = tilted_grasp([0.0, -0.5, 0.03], 0.0, -0.3).matrix()
    res = kin.ik(hard, OBSERVE_Q)
    assert not res.ok and res.q is None and "unreachable" in res.reason
    assert res.position_error_m > 1e-3
    bad = kin.ik(np.full((4, 4), np.nan), OBSERVE_Q)
    assert not bad.ok and "finite" in bad.reason


@pytest.mark.parametrize("tilt", [0.0, 0.15, 0.3])
def test_grasp_poses_over_the_pile_at_any_theta(kin, tilt):
    """Top-down and tilted grasps at θ ∈ [−90°, 90°) over the pile (around (0, −0.5), radius 0.15) are solved.

    (A tilt < 0 leans the hand back over the base; near the pile centre some θ then need joint 3 below
    its 19° limit and are rightly reported unreachable, see test_unreachable_poses_are_reported_not_answered.)"""
    for x, y in [(0.0, -0.5), (0.12, -0.45), (-0.1, -0.6), (0.05, -0.38), (0.0, -0.64), (-0.14, -0.5)]:
        for theta_deg in range(-90, 90, 30):
            pose = tilted_grasp([x, y, 0.04], math.radians(theta_deg), tilt)
            res = kin.ik(pose.matrix(), OBSERVE_Q)
            assert res.ok, (x, y, theta_deg, tilt, res.reason)
            pe, oe = _errors(kin, res.q, pose.matrix())
            assert pe <= 1e-3 and math.degrees(oe) <= 1.0


def test_drop_zone_is_reachable_top_down_at_any_theta(kin):
    """The tray around (0.40, −0.20) on the table: release poses 10–25 cm above it, any θ, from the lift."""
    q_lift = kin.ik(top_down_grasp([0.0, -0.5, 0.2], 0.0).matrix(), OBSERVE_Q).q
    for dx, dy in [(0.0, 0.0), (0.06, 0.0), (-0.06, 0.0), (0.0, 0.06), (0.0, -0.06)]:
        for z in (0.10, 0.15, 0.25):
            for theta_deg in range(-90, 90, 45):
                pose = top_down_grasp([0.40 + dx, -0.20 + dy, z], math.radians(theta_deg))
                assert kin.ik(pose.matrix(), q_lift).ok, (dx, dy, z, theta_deg)


def test_observe_configuration_keeps_the_arm_out_of_the_camera_view(kin):
    """A D435 (640×480, f ≈ 610 px) at (0, −0.5, 0.8) looking down sees a cone of half-angle atan(400/610)
    (its image diagonal, whatever its roll); every point of the arm above the base column, widened by 5 cm
    for the links' radius, stays outside it at OBSERVE_Q."""
    camera, half_angle = np.array([0.0, -0.5, 0.8]), math.atan(400 / 610)
    joints = [f[:3, 3] for f in kin.frames(OBSERVE_Q)]
    points = [a + (b - a) * s for a, b in zip(joints[:-1], joints[1:], strict=True) for s in np.linspace(0, 1, 11)]
    for pt in points:
        radial = math.hypot(pt[0] - camera[0], pt[1] - camera[1]) - 0.05
        assert radial > (camera[2] - pt[2]) * math.tan(half_angle), pt
    assert kin.fk(OBSERVE_Q)[1, 3] > 0.25  # the hand waits on the far (+y) side of the base


def test_grasp_pose_axes():
    pose = top_down_grasp([0.1, -0.5, 0.05], math.radians(30))
    np.testing.assert_allclose(approach_direction(pose), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(closing_axis(pose), [math.cos(math.radians(30)), math.sin(math.radians(30)), 0],
                               atol=1e-12)
    t = tilted_grasp([0.1, -0.5, 0.05], 0.0, 0.3)
    np.testing.assert_allclose(closing_axis(t), [1, 0, 0], atol=1e-12)  # fingers stay level
    np.testing.assert_allclose(approach_direction(t), [0, math.sin(0.3), -math.cos(0.3)], atol=1e-12)
    pre = offset_along_approach(pose, -0.1)
    np.testing.assert_allclose(pre.position, [0.1, -0.5, 0.15], atol=1e-12)
    np.testing.assert_allclose(offset_vertical(t, 0.2).position, [0.1, -0.5, 0.25], atol=1e-12)
    f = flipped(pose)
    np.testing.assert_allclose(approach_direction(f), approach_direction(pose), atol=1e-12)
    np.testing.assert_allclose(closing_axis(f), -closing_axis(pose), atol=1e-12)
    with pytest.raises(ValueError, match="tilt"):
        tilted_grasp([0, 0, 0], 0.0, 2.0)
    with pytest.raises(ValueError, match="centre"):
        top_down_grasp([0, 0], 0.0)


def test_a_leaning_grasp_closes_across_the_leaning_faces_and_comes_down_their_normal():
    lean = math.radians(30)
    pose = leaning_grasp([0.1, -0.5, 0.05], math.radians(90), lean)
    r = pose.matrix()[:3, :3]
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    # the closing axis is raised out of the table plane (falls towards +u), the approach runs down the
    # normal of a surface facing +u: both in the vertical plane through u = +y
    np.testing.assert_allclose(closing_axis(pose), [0, math.cos(lean), -math.sin(lean)], atol=1e-12)
    np.testing.assert_allclose(approach_direction(pose), [0, -math.sin(lean), -math.cos(lean)], atol=1e-12)
    flat = leaning_grasp([0.1, -0.5, 0.05], 0.4, 0.0)
    np.testing.assert_allclose(flat.matrix(), top_down_grasp([0.1, -0.5, 0.05], 0.4).matrix(), atol=1e-12)
    with pytest.raises(ValueError, match="lean"):
        leaning_grasp([0, 0, 0], 0.0, math.pi / 2)


def test_leaning_grasps_over_the_pile_are_solved(kin):
    """Leans of 25° and 40° over the pile are solved at nearly any θ; the few that are not put the wrist
    back over the base and need joints past their limits, and IK reports them unreachable (so does the
    planner, and the tree tries the next grasp)."""
    solved = {25: 0, 40: 0}
    for x, y in [(0.0, -0.5), (0.12, -0.45), (-0.1, -0.6), (0.05, -0.38)]:
        for theta_deg in range(-90, 90, 30):
            for lean_deg in (-40, -25, 25, 40):
                pose = leaning_grasp([x, y, 0.06], math.radians(theta_deg), math.radians(lean_deg))
                solved[abs(lean_deg)] += kin.ik(pose.matrix(), OBSERVE_Q).ok
    assert solved[25] >= 46
    assert solved[40] >= 40


def test_symmetric_grasp_spares_the_wrist(kin):
    q_now = OBSERVE_Q
    for theta_deg in range(-90, 90, 15):
        pose = top_down_grasp([0.05, -0.5, 0.05], math.radians(theta_deg))
        chosen = prefer_symmetric(pose, q_now, kin)
        res = kin.ik(chosen.matrix(), q_now)
        assert res.ok and abs(float(wrap_to_pi(res.q[5] - q_now[5]))) <= math.pi / 2 + 1e-6
        assert chosen is pose or np.allclose(closing_axis(chosen), -closing_axis(pose))
    assert yaw_nearest(math.radians(80), math.radians(-90)) == pytest.approx(math.radians(-100))
    assert yaw_nearest(0.1, 0.0) == pytest.approx(0.1)
