"""Forward kinematics, geometric Jacobian and damped-least-squares IK for the j2n6s200, from its URDF.

The chain (base → joint 1 … joint 6 → end effector) is read once from `robot/description/j2n6s200.urdf`
with xml.etree and evaluated with numpy, so planning needs no simulator at run time.

End-effector frame (`j2n6s200_end_effector`, Kinova's: 0.16 m beyond joint 6, rpy π 0 π/2):
  +z is the approach direction (out of the palm, along joint 6's axis away from the wrist),
  +x is the finger closing axis (finger 1 on +x, finger 2 on −x), +y = z × x.
Its origin is the grasp point: on the closing axis midway between the finger pads, where their inner
faces meet when closed, `FINGERTIP_BEYOND_EE_M` (12 mm) short of the pad tips along the approach.
Joint 6 rotates about the approach axis, so a pose turned by π about its z is the same parallel-jaw
grasp with q6 changed by π.

The hand is modelled with two PRISMATIC fingers (a documented approximation of Kinova's revolute
fingers): each moves 0 (open) … 0.0425 m towards the centre along the end-effector x axis (85 mm
opening); the pad geometry is robot/gripper_geometry.py's, which the URDF mirrors (a test checks it).

IK: Levenberg–Marquardt damped least squares on the 6-D pose error; the limited joints (2, 3) are
clamped to their URDF limits at every step; the continuous joints (1, 4, 5, 6) are unwrapped at the
end to the value nearest the current configuration. Seeds: the current configuration first, then a
fixed, deterministic set turned towards the target's azimuth. A pose that does not converge to the
tolerances from any seed is reported unreachable (`ok=False`, with the reason) — never answered with
the best wrong configuration.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot.gripper_geometry import KG2

DEFAULT_URDF = Path(__file__).resolve().parent / "description" / "j2n6s200.urdf"
EE_LINK = "j2n6s200_end_effector"

# Finger pad geometry (mirrors the URDF, see robot/gripper_geometry.py): how far the pads reach beyond
# the grasp point along +z, half the pad width along y (an open pad's outer face along x depends on the gap:
# robot.validation).
FINGERTIP_BEYOND_EE_M = KG2.pad_below_ee_m
PAD_HALF_WIDTH_M = KG2.pad_width_m / 2

# Kinova's "Home" (the arm's MoveHome position): end effector near (0.21, −0.26, 0.51) m.
HOME_Q = np.array([4.8047, 2.9248, 1.002, 4.2032, 1.4458, 1.3233])
# Arm folded like Home but turned by joint 1 to the +y side, away from the pile around (0, −0.5, 0)
# and out of the view of a camera looking down on it from (0, −0.5, 0.8): end effector near
# (0.00, 0.33, 0.51) m; every link stays outside the D435's view cone (tests/robot/test_kinematics.py).
OBSERVE_Q = np.array([2.3500, 2.9248, 1.002, 4.2032, 1.4458, 1.3233])


@dataclass(frozen=True)
class IKResult:
    """Outcome of an IK query. `q` is None unless `ok`; the errors are those of the best attempt."""

    ok: bool
    q: np.ndarray | None
    position_error_m: float
    orientation_error_rad: float
    reason: str


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF rpy: R = Rz(y) · Ry(p) · Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _origin(elem: ET.Element | None) -> np.ndarray:
    t = np.eye(4)
    if elem is None:
        return t
    xyz = [float(v) for v in elem.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in elem.get("rpy", "0 0 0").split()]
    t[:3, :3] = _rpy_matrix(*rpy)
    t[:3, 3] = xyz
    return t


def rotation_error(r_target: np.ndarray, r_current: np.ndarray) -> np.ndarray:
    """Rotation vector w (base frame) with exp([w]) · R_current = R_target; |w| is the angle (rad)."""
    r = r_target @ r_current.T
    cos_a = max(-1.0, min(1.0, (r[0, 0] + r[1, 1] + r[2, 2] - 1.0) * 0.5))
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    angle = math.acos(cos_a)
    s = math.sin(angle)
    if s > 1e-6:
        return v * (angle / (2.0 * s))
    if cos_a > 0:  # near identity: first order
        return 0.5 * v
    # near π: axis from the diagonal of (R + I) / 2 = a aᵀ
    d = np.sqrt(np.maximum((np.diag(r) + 1.0) * 0.5, 0.0))
    k = int(np.argmax(d))
    axis = (r[:, k] + np.eye(3)[:, k]) * 0.5 / d[k]
    axis /= np.linalg.norm(axis)
    if v @ axis < 0:
        axis = -axis
    return axis * angle


def rotation_error_batch(r_target: np.ndarray, r_current: np.ndarray) -> np.ndarray:
    """`rotation_error` for a stack of current rotations (N, 3, 3) → (N, 3)."""
    r = r_target @ r_current.transpose(0, 2, 1)
    cos_a = np.clip((np.trace(r, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    v = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    angle = np.arccos(cos_a)
    s = np.sin(angle)
    scale = np.where(s > 1e-6, angle / (2.0 * np.maximum(s, 1e-12)), 0.5)
    w = v * scale[:, None]
    for i in np.nonzero((s <= 1e-6) & (cos_a < 0))[0]:  # near π: rare, do it exactly
        w[i] = rotation_error(r_target, r_current[i])
    return w


def wrap_to_pi(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into [−π, π)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


class Kinematics:
    """FK / Jacobian / IK of one serial chain read from a URDF (the arm of the j2n6s200 by default)."""

    def __init__(
        self,
        joint_names: list[str],
        origins: list[np.ndarray],
        axes: list[np.ndarray],
        lower: np.ndarray,
        upper: np.ndarray,
        continuous: np.ndarray,
        velocity_limits: np.ndarray,
        link_names: list[str],
        ee_origin: np.ndarray,
    ) -> None:
        self.joint_names = list(joint_names)
        self.link_names = list(link_names)  # child link of each joint
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.continuous = np.asarray(continuous, dtype=bool)
        self.velocity_limits = np.asarray(velocity_limits, dtype=float)
        self.dof = len(joint_names)
        self._origins = [np.asarray(o, dtype=float) for o in origins]
        self._axes = [np.asarray(a, dtype=float) / np.linalg.norm(a) for a in axes]
        self._ee = np.asarray(ee_origin, dtype=float)
        # Rodrigues: R(q) = I + sin q · K + (1 − cos q) · K²  with K the axis' cross-product matrix.
        self._k = []
        for a in self._axes:
            k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            self._k.append((k, k @ k))
        self._or = [o[:3, :3].copy() for o in self._origins]
        self._op = [o[:3, 3].copy() for o in self._origins]
        self._axes_arr = np.array(self._axes)
        self._or_py = [o.tolist() for o in self._or]
        self._op_py = [o.tolist() for o in self._op]
        self._axes_py = [a.tolist() for a in self._axes]
        self._ee_r_py = self._ee[:3, :3].tolist()
        self._ee_p_py = self._ee[:3, 3].tolist()
        self._z_axis = [bool(np.allclose(a, (0.0, 0.0, 1.0))) for a in self._axes]
        self._seed_bank = self._make_seed_bank()
        self._reach_bound = self._compute_reach_bound()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(cls, path: str | Path = DEFAULT_URDF, ee_link: str = EE_LINK) -> Kinematics:
        """Read the chain from the URDF's root link to `ee_link` (fixed joints folded into the origins)."""
        path = Path(path)
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as e:
            raise ValueError(f"{path}: cannot read URDF: {e}") from e
        by_child = {}
        for j in root.findall("joint"):
            child = j.find("child")
            if child is None:
                raise ValueError(f"{path}: joint {j.get('name')!r} has no <child>")
            by_child[child.get("link")] = j
        if ee_link not in by_child:
            raise ValueError(f"{path}: no joint leads to link {ee_link!r}")
        chain = []
        link = ee_link
        while link in by_child:
            j = by_child[link]
            chain.append(j)
            link = j.find("parent").get("link")
        chain.reverse()

        names, origins, axes, lo, hi, cont, vel, links = [], [], [], [], [], [], [], []
        pending = np.eye(4)  # fixed transforms accumulate into the next joint's origin
        for j in chain:
            kind = j.get("type")
            t = pending @ _origin(j.find("origin"))
            if kind == "fixed":
                pending = t
                continue
            if kind not in ("revolute", "continuous"):
                raise ValueError(f"{path}: joint {j.get('name')!r} of type {kind!r} in the arm chain")
            pending = np.eye(4)
            axis_el = j.find("axis")
            axis = [float(v) for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()]
            limit = j.find("limit")
            names.append(j.get("name"))
            origins.append(t)
            axes.append(np.array(axis))
            links.append(j.find("child").get("link"))
            if kind == "continuous":
                lo.append(-np.inf)
                hi.append(np.inf)
                cont.append(True)
            else:
                lo.append(float(limit.get("lower")))
                hi.append(float(limit.get("upper")))
                cont.append(False)
            vel.append(float(limit.get("velocity")) if limit is not None and limit.get("velocity") else np.inf)
        return cls(names, origins, axes, np.array(lo), np.array(hi), np.array(cont), np.array(vel), links, pending)

    # ------------------------------------------------------------------ forward kinematics
    def _chain_py(self, q) -> tuple[list[tuple], list[tuple]]:
        """Rotations (row tuples) and origins (base frame) of each joint's child link, then of the end
        effector, in plain Python floats written out: for 3×3 matrices that is several times faster
        than numpy, and IK calls this hundreds of times per query."""
        rs, ps = [], []
        a0, a1, a2 = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)  # rows of the running rotation
        px = py = pz = 0.0
        for i in range(self.dof):
            (o00, o01, o02), (o10, o11, o12), (o20, o21, o22) = self._or_py[i]
            tx, ty, tz = self._op_py[i]
            px, py, pz = (a0[0] * tx + a0[1] * ty + a0[2] * tz + px, a1[0] * tx + a1[1] * ty + a1[2] * tz + py,
                          a2[0] * tx + a2[1] * ty + a2[2] * tz + pz)
            rows = []
            for x0, x1, x2 in (a0, a1, a2):  # row of (running rotation · joint origin rotation)
                rows.append((x0 * o00 + x1 * o10 + x2 * o20, x0 * o01 + x1 * o11 + x2 * o21,
                             x0 * o02 + x1 * o12 + x2 * o22))
            c, s = math.cos(q[i]), math.sin(q[i])
            if self._z_axis[i]:  # · Rz(q)
                a0, a1, a2 = ((m0 * c + m1 * s, m1 * c - m0 * s, m2) for m0, m1, m2 in rows)
            else:
                k, k2 = self._k[i]
                (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = (np.eye(3) + s * k + (1.0 - c) * k2).tolist()
                a0, a1, a2 = ((m0 * b00 + m1 * b10 + m2 * b20, m0 * b01 + m1 * b11 + m2 * b21,
                               m0 * b02 + m1 * b12 + m2 * b22) for m0, m1, m2 in rows)
            rs.append((a0, a1, a2))
            ps.append((px, py, pz))
        (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = self._ee_r_py
        tx, ty, tz = self._ee_p_py
        ps.append((a0[0] * tx + a0[1] * ty + a0[2] * tz + px, a1[0] * tx + a1[1] * ty + a1[2] * tz + py,
                   a2[0] * tx + a2[1] * ty + a2[2] * tz + pz))
        rs.append(tuple((m0 * e00 + m1 * e10 + m2 * e20, m0 * e01 + m1 * e11 + m2 * e21, m0 * e02 + m1 * e12 + m2 * e22)
                        for m0, m1, m2 in (a0, a1, a2)))
        return rs, ps

    def _chain(self, q: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """`_chain_py` as numpy arrays."""
        rs, ps = self._chain_py(q)
        return [np.array(r) for r in rs], [np.array(p) for p in ps]

    def _error_py(self, rs: list[tuple], ps: list[tuple], p_t: list, r_t: list) -> np.ndarray:
        """6-vector (position error, rotation vector) from the end effector to the target."""
        pe, re = ps[-1], rs[-1]
        r = [[ti[0] * ej[0] + ti[1] * ej[1] + ti[2] * ej[2] for ej in re] for ti in r_t]
        cos_a = max(-1.0, min(1.0, (r[0][0] + r[1][1] + r[2][2] - 1.0) * 0.5))
        v = (r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1])
        angle = math.acos(cos_a)
        sn = math.sin(angle)
        if sn > 1e-6:
            f = angle / (2.0 * sn)
        elif cos_a > 0:
            f = 0.5
        else:  # near π: the exact (numpy) formula
            w = rotation_error(np.array(r_t), np.array(re))
            return np.array([p_t[0] - pe[0], p_t[1] - pe[1], p_t[2] - pe[2], w[0], w[1], w[2]])
        return np.array([p_t[0] - pe[0], p_t[1] - pe[1], p_t[2] - pe[2], v[0] * f, v[1] * f, v[2] * f])

    def _jacobian_py(self, rs: list[tuple], ps: list[tuple]) -> np.ndarray:
        pe = ps[-1]
        cols = []
        for i in range(self.dof):
            r, p, ax = rs[i], ps[i], self._axes_py[i]
            z = (r[0][0] * ax[0] + r[0][1] * ax[1] + r[0][2] * ax[2],
                 r[1][0] * ax[0] + r[1][1] * ax[1] + r[1][2] * ax[2],
                 r[2][0] * ax[0] + r[2][1] * ax[1] + r[2][2] * ax[2])
            d = (pe[0] - p[0], pe[1] - p[1], pe[2] - p[2])
            cols.append((z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0],
                         z[0], z[1], z[2]))
        return np.array(cols).T

    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        """4×4 base-frame poses of each joint's child link (after its rotation), then the end effector."""
        rs, ps = self._chain(q)
        out = []
        for r, p in zip(rs, ps, strict=True):
            t = np.eye(4)
            t[:3, :3] = r
            t[:3, 3] = p
            out.append(t)
        return out

    def fk(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose (4×4, base frame) at joint positions q (rad)."""
        rs, ps = self._chain(q)
        t = np.eye(4)
        t[:3, :3] = rs[-1]
        t[:3, 3] = ps[-1]
        return t

    def _chain_batch(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised `_chain`: qs (N, dof) → rotations (N, dof + 1, 3, 3) and origins (N, dof + 1, 3)."""
        n = qs.shape[0]
        rs = np.empty((n, self.dof + 1, 3, 3))
        ps = np.empty((n, self.dof + 1, 3))
        r = np.broadcast_to(np.eye(3), (n, 3, 3))
        p = np.zeros((n, 3))
        for i in range(self.dof):
            p = r @ self._op[i] + p
            s, c = np.sin(qs[:, i])[:, None, None], np.cos(qs[:, i])[:, None, None]
            k, k2 = self._k[i]
            r = r @ (self._or[i] @ (np.eye(3) + s * k + (1.0 - c) * k2))
            rs[:, i] = r
            ps[:, i] = p
        ps[:, -1] = r @ self._ee[:3, 3] + p
        rs[:, -1] = r @ self._ee[:3, :3]
        return rs, ps

    def frames_batch(self, qs: np.ndarray) -> np.ndarray:
        """Vectorised `frames`: qs (N, dof) → (N, dof + 1, 4, 4)."""
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        rs, ps = self._chain_batch(qs)
        out = np.zeros((qs.shape[0], self.dof + 1, 4, 4))
        out[:, :, :3, :3] = rs
        out[:, :, :3, 3] = ps
        out[:, :, 3, 3] = 1.0
        return out

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian (6 × dof) of the end-effector origin in the base frame: rows vx vy vz wx wy wz."""
        return self._jacobian_py(*self._chain_py(q))

    # ------------------------------------------------------------------ inverse kinematics
    def ik(
        self,
        T_target: np.ndarray,
        q_current: np.ndarray,
        position_tolerance_m: float = 1e-4,
        orientation_tolerance_rad: float = 1e-3,
        max_iterations: int = 60,
        max_seeds: int | None = None,
    ) -> IKResult:
        """Joint positions reaching the 4×4 end-effector pose T_target, nearest q_current.

        The current configuration is tried first; when it converges its solution is taken (it is the
        nearest branch). Otherwise the deterministic seeds are tried and the converged solution
        nearest q_current (continuous joints unwrapped) wins.
        """
        T_target = np.asarray(T_target, dtype=float)
        q_current = np.asarray(q_current, dtype=float)
        if T_target.shape != (4, 4) or not np.all(np.isfinite(T_target)):
            return IKResult(False, None, math.inf, math.inf, "target pose is not a finite 4x4 matrix")
        if q_current.shape != (self.dof,) or not np.all(np.isfinite(q_current)):
            return IKResult(False, None, math.inf, math.inf, f"q_current must be {self.dof} finite values")
        shoulder = np.array(self._chain_py(q_current)[1][1])
        dist = float(np.linalg.norm(T_target[:3, 3] - shoulder))
        if dist > self._reach_bound:
            return IKResult(
                False, None, math.inf, math.inf,
                f"unreachable: target is {dist:.3f} m from the shoulder, beyond the arm's reach of "
                f"{self._reach_bound:.3f} m",
            )
        ptol, otol = position_tolerance_m, orientation_tolerance_rad
        # First the current posture, and the current posture turned about joint 1 to face the target
        # (its nearest relative when the target lies at another azimuth, e.g. from the observe pose to
        # the pile); the turned one goes first when the azimuths differ by more than ~10°.
        turned = self._seeds_towards(T_target[:3, 3], [(q_current, self._azimuth(q_current))])[0]
        firsts = [("the current configuration", q_current),
                  ("the current configuration turned towards the target", turned)]
        if abs(float(wrap_to_pi(turned[0] - q_current[0]))) > 0.2:
            firsts.reverse()
        if max_seeds is not None:
            firsts = firsts[: max(1, max_seeds)]
        best = (math.inf, math.inf)
        tried = 0
        for label, seed in firsts:
            tried += 1
            q, pe, oe = self._solve(T_target, seed, ptol, otol, max_iterations)
            if pe <= ptol and oe <= otol:
                return IKResult(True, self.unwrap_near(q, q_current), pe, oe, f"converged from {label}")
            if pe + oe < best[0] + best[1]:
                best = (pe, oe)
        # Round 1: a dozen typical postures turned towards the target; round 2 (rarely needed, e.g. near
        # the joint 2/3 limits or with the arm folded): three dozen unfiltered postures.
        for bank in self._seed_bank:
            seeds = np.array(self._seeds_towards(T_target[:3, 3], bank))
            if max_seeds is not None:
                seeds = seeds[: max(0, max_seeds - tried)]
            if not len(seeds):
                break
            tried += len(seeds)
            qs, pes, oes = self._solve_batch(T_target, seeds, ptol, otol, max_iterations)
            good = (pes <= ptol) & (oes <= otol)
            if good.any():
                cands = [self.unwrap_near(qq, q_current) for qq in qs[good]]
                k = int(np.argmin([float(np.sum((c - q_current) ** 2)) for c in cands]))
                pe, oe = float(pes[good][k]), float(oes[good][k])
                why = f"converged from a seed ({len(cands)} solutions, the nearest taken)"
                return IKResult(True, cands[k], pe, oe, why)
            k = int(np.argmin(pes + oes))
            if pes[k] + oes[k] < best[0] + best[1]:
                best = (float(pes[k]), float(oes[k]))
        return IKResult(
            False, None, best[0], best[1],
            f"unreachable: no seed of {tried} converged within the joint limits "
            f"(best error {best[0] * 1000:.1f} mm, {math.degrees(best[1]):.2f} deg)",
        )

    def _solve(self, T: np.ndarray, seed: np.ndarray, ptol: float, otol: float, iters: int):
        """One Levenberg–Marquardt run (Sugihara's damping: E + λ̄) with clamping of the limited joints."""
        q = np.clip(seed.astype(float), self.lower, self.upper)
        p_t, r_t = T[:3, 3], T[:3, :3]
        eye = np.eye(self.dof)
        lam_bar = 1e-5
        p_t, r_t = p_t.tolist(), r_t.tolist()
        rs, ps = self._chain_py(q)
        e = self._error_py(rs, ps, p_t, r_t)
        err = 0.5 * float(e @ e)
        stalls = 0
        for _ in range(iters):
            if math.hypot(e[0], e[1], e[2]) <= ptol and math.hypot(e[3], e[4], e[5]) <= otol:
                break
            j = self._jacobian_py(rs, ps)
            damping = (err + lam_bar) * eye
            dq = np.linalg.solve(j.T @ j + damping, j.T @ e)
            q_new = q + dq
            over = (q_new > self.upper) | (q_new < self.lower)
            if over.any():
                # Active set: joints that would leave their range stop at the limit, the others
                # re-solve for what is left of the error (plain clamping stalls near a limit).
                dq_lim = np.where(over, np.clip(q_new, self.lower, self.upper) - q, 0.0)
                jf = j * ~over
                dq = np.linalg.solve(jf.T @ jf + damping, jf.T @ (e - j @ dq_lim)) + dq_lim
            step = float(np.max(np.abs(dq)))
            if step > 0.6:  # keep steps local so a seed cannot jump to a far branch
                dq *= 0.6 / step
            q_new = np.clip(q + dq, self.lower, self.upper)
            rs_new, ps_new = self._chain_py(q_new)
            e_new = self._error_py(rs_new, ps_new, p_t, r_t)
            err_new = 0.5 * float(e_new @ e_new)
            if err_new < err:
                q, rs, ps, e, err = q_new, rs_new, ps_new, e_new, err_new
                lam_bar = max(lam_bar * 0.3, 1e-9)
                stalls = 0
            else:
                lam_bar *= 10.0
                stalls += 1
                if stalls > 6:
                    break
        return q, float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))

    def _solve_batch(self, T: np.ndarray, seeds: np.ndarray, ptol: float, otol: float, iters: int):
        """`_solve` for many seeds at once (numpy over the seed axis): the fallback when the current
        configuration does not converge, so trying a dozen seeds costs about as much as trying one."""
        q = np.clip(np.asarray(seeds, dtype=float), self.lower, self.upper)
        n = q.shape[0]
        p_t, r_t = T[:3, 3], T[:3, :3]
        lam_bar = np.full(n, 1e-5)
        stalls = np.zeros(n, dtype=int)
        active = np.ones(n, dtype=bool)

        def error(qq: np.ndarray):
            rs, ps = self._chain_batch(qq)
            e = np.empty((qq.shape[0], 6))
            e[:, :3] = p_t - ps[:, -1]
            e[:, 3:] = rotation_error_batch(r_t, rs[:, -1])
            return rs, ps, e

        rs, ps, e = error(q)
        err = 0.5 * np.einsum("ij,ij->i", e, e)
        eye = np.eye(self.dof)
        grace = None
        for _ in range(iters):
            pe, oe = np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)
            done = (pe <= ptol) & (oe <= otol)
            active &= ~done & (stalls <= 6)
            if done.any():  # give the others a few more steps to converge too, then stop
                grace = grace - 1 if grace is not None else 4
            if not active.any() or grace == 0:
                break
            z = np.einsum("njik,jk->nji", rs[:, : self.dof], self._axes_arr)  # (n, dof, 3)
            d = ps[:, -1][:, None, :] - ps[:, : self.dof]
            j = np.concatenate([np.cross(z, d), z], axis=2).transpose(0, 2, 1)  # (n, 6, dof)
            jt = j.transpose(0, 2, 1)
            damping = (err + lam_bar)[:, None, None] * eye
            dq = np.linalg.solve(jt @ j + damping, jt @ e[:, :, None])[:, :, 0]
            q_new = q + dq
            over = (q_new > self.upper) | (q_new < self.lower)
            if over.any():  # the active-set step of `_solve`, for every seed at once
                dq_lim = np.where(over, np.clip(q_new, self.lower, self.upper) - q, 0.0)
                jf = j * ~over[:, None, :]
                jft = jf.transpose(0, 2, 1)
                rest = e - (j @ dq_lim[:, :, None])[:, :, 0]
                dq = np.linalg.solve(jft @ jf + damping, jft @ rest[:, :, None])[:, :, 0] + dq_lim
            step = np.max(np.abs(dq), axis=1)
            dq *= np.minimum(1.0, 0.6 / np.maximum(step, 1e-12))[:, None]
            dq[~active] = 0.0
            q_new = np.clip(q + dq, self.lower, self.upper)
            rs_new, ps_new, e_new = error(q_new)
            err_new = 0.5 * np.einsum("ij,ij->i", e_new, e_new)
            better = (err_new < err) & active
            q[better], rs[better], ps[better], e[better], err[better] = (
                q_new[better], rs_new[better], ps_new[better], e_new[better], err_new[better])
            lam_bar = np.where(better, np.maximum(lam_bar * 0.3, 1e-9), lam_bar * 10.0)
            stalls = np.where(better, 0, stalls + 1)
        return q, np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)

    def unwrap_near(self, q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
        """Continuous joints shifted by multiples of 2π to lie within π of q_ref; limited joints unchanged."""
        q = np.array(q, dtype=float)
        c = self.continuous
        q[c] = q_ref[c] + wrap_to_pi(q[c] - q_ref[c])
        return q

    def within_limits(self, q: np.ndarray, tolerance: float = 1e-9) -> bool:
        return bool(np.all(q >= self.lower - tolerance) and np.all(q <= self.upper + tolerance))

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration within the limits; continuous joints drawn from [0, 2π)."""
        lo = np.where(self.continuous, 0.0, self.lower)
        hi = np.where(self.continuous, 2.0 * np.pi, self.upper)
        return rng.uniform(lo, hi)

    # ------------------------------------------------------------------ seeds and reach
    def _make_seed_bank(self) -> list[list[tuple[np.ndarray, float]]]:
        """Two rounds of deterministic seeds, each with the azimuth of its end effector: Home and 11 postures
        with the hand above the table and away from the base, then 36 postures drawn without filter."""
        rng = np.random.default_rng(20240611)
        first = [HOME_Q.copy()] if self.dof == 6 else []
        while len(first) < 12:
            q = self.random_configuration(rng)
            p = self.fk(q)[:3, 3]
            if p[2] > 0.05 and np.hypot(p[0], p[1]) > 0.15:
                first.append(q)
        second = [self.random_configuration(rng) for _ in range(36)]
        return [[(q, self._azimuth(q)) for q in bank] for bank in (first, second)]

    def _azimuth(self, q: np.ndarray) -> float:
        p = self._chain_py(q)[1][-1]
        return math.atan2(p[1], p[0])

    def _seeds_towards(self, target_xyz: np.ndarray, bank: list[tuple[np.ndarray, float]]) -> list[np.ndarray]:
        """The seeds of a bank turned about joint 1 so each seed's end effector points at the target's azimuth.

        Joint 1 rotates about the base's −z (its frame is flipped), so turning the arm by +δ about the
        base z needs q1 − δ; the sign is read from the chain rather than assumed.
        """
        az = math.atan2(target_xyz[1], target_xyz[0])
        sign = -1.0 if (self._origins[0][:3, :3] @ self._axes[0])[2] < 0 else 1.0
        seeds = []
        for q, az_seed in bank:
            s = q.copy()
            s[0] = q[0] + sign * float(wrap_to_pi(az - az_seed))
            seeds.append(s)
        return seeds

    def _compute_reach_bound(self) -> float:
        """An upper bound of |EE − shoulder| (sum of the link offsets beyond joint 2)."""
        total = sum(float(np.linalg.norm(o[:3, 3])) for o in self._origins[2:])
        return total + float(np.linalg.norm(self._ee[:3, 3])) + 5e-3  # + the 1.6 mm shoulder offset, twice
