"""Twin implementations of the robot protocols (robot.interfaces): the same calls the real Kinova
and RealSense drivers answer, over a `World`.

- The arm follows a trajectory with PyBullet position control at the physics rate: at every
  240 Hz step the motors get the trajectory's position and velocity at the current simulated time,
  with the joints' effort limits as the maximum force. Nothing is teleported.
- The gripper closes both prismatic fingers with a force limit; an object is held only by friction.
- The camera renders RGB-D into the same `RGBDFrame` a RealSense gives.
- Simulated time advances only when the clock is advanced (which steps the physics).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from robot.gripper_geometry import KG2
from robot.interfaces import Backend
from robot.kinematics import HOME_Q, OBSERVE_Q  # noqa: F401 - re-exported for the twin's users
from robot.types import JointState, RGBDFrame, Trajectory
from twin.camera import CameraModel, Lighting, render, to_frame
from twin.world import DT, World

ARM_JOINTS = [f"j2n6s200_joint_{k}" for k in range(1, 7)]
FINGER_JOINTS = ["j2n6s200_joint_finger_1", "j2n6s200_joint_finger_2"]
EE_LINK = "j2n6s200_end_effector"
FINGER_CLOSED_M = 0.0425
FINGER_SPEED_M_S = 0.05
STALL_SPEED_M_S = 1e-3  # a closing finger slower than this has met the object
FINGER_LATCH_SQUEEZE_M = 0.003  # a stalled finger's frozen command lies this far inside the object
# Opening is not force-limited: the fingers open with their motors' full effort (the URDF's finger
# effort limit). Opened with only a grasp's 20 N, a finger on a held can stayed shut: PyBullet resolves
# some cylinder-against-box contacts with the normal the wrong way round, the contact then pushes the
# finger inwards as hard as the motor pulls it out, and the can rode away in the "open" hand.
FINGER_OPEN_FORCE_N = 40.0


def _joint_map(world: World) -> dict[str, int]:
    kw = {"physicsClientId": world.client}
    return {pb.getJointInfo(world.arm, j, **kw)[1].decode(): j for j in range(pb.getNumJoints(world.arm, **kw))}


def _link_index(world: World, name: str) -> int:
    kw = {"physicsClientId": world.client}
    for j in range(pb.getNumJoints(world.arm, **kw)):
        if pb.getJointInfo(world.arm, j, **kw)[12].decode() == name:
            return j
    raise ValueError(f"link {name!r} not in the arm's URDF")


class SimClock:
    """Simulated seconds; `advance` steps the physics (and whatever is attached to each step)."""

    def __init__(self, world: World) -> None:
        self.world = world

    def on_step(self, hook) -> None:
        self.world.step_hooks.append(hook)

    def now(self) -> float:
        return self.world.time

    def advance(self, dt: float) -> None:
        self.world.step(max(1, int(round(dt / DT))))


class TwinArm:
    def __init__(self, world: World, clock: SimClock) -> None:
        self.world = world
        self.clock = clock
        jm = _joint_map(world)
        self.joints = [jm[n] for n in ARM_JOINTS]
        kw = {"physicsClientId": world.client}
        self.max_force = [pb.getJointInfo(world.arm, j, **kw)[10] for j in self.joints]
        self.ee_link = _link_index(world, EE_LINK)
        self._traj: Trajectory | None = None
        self._t0 = 0.0
        self._hold = self._measured()[0]
        clock.on_step(self._control)

    def reset(self, q: np.ndarray) -> None:
        """Place the arm at q (set-up only, before a run: the world's initial state)."""
        for j, v in zip(self.joints, q, strict=True):
            pb.resetJointState(self.world.arm, j, float(v), 0.0, physicsClientId=self.world.client)
        self._traj = None
        self._hold = np.asarray(q, dtype=float)

    def _measured(self) -> tuple[np.ndarray, np.ndarray]:
        states = pb.getJointStates(self.world.arm, self.joints, physicsClientId=self.world.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def joint_state(self) -> JointState:
        q, v = self._measured()
        return JointState(position=q, velocity=v, stamp=self.clock.now(), names=tuple(ARM_JOINTS))

    def execute(self, trajectory: Trajectory) -> None:
        self._traj = trajectory
        self._t0 = self.clock.now()

    def _target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        traj = self._traj
        assert traj is not None
        s = t - self._t0
        if s >= traj.duration:
            self._hold = traj.positions[-1].copy()
            self._traj = None
            return self._hold, np.zeros(traj.dof)
        k = int(np.searchsorted(traj.times, s, side="right")) - 1
        k = min(max(k, 0), len(traj.times) - 2)
        a = (s - traj.times[k]) / max(traj.times[k + 1] - traj.times[k], 1e-9)
        q = traj.positions[k] + a * (traj.positions[k + 1] - traj.positions[k])
        v = traj.velocities[k] + a * (traj.velocities[k + 1] - traj.velocities[k])
        return q, v

    def _control(self, t: float) -> None:
        q, v = self._target(t) if self._traj is not None else (self._hold, np.zeros(len(self.joints)))
        pb.setJointMotorControlArray(
            self.world.arm,
            self.joints,
            pb.POSITION_CONTROL,
            targetPositions=list(q),
            targetVelocities=list(v),
            forces=self.max_force,
            positionGains=[0.5] * len(self.joints),
            velocityGains=[1.0] * len(self.joints),
            physicsClientId=self.world.client,
        )

    def progress(self) -> float:
        if self._traj is None:
            return 1.0
        return float(min(1.0, (self.clock.now() - self._t0) / max(self._traj.duration, 1e-9)))

    def is_moving(self) -> bool:
        return self._traj is not None

    def stop(self) -> None:
        self._traj = None
        self._hold = self._measured()[0]

    def ee_pose(self) -> np.ndarray:
        """The end effector's measured pose (4×4) in the base frame."""
        s = pb.getLinkState(
            self.world.arm, self.ee_link, computeForwardKinematics=True, physicsClientId=self.world.client
        )
        t = np.eye(4)
        t[:3, :3] = np.asarray(pb.getMatrixFromQuaternion(s[5])).reshape(3, 3)
        t[:3, 3] = s[4]
        return t


class TwinGripper:
    """Two prismatic fingers closing with a force limit; 'holding' = stalled short of closed.

    The KG-2's fingers are driven through worm gears, which the object cannot back-drive: a finger
    that has stalled on the object stays where it stalled. The twin models that with a latch: once a
    finger stops short of its command, its command freezes a few millimetres inside the object, so it
    keeps squeezing with its force limit but no longer follows the object outwards. Without the latch
    both fingers push with the same saturated force and the held object floats sideways between them
    under the arm's accelerations until one finger reaches its open stop and the object slips out.
    """

    pre_shape_exact = True  # prismatic fingers driven to exactly the commanded gap

    def __init__(self, world: World, clock: SimClock, friction: float = 1.2) -> None:
        self.world = world
        jm = _joint_map(world)
        self.joints = [jm[n] for n in FINGER_JOINTS]
        self._target = 0.0
        self._closing = False
        self._command = np.zeros(2)  # per finger: where its motor is told to be now
        self._force = FINGER_OPEN_FORCE_N
        self._latched: list[float | None] = [None, None]  # per finger: the frozen command
        for j in self.joints:
            pb.changeDynamics(
                world.arm, j, lateralFriction=friction, spinningFriction=0.01, physicsClientId=world.client
            )
        clock.on_step(self._control)

    def _control(self, _t: float) -> None:
        # The hand's speed limit: the commanded position walks towards the target at FINGER_SPEED_M_S
        # (PyBullet's maxJointVelocity would limit every joint of the arm, not just the fingers).
        step = FINGER_SPEED_M_S * DT
        self._command = np.clip(self._target, self._command - step, self._command + step)
        commands = [float(c) for c in self._command]
        if self._closing:
            q, dq = self.finger_positions(), self.finger_velocities()
            for k in range(2):
                stalled = abs(dq[k]) < STALL_SPEED_M_S and self._command[k] - q[k] > FINGER_LATCH_SQUEEZE_M
                if self._latched[k] is None and stalled:
                    self._latched[k] = float(q[k]) + FINGER_LATCH_SQUEEZE_M
                if self._latched[k] is not None:
                    commands[k] = self._latched[k]
        pb.setJointMotorControlArray(
            self.world.arm,
            self.joints,
            pb.POSITION_CONTROL,
            targetPositions=commands,
            forces=[self._force] * 2,
            positionGains=[0.3] * 2,
            targetVelocities=[0.0] * 2,
            physicsClientId=self.world.client,
        )

    def open(self, width_m: float | None = None) -> None:
        """Open fully, or to a gap of width_m between the pads (the pre-shape before an approach)."""
        gap = KG2.max_opening_m if width_m is None else float(np.clip(width_m, 0.0, KG2.max_opening_m))
        self._start((KG2.max_opening_m - gap) / 2, FINGER_OPEN_FORCE_N, closing=False)

    def close(self, force_limit_n: float) -> None:
        self._start(FINGER_CLOSED_M, float(force_limit_n), closing=True)

    def _start(self, target: float, force: float, closing: bool) -> None:
        # Each finger's ramp starts where that finger is. Started from the last command instead (the
        # closing ramp runs on to fully closed behind a finger stalled on the object), an opening hand
        # first squeezed the object with the opening force and only began to open half a second later,
        # by when Release had already seen still fingers and the arm was retreating.
        self._command = np.clip(self.finger_positions(), 0.0, FINGER_CLOSED_M)
        self._target, self._force, self._closing = target, force, closing
        self._latched = [None, None]

    def finger_positions(self) -> np.ndarray:
        states = pb.getJointStates(self.world.arm, self.joints, physicsClientId=self.world.client)
        return np.array([s[0] for s in states])

    def finger_velocities(self) -> np.ndarray:
        states = pb.getJointStates(self.world.arm, self.joints, physicsClientId=self.world.client)
        return np.array([s[1] for s in states])

    def is_moving(self) -> bool:
        """A finger moves, or is still on its way: its ramp has not reached the target and it has not
        latched on an object (a finger can stand still for a moment after a command, before its motor
        overcomes the contact it was pressed into)."""
        if np.any(np.abs(self.finger_velocities()) > 1e-3):
            return True
        return any(self._latched[k] is None and abs(self._command[k] - self._target) > 1e-6 for k in range(2))

    @property
    def commanded_shut(self) -> bool:
        return self._closing

    def is_holding(self) -> bool:
        """Closed on something: commanded shut, yet the fingers stopped at least 4 mm short of closed."""
        return bool(self._closing and float(np.sum(self.finger_positions())) < 2 * FINGER_CLOSED_M - 0.004)


class TwinCamera:
    def __init__(self, world: World, clock: SimClock, camera: CameraModel, lighting: Lighting, seed: int = 0) -> None:
        self.world, self.clock, self.model, self.lighting = world, clock, camera, lighting
        self._rng = np.random.default_rng(seed)
        self.last_segmentation: np.ndarray | None = None

    def capture(self) -> RGBDFrame:
        r = render(self.world.client, self.model, self.lighting, self._rng)
        self.last_segmentation = r.segmentation
        return to_frame(r, self.model, self.clock.now())


class TwinBackend(Backend):
    """The twin as a Backend; also exposes the world for ground truth (oracle nodes, scoring)."""

    def __init__(self, world: World, camera: CameraModel, lighting: Lighting, seed: int = 0) -> None:
        clock = SimClock(world)
        arm = TwinArm(world, clock)
        gripper = TwinGripper(world, clock)
        super().__init__(
            name="twin", arm=arm, gripper=gripper, camera=TwinCamera(world, clock, camera, lighting, seed), clock=clock
        )
        self.world = world

    def close(self) -> None:
        self.world.close()
