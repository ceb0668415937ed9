"""The URDF as PyBullet loads it against Kinova's classic DH table, and the hand's geometry."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
import pytest

from robot.gripper_geometry import KG2
from robot.kinematics import DEFAULT_URDF, FINGERTIP_BEYOND_EE_M

# Classic DH of the j2n6 (shared/reference/kinova-gen2.md): T = Rz(θ)·Tz(d)·Tx(a)·Rx(α), θ = sign·q + offset.
D1, D2, D3, D4, D5, D6, E2, K = 0.2755, 0.41, 0.2073, 0.0741, 0.0741, 0.160, 0.0098, 0.57735
DH = [  # a, d, alpha, sign, offset
    (0.0, D1, math.pi / 2, -1, 0.0),
    (D2, 0.0, math.pi, 1, -math.pi / 2),
    (0.0, -E2, math.pi / 2, 1, math.pi / 2),
    (0.0, -(D3 + K * D4), math.pi / 3, 1, 0.0),
    (0.0, -K * (D4 + D5), math.pi / 3, 1, -math.pi),
    (0.0, -(K * D5 + D6), math.pi, 1, math.pi / 2),
]
ARM = [f"j2n6s200_joint_{i}" for i in range(1, 7)]
FINGERS = ["j2n6s200_joint_finger_1", "j2n6s200_joint_finger_2"]


def dh_fk(q: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    for (a, d, alpha, sign, offset), qi in zip(DH, q, strict=True):
        th = sign * qi + offset
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
        t = t @ np.array(
            [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]
        )
    return t


@pytest.fixture(scope="module")
def bullet():
    cid = p.connect(p.DIRECT)
    body = p.loadURDF(str(DEFAULT_URDF), useFixedBase=True, physicsClientId=cid)
    infos = [p.getJointInfo(body, i, physicsClientId=cid) for i in range(p.getNumJoints(body, physicsClientId=cid))]
    joints = {info[1].decode(): info[0] for info in infos}
    links = {info[12].decode(): info[0] for info in infos}  # a link's index is that of its parent joint
    yield cid, body, joints, links
    p.disconnect(cid)


def _set(cid, body, joints, q, fingers=0.0):
    for name, qi in zip(ARM, q, strict=True):
        p.resetJointState(body, joints[name], float(qi), physicsClientId=cid)
    for name in FINGERS:
        p.resetJointState(body, joints[name], fingers, physicsClientId=cid)


def _link_pose(cid, body, index) -> np.ndarray:
    st = p.getLinkState(body, index, computeForwardKinematics=True, physicsClientId=cid)
    t = np.eye(4)
    t[:3, :3] = np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)
    t[:3, 3] = st[4]
    return t


def test_joint_names_types_and_limits(bullet):
    cid, body, joints, links = bullet
    info = {name: p.getJointInfo(body, i, physicsClientId=cid) for name, i in joints.items()}
    assert set(ARM + FINGERS) <= set(info)
    for name, lower, upper in (("j2n6s200_joint_2", 47, 313), ("j2n6s200_joint_3", 19, 341)):
        assert info[name][2] == p.JOINT_REVOLUTE
        assert info[name][8] == pytest.approx(math.radians(lower))
        assert info[name][9] == pytest.approx(math.radians(upper))
    for name in ("j2n6s200_joint_1", "j2n6s200_joint_4", "j2n6s200_joint_5", "j2n6s200_joint_6"):
        assert info[name][2] == p.JOINT_REVOLUTE and info[name][8] > info[name][9]  # continuous: lower 0 > upper −1
    assert [info[n][11] for n in ARM] == pytest.approx([0.628] * 3 + [0.838] * 3)
    assert [info[n][10] for n in ARM] == pytest.approx([40, 80, 40, 20, 20, 20])
    for name in FINGERS:
        assert info[name][2] == p.JOINT_PRISMATIC
        assert (info[name][8], info[name][9]) == pytest.approx((0.0, 0.0425))
    masses = {name: p.getDynamicsInfo(body, links[name], physicsClientId=cid)[0] for name in
              ("j2n6s200_link_1", "j2n6s200_link_2", "j2n6s200_link_3", "j2n6s200_link_4", "j2n6s200_link_6")}
    assert masses == pytest.approx({"j2n6s200_link_1": 0.748, "j2n6s200_link_2": 0.99, "j2n6s200_link_3": 0.676,
                                    "j2n6s200_link_4": 0.426, "j2n6s200_link_6": 0.78})
    base = ET.parse(DEFAULT_URDF).getroot().find("link[@name='j2n6s200_link_base']/inertial/mass")
    assert float(base.get("value")) == pytest.approx(0.468)  # a fixed base reads as mass 0 in PyBullet
    assert p.getDynamicsInfo(body, links["j2n6s200_link_finger_1"], physicsClientId=cid)[1] == pytest.approx(1.2)


def test_end_effector_matches_dh_at_random_configurations(bullet):
    cid, body, joints, links = bullet
    rng = np.random.default_rng(7)
    lo = np.array([0, math.radians(47), math.radians(19), 0, 0, 0])
    hi = np.array([2 * math.pi, math.radians(313), math.radians(341), 2 * math.pi, 2 * math.pi, 2 * math.pi])
    worst_mm, worst_deg = 0.0, 0.0
    for _ in range(150):
        q = rng.uniform(lo, hi)
        _set(cid, body, joints, q)
        urdf, dh = _link_pose(cid, body, links["j2n6s200_end_effector"]), dh_fk(q)
        worst_mm = max(worst_mm, 1000 * float(np.linalg.norm(urdf[:3, 3] - dh[:3, 3])))
        cos = (np.trace(urdf[:3, :3].T @ dh[:3, :3]) - 1) / 2
        worst_deg = max(worst_deg, math.degrees(math.acos(min(1.0, max(-1.0, cos)))))
    assert worst_mm <= 1.0 and worst_deg <= 0.1, (worst_mm, worst_deg)


def _pad_origin(link: str) -> np.ndarray:
    """The pad's centre in its finger link frame: the collision box 0.012 × 0.02 × 0.045."""
    root = ET.parse(DEFAULT_URDF).getroot()
    for col in root.find(f"link[@name='{link}']").findall("collision"):
        size = [float(v) for v in col.find("geometry/box").get("size").split()]
        if size == pytest.approx([KG2.pad_thickness_m, KG2.pad_width_m, KG2.pad_length_m]):
            return np.array([float(v) for v in col.find("origin").get("xyz").split()] + [1.0])
    raise AssertionError(f"{link} has no pad box of robot/gripper_geometry.py's size")


