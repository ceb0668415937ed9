"""Safety validation of a sampled joint trajectory before anything moves.

`validate` applies every rule and collects all violations; a trajectory is sent to an arm only when
the report is ok. Rules (the `rules` list of the report names the ones that fired):

  shape               arrays of one length, one column per joint, at least one sample
  finite              no NaN or infinity anywhere (then nothing else is checked)
  sample_period       times start at 0 and advance by exactly the limits' sample period
  position_limit      limited joints inside their URDF limits at every sample
  velocity_limit      |v| within the per-joint limit at every sample
  acceleration_limit  |a| within the per-joint limit at every sample
  sample_jump         consecutive positions no further apart than the velocity limit allows
  start_continuity    first sample equal to the current state (position and velocity)
  end_at_rest         the last sample's velocity is zero
  workspace           end effector and wrist inside the workspace box
  ee_height           grasp point above the table by min_ee_height
  fingertip_height    the open finger pads' lowest corner above min_fingertip_height (pads at the gap the hand
                      is pre-shaped to when the caller gives it, fully open otherwise)
  wrist_height        elbow and wrist joints (links 3–6) above min_wrist_height
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robot.gripper_geometry import KG2
from robot.kinematics import FINGERTIP_BEYOND_EE_M, PAD_HALF_WIDTH_M, Kinematics
from robot.limits import Limits
from robot.types import Trajectory

# Floating-point slack on the limits: a Ruckig profile touches its limits exactly.
_REL_TOL = 1e-6
_ABS_TOL = 1e-9
# Links whose origins count as "the wrist" (and the elbow): links 3, 4, 5, 6 (frames 2…5).
_WRIST_FRAMES = (2, 3, 4, 5)


@dataclass
class ValidationReport:
    """ok is True when no rule fired; reasons are human-readable, `rules` the rule names that fired."""

    ok: bool
    reasons: list[str] = field(default_factory=list)
    rules: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return "valid" if self.ok else "; ".join(self.reasons)


class _Collector:
    def __init__(self) -> None:
        self.reasons: list[str] = []
        self.rules: list[str] = []

    def add(self, rule: str, message: str) -> None:
        self.reasons.append(f"{rule}: {message}")
        if rule not in self.rules:
            self.rules.append(rule)

    def report(self) -> ValidationReport:
        return ValidationReport(not self.reasons, self.reasons, self.rules)


def _first(mask: np.ndarray) -> tuple[int, int]:
    idx = np.argwhere(mask)
    return int(idx[0][0]), int(idx[0][1]) if idx.shape[1] > 1 else 0


def validate(
    traj: Trajectory,
    q_current: np.ndarray,
    limits: Limits,
    kinematics: Kinematics,
    v_current: np.ndarray | None = None,
    pad_gap_m: float | None = None,
) -> ValidationReport:
    """Check traj against every rule; v_current defaults to rest (zero velocity). pad_gap_m: the widest the
    pads are apart while it runs (the hand pre-shaped to a grasp's opening), for the fingertip rule; the
    hand's full opening when not given."""
    out = _Collector()
    names = kinematics.joint_names
    dof = kinematics.dof
    if tuple(limits.joint_names) != tuple(names):
        out.add("shape", f"limits are for joints {list(limits.joint_names)}, the kinematics has {names}")
        return out.report()
    t = np.asarray(traj.times, dtype=float)
    q = np.asarray(traj.positions, dtype=float)
    v = np.asarray(traj.velocities, dtype=float)
    a = np.asarray(traj.accelerations, dtype=float)
    q_current = np.asarray(q_current, dtype=float).reshape(-1)
    v_current = np.zeros(dof) if v_current is None else np.asarray(v_current, dtype=float).reshape(-1)
    n = t.shape[0] if t.ndim == 1 else -1
    for label, arr in (("positions", q), ("velocities", v), ("accelerations", a)):
        if arr.ndim != 2 or arr.shape != (n, dof):
            out.add("shape", f"{label} have shape {arr.shape}, expected ({n}, {dof}) for {n} times and {dof} joints")
    if n < 1:
        out.add("shape", "the trajectory has no samples")
    if q_current.shape != (dof,) or v_current.shape != (dof,):
        out.add("shape", f"the current state must have {dof} positions and velocities")
    if out.reasons:
        return out.report()

    for label, arr in (("times", t[:, None]), ("positions", q), ("velocities", v), ("accelerations", a),
                       ("current state", np.vstack([q_current, v_current]))):
        bad = ~np.isfinite(arr)
        if bad.any():
            i, j = _first(bad)
            out.add("finite", f"{label} hold {int(bad.sum())} non-finite value(s), first at sample {i}, column {j}")
    if out.reasons:
        return out.report()

    dt = limits.sample_period
    expected = np.arange(n) * dt
    if abs(t[0]) > 1e-9 or np.any(np.abs(t - expected) > 1e-6):
        i = int(np.argmax(np.abs(t - expected) > 1e-6)) if abs(t[0]) <= 1e-9 else 0
        out.add("sample_period", f"times must be k * {dt:.6f} s from 0; sample {i} is at {t[i]:.6f} s")

    lower, upper = kinematics.lower, kinematics.upper
    for j in range(dof):
        if kinematics.continuous[j]:
            continue
        bad = (q[:, j] < lower[j] - _ABS_TOL) | (q[:, j] > upper[j] + _ABS_TOL)
        if bad.any():
            i = int(np.argmax(bad))
            out.add("position_limit", f"{names[j]} at sample {i} (t={t[i]:.3f} s) is {q[i, j]:.4f} rad, outside "
                    f"[{lower[j]:.4f}, {upper[j]:.4f}] ({int(bad.sum())} samples)")

    for rule, arr, lim, unit in (("velocity_limit", v, limits.max_velocity, "rad/s"),
                                 ("acceleration_limit", a, limits.max_acceleration, "rad/s^2")):
        bad = np.abs(arr) > lim * (1 + _REL_TOL) + _ABS_TOL
        for j in np.nonzero(bad.any(axis=0))[0]:
            i = int(np.argmax(bad[:, j]))
            out.add(rule, f"{names[j]} at sample {i} (t={t[i]:.3f} s) is {arr[i, j]:.4f} {unit}, limit "
                    f"{lim[j]:.4f} ({int(bad[:, j].sum())} samples)")

    if n > 1:
        step = np.abs(np.diff(q, axis=0))
        bad = step > limits.max_velocity * dt * (1 + 1e-3) + _ABS_TOL
        for j in np.nonzero(bad.any(axis=0))[0]:
            i = int(np.argmax(bad[:, j]))
            out.add("sample_jump", f"{names[j]} moves {step[i, j]:.4f} rad between samples {i} and {i + 1}, more "
                    f"than {limits.max_velocity[j]:.3f} rad/s allows in {dt:.6f} s")

    dq0 = np.abs(q[0] - q_current)
    if np.any(dq0 > limits.max_start_discontinuity):
        j = int(np.argmax(dq0))
        out.add("start_continuity", f"first sample of {names[j]} is {dq0[j]:.4f} rad from the current position "
                f"(at most {limits.max_start_discontinuity} rad)")
    dv0 = np.abs(v[0] - v_current)
    if np.any(dv0 > limits.max_velocity_jump):
        j = int(np.argmax(dv0))
        out.add("start_continuity", f"first sample of {names[j]} has velocity {v[0, j]:.4f} rad/s, the arm "
                f"{v_current[j]:.4f} rad/s (at most {limits.max_velocity_jump} rad/s apart)")
    if np.any(np.abs(v[-1]) > limits.max_velocity_jump):
        j = int(np.argmax(np.abs(v[-1])))
        out.add("end_at_rest", f"last sample of {names[j]} still moves at {v[-1, j]:.4f} rad/s")

    _check_cartesian(q, t, limits, kinematics, out, pad_gap_m)
    return out.report()


def pad_tip_heights(T_base_ee: np.ndarray, pad_gap_m: float | None = None) -> np.ndarray:
    """The open finger pads' lowest corner (base z) for end-effector poses (…, 4, 4): ±(gap/2 + pad
    thickness) along the closing axis x, ±half a pad's width along y, the tips along the approach z. The
    gap is the hand's full opening when not given."""
    gap = KG2.max_opening_m if pad_gap_m is None else min(pad_gap_m, KG2.max_opening_m)
    outer_x = gap / 2 + KG2.pad_thickness_m
    t = np.asarray(T_base_ee, dtype=float)
    return (t[..., 2, 3] + FINGERTIP_BEYOND_EE_M * t[..., 2, 2]
            - outer_x * np.abs(t[..., 2, 0]) - PAD_HALF_WIDTH_M * np.abs(t[..., 2, 1]))


def _check_cartesian(q: np.ndarray, t: np.ndarray, limits: Limits, kinematics: Kinematics, out: _Collector,
                     pad_gap_m: float | None = None) -> None:
    frames = kinematics.frames_batch(q)  # (n, dof + 1, 4, 4)
    ee = frames[:, -1]
    ee_p = ee[:, :3, 3]
    wrist = frames[:, list(_WRIST_FRAMES)][:, :, :3, 3]  # (n, 4, 3); one advanced index at a time
    lo, hi = limits.workspace_min, limits.workspace_max

    def outside(points: np.ndarray) -> np.ndarray:
        return np.any((points < lo - _ABS_TOL) | (points > hi + _ABS_TOL), axis=-1)

    bad = outside(ee_p)
    if bad.any():
        i = int(np.argmax(bad))
        out.add("workspace", f"end effector leaves the box {lo.tolist()} … {hi.tolist()} at sample {i} "
                f"(t={t[i]:.3f} s, at {np.round(ee_p[i], 3).tolist()}; {int(bad.sum())} samples)")
    bad = outside(wrist)
    if bad.any():
        i, k = _first(bad)
        out.add("workspace", f"{kinematics.link_names[_WRIST_FRAMES[k]]} leaves the box {lo.tolist()} … "
                f"{hi.tolist()} at sample {i} (t={t[i]:.3f} s, at {np.round(wrist[i, k], 3).tolist()}; "
                f"{int(bad.any(axis=1).sum())} samples)")

    bad = ee_p[:, 2] < limits.min_ee_height - _ABS_TOL
    if bad.any():
        i = int(np.argmax(bad))
        out.add("ee_height", f"grasp point at {ee_p[i, 2]:.4f} m at sample {i} (t={t[i]:.3f} s), below "
                f"{limits.min_ee_height} m above the table")

    tip_z = pad_tip_heights(ee, pad_gap_m)
    bad = tip_z < limits.min_fingertip_height - _ABS_TOL
    if bad.any():
        i = int(np.argmax(bad))
        out.add("fingertip_height", f"finger pads reach {tip_z[i]:.4f} m at sample {i} (t={t[i]:.3f} s), below "
                f"{limits.min_fingertip_height} m")

    wz = wrist[:, :, 2]
    bad = wz < limits.min_wrist_height - _ABS_TOL
    if bad.any():
        i, k = _first(bad)
        link = kinematics.link_names[_WRIST_FRAMES[k]]
        out.add("wrist_height", f"{link} at {wz[i, k]:.4f} m at sample {i} (t={t[i]:.3f} s), below "
                f"{limits.min_wrist_height} m above the table")