def test_grasp_point_is_between_the_pads_and_axes_are_documented(bullet):
    """The end effector lies on the closing axis midway between the pads, their tips FINGERTIP_BEYOND_EE_M
    beyond it along the approach (+z); finger 1 on +x; the pads' faces 85 mm − 2·travel apart."""
    cid, body, joints, links = bullet
    rng = np.random.default_rng(3)
    pad1, pad2 = _pad_origin("j2n6s200_link_finger_1"), _pad_origin("j2n6s200_link_finger_2")
    for finger in (0.0, 0.02, 0.0425):
        q = rng.uniform([0, 1.2, 0.6, 0, 0, 0], [6, 5, 5.5, 6, 6, 6])
        _set(cid, body, joints, q, finger)
        ee = _link_pose(cid, body, links["j2n6s200_end_effector"])
        c1 = (_link_pose(cid, body, links["j2n6s200_link_finger_1"]) @ pad1)[:3]
        c2 = (_link_pose(cid, body, links["j2n6s200_link_finger_2"]) @ pad2)[:3]
        mid = ee[:3, :3].T @ ((c1 + c2) / 2 - ee[:3, 3])  # in the end-effector frame
        np.testing.assert_allclose(mid[:2], [0.0, 0.0], atol=1e-6)
        assert mid[2] + KG2.pad_length_m / 2 == pytest.approx(FINGERTIP_BEYOND_EE_M, abs=1e-6)
        np.testing.assert_allclose((c1 - c2) / np.linalg.norm(c1 - c2), ee[:3, 0], atol=1e-6)
        assert np.linalg.norm(c1 - c2) - KG2.pad_thickness_m == pytest.approx(KG2.max_opening_m - 2 * finger, abs=1e-6)
        # +z is the approach: it points from the wrist (link 6 origin) through the grasp point
        wrist = _link_pose(cid, body, links["j2n6s200_link_6"])[:3, 3]
        np.testing.assert_allclose((ee[:3, 3] - wrist) / 0.16, ee[:3, 2], atol=1e-6)


def test_fingers_never_touch_the_hand_and_only_pads_touch_each_other(bullet):
    cid, body, joints, links = bullet
    hand = links["j2n6s200_link_6"]
    f1, f2 = links["j2n6s200_link_finger_1"], links["j2n6s200_link_finger_2"]
    for finger in np.linspace(0.0, 0.0425, 6):
        _set(cid, body, joints, np.array([0.0, math.pi, math.pi, 0.0, math.pi, 0.0]), float(finger))
        for f in (f1, f2):
            near = p.getClosestPoints(body, body, 0.01, linkIndexA=f, linkIndexB=hand, physicsClientId=cid)
            assert all(c[8] > 0.001 for c in near), f"finger touches the hand at travel {finger}"
        gap = p.getClosestPoints(body, body, 0.2, linkIndexA=f1, linkIndexB=f2, physicsClientId=cid)
        assert min(c[8] for c in gap) == pytest.approx(0.085 - 2 * finger, abs=1e-3)


def test_the_hand_body_is_where_the_grasp_planner_keeps_it_clear(bullet):
    """The palm plate and the wrist of robot/gripper_geometry.py are link 6's collision shapes: probes just
    under the palm's footprint and beside the wrist are clear of it, probes just inside touch it (in the
    end-effector frame: x the closing axis, y across it, −z up the approach)."""
    cid, body, joints, links = bullet
    hand = links["j2n6s200_link_6"]
    _set(cid, body, joints, np.array([0.0, math.pi, math.pi, 0.0, math.pi, 0.0]), 0.0)
    ee = _link_pose(cid, body, links["j2n6s200_end_effector"])
    probe = p.createMultiBody(0, p.createCollisionShape(p.GEOM_SPHERE, radius=1e-4, physicsClientId=cid),
                              physicsClientId=cid)

    def distance(along, across, up):
        p.resetBasePositionAndOrientation(probe, (ee @ [along, across, -up, 1.0])[:3], (0, 0, 0, 1),
                                          physicsClientId=cid)
        near = p.getClosestPoints(probe, body, 0.05, linkIndexB=hand, physicsClientId=cid)
        return min(c[8] for c in near) if near else 0.05

    g = KG2
    length, width, palm, wrist, radius = (g.palm_half_length_m, g.palm_half_width_m, g.palm_above_ee_m,
                                          g.wrist_above_ee_m, g.wrist_radius_m)
    for along in np.linspace(-length, length, 7):
        for across in np.linspace(-width, width, 5):
            assert distance(along, across, palm - 0.002) > 0.001  # just under the palm: clear
    for along, across in ((0.0, 0.0), (length - 0.002, width - 0.002), (-length + 0.002, -width + 0.002)):
        assert distance(along, across, palm + 0.002) < 0.0  # just inside the palm plate
    assert distance(length + 0.003, 0.0, palm + 0.005) > 0.001  # beyond the palm's ends
    assert distance(0.0, radius + 0.003, wrist + 0.02) > 0.001  # beside the wrist
    assert distance(0.0, radius - 0.003, wrist + 0.02) < 0.0  # inside it
    assert distance(0.0, width + 0.005, wrist - 0.004) > 0.001  # beside the palm, under the wrist: clear
    p.removeBody(probe, physicsClientId=cid)  # the module's other tests see the arm alone
