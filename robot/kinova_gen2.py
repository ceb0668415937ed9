"""The real Kinova Gen2 (JACO2 j2n6s200) arm and 2-finger hand over the JACO SDK (`robot.kinova_sdk`).

Start-up (`start_up`): InitAPI → RefresDevicesList → GetDevices → SetActiveDevice → StopControlAPI /
StartControlAPI (the arm may ignore the API after a cold boot until control is restarted) →
SetAngularControl → InitFingers. Homing (`KinovaGen2Arm.home`): StopControlAPI, a pause, StartControlAPI,
MoveHome, then wait for QuickStatus.RetractType = READY_STANDBY.

Motion (`KinovaGen2Arm.execute`): a validated, sampled trajectory is streamed from a dedicated thread as
ANGULAR_VELOCITY points at the control rate (100 Hz; the controller runs a 10 ms loop and stops when the
stream stops). Each point is the planned velocity plus a position-feedback term, K·(q_planned − q_measured),
clipped to the joint speed limits. A watchdog thread stops the arm when no point went out for
`watchdog_timeout_s`; any exception in the stream (SDK error, tracking error, a failing callback) stops it
too. Stopping = a zero-velocity point, then EraseAllTrajectories.

Units: radians inside, degrees at the SDK. Joint angles are reported without offsets and without wrapping
(q = DSP degrees · π/180, continuous joints may exceed 2π). GetAngularVelocity reports half the true speed,
and some firmware encodes negative speeds as 180…360: `decode_reported_velocity` undoes both.

Fingers: finger units 0 (open) … 6800 (closed), 6800 ↔ 80° of finger joint.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robot.gripper_geometry import KG2
from robot.kinova_sdk import (
    EthernetCommConfig,
    HandMode,
    KinovaDevice,
    KinovaError,
    KinovaNoDeviceError,
    KinovaSDK,
    KinovaTimeoutError,
    PositionType,
    RetractType,
    actuator_values,
    finger_values,
    ip_to_sdk,
    point_with_angles,
)
from robot.types import JointState, Trajectory

DOF = 6
JOINT_NAMES = tuple(f"j2n6s200_joint_{i}" for i in range(1, DOF + 1))
MAX_JOINT_SPEED_RAD_S = np.deg2rad([36.0, 36.0, 36.0, 48.0, 48.0, 48.0])
HOME_RAD = np.array([4.8047, 2.9248, 1.002, 4.2032, 1.4458, 1.3233])
FINGER_COUNT = 2
FINGER_CLOSED_UNITS = 6800.0
FINGER_UNITS_TO_RAD = np.deg2rad(80.0) / FINGER_CLOSED_UNITS


def deg_to_rad(deg) -> np.ndarray:
    return np.deg2rad(np.asarray(deg, dtype=np.float64))


def rad_to_deg(rad) -> np.ndarray:
    return np.rad2deg(np.asarray(rad, dtype=np.float64))


def decode_reported_velocity(reported_deg_s) -> np.ndarray:
    """GetAngularVelocity's values → true deg/s: undo the 180…360 encoding of negative speeds, then ×2.

    The reported value is half the true speed, so it never legitimately exceeds 180 (true speeds are ≤ 48°/s).
    """
    raw = np.asarray(reported_deg_s, dtype=np.float64)
    return 2.0 * np.where(raw > 180.0, raw - 360.0, raw)


class KinovaStreamStalledError(KinovaError):
    """The trajectory stream sent no point for longer than the watchdog allows; the arm was stopped."""


class KinovaTrackingError(KinovaError):
    """The arm fell too far behind the planned trajectory (blocked, collision, wrong mode); it was stopped."""


class KinovaBusyError(KinovaError):
    """A command that needs the arm idle arrived while a trajectory or finger motion was running."""


# ----------------------------------------------------------------------------------------------------------
# Start-up


@dataclass(frozen=True)
class EthernetSettings:
    """InitEthernetAPI's parameters (kinova-ros defaults)."""

    local_ip: str = "192.168.100.100"
    subnet_mask: str = "255.255.255.0"
    robot_ip: str = "192.168.100.11"
    local_cmd_port: int = 25015
    local_broadcast_port: int = 25025
    robot_port: int = 55000
    rx_timeout_ms: int = 1000

    def to_sdk(self) -> EthernetCommConfig:
        return EthernetCommConfig(
            localIpAddress=ip_to_sdk(self.local_ip),
            subnetMask=ip_to_sdk(self.subnet_mask),
            robotIpAddress=ip_to_sdk(self.robot_ip),
            localCmdport=self.local_cmd_port,
            localBcastPort=self.local_broadcast_port,
            robotPort=self.robot_port,
            rxTimeOutInMs=self.rx_timeout_ms,
        )


def list_arms(sdk: KinovaSDK, ethernet: EthernetSettings | None = None) -> list[KinovaDevice]:
    """Open the API, list the arms, close the API. No arm → an empty list (the SDK's 1015 is not an error here)."""
    try:
        sdk.init_api(ethernet.to_sdk() if ethernet is not None else None)
        sdk.refresh_devices_list()
        return sdk.get_devices()
    except KinovaNoDeviceError:
        return []
    finally:
        _close_quietly(sdk)


def start_up(
    sdk: KinovaSDK,
    serial: str | None = None,
    ethernet: EthernetSettings | None = None,
    init_fingers: bool = True,
) -> KinovaDevice:
    """Bring the arm under API control; returns the device used (the one with `serial`, else the first).

    On failure the API is closed again (CloseAPI also after a failed InitAPI: it may have half-opened).
    """
    try:
        sdk.init_api(ethernet.to_sdk() if ethernet is not None else None)
        sdk.refresh_devices_list()
        devices = sdk.get_devices()
        if not devices:
            raise KinovaNoDeviceError("GetDevices: no Kinova arm found (0 devices listed)", 1015, "GetDevices")
        chosen = devices[0]
        if serial:
            matches = [d for d in devices if d.serial == serial]
            if not matches:
                found = ", ".join(d.serial for d in devices)
                raise KinovaNoDeviceError(f"no Kinova arm with serial {serial!r} found (connected: {found})")
            chosen = matches[0]
        sdk.set_active_device(chosen)
        sdk.stop_control()
        sdk.start_control()
        sdk.set_angular_control()
        if init_fingers:
            sdk.init_fingers()
        return chosen
    except BaseException:
        _close_quietly(sdk)
        raise


def _close_quietly(sdk: KinovaSDK) -> None:
    try:
        sdk.close_api()
    except KinovaError:
        pass  # already failing; the first error is the one to report


def shut_down(sdk: KinovaSDK) -> None:
    """Give control back (StopControlAPI) and close the API."""
    try:
        sdk.stop_control()
    finally:
        sdk.close_api()


# ----------------------------------------------------------------------------------------------------------
# The arm


@dataclass(frozen=True)
class StreamSettings:
    """How a trajectory is streamed. Defaults suit the j2n6s200 at 100 Hz."""

    rate_hz: float = 100.0
    feedback_gain: float = 3.0  # 1/s: the position error is corrected with a ~0.33 s time constant
    watchdog_timeout_s: float = 0.1  # 10 missed cycles
    settle_s: float = 0.5  # feedback-only time after the last sample to reach the final position
    settle_tolerance_rad: float = float(np.deg2rad(0.2))
    max_tracking_error_rad: float = float(np.deg2rad(10.0))
    start_tolerance_rad: float = float(np.deg2rad(2.0))  # trajectory start vs current position

    def __post_init__(self) -> None:
        if not 100.0 <= self.rate_hz <= 1000.0:
            raise ValueError(f"rate_hz must lie in [100, 1000] (the controller needs ≥ 100 Hz), got {self.rate_hz}")
        for name in ("feedback_gain", "watchdog_timeout_s", "settle_s", "settle_tolerance_rad",
                     "max_tracking_error_rad", "start_tolerance_rad"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class StreamCycle:
    """One streaming cycle, as handed to `on_cycle`: time into the trajectory (s), planned and measured
    positions (rad) and the velocity about to be sent (rad/s)."""

    t: float
    reference: np.ndarray
    measured: np.ndarray
    command: np.ndarray


class _Job:
    """One trajectory being streamed: its threads' shared state."""

    def __init__(self, trajectory: Trajectory, start: float) -> None:
        self.times = np.asarray(trajectory.times, dtype=np.float64) - float(trajectory.times[0])
        self.positions = np.asarray(trajectory.positions, dtype=np.float64)
        self.velocities = np.asarray(trajectory.velocities, dtype=np.float64)
        self.duration = float(self.times[-1])
        self.start = start
        self.beat = start  # time of the last point sent (the watchdog's heartbeat)
        self.progress = 0.0
        self.points_sent = 0
        self.fault: BaseException | None = None
        self.abort = threading.Event()
        self.done = threading.Event()
        self.halt_lock = threading.Lock()
        self.halted = False
        self.threads: list[threading.Thread] = []

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Planned position and velocity at t (linear interpolation between samples, held after the end)."""
        if t >= self.duration or len(self.times) == 1:
            return self.positions[-1], np.zeros(self.positions.shape[1])
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        i = min(max(i, 0), len(self.times) - 2)
        dt = self.times[i + 1] - self.times[i]
        a = 0.0 if dt <= 0 else (t - self.times[i]) / dt
        q = self.positions[i] + a * (self.positions[i + 1] - self.positions[i])
        v = self.velocities[i] + a * (self.velocities[i + 1] - self.velocities[i])
        return q, v


class KinovaGen2Arm:
    """`robot.interfaces.Arm` for the Kinova Gen2 over the SDK. The SDK must already be `start_up`'d."""

    def __init__(
        self,
        sdk: KinovaSDK,
        settings: StreamSettings | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
        on_cycle: Callable[[StreamCycle], None] | None = None,
    ) -> None:
        self.sdk = sdk
        self.settings = settings or StreamSettings()
        self.clock = clock
        self.on_cycle = on_cycle
        self._job: _Job | None = None

    # -- state ----------------------------------------------------------------------------------------
    def measured_positions(self) -> np.ndarray:
        """Joint angles (rad) straight from GetAngularPosition."""
        return deg_to_rad(actuator_values(self.sdk.angular_position().Actuators, DOF))

    def joint_state(self) -> JointState:
        position = self.sdk.angular_position()
        velocity = self.sdk.angular_velocity()
        q = deg_to_rad(actuator_values(position.Actuators, DOF))
        v = deg_to_rad(decode_reported_velocity(actuator_values(velocity.Actuators, DOF)))
        return JointState(position=q, velocity=v, stamp=self.clock(), names=JOINT_NAMES)

    def progress(self) -> float:
        """Fraction of the current trajectory done. 1.0 when idle after a finished trajectory (or none);
        after `stop()` or a fault it keeps the fraction reached, so an interrupted motion reads < 1."""
        job = self._job
        return 1.0 if job is None else job.progress

    def is_moving(self) -> bool:
        job = self._job
        return job is not None and not job.done.is_set()

    @property
    def fault(self) -> BaseException | None:
        """Why the last trajectory was stopped by the driver (None if it finished or a caller stopped it)."""
        return None if self._job is None else self._job.fault

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the current trajectory ends; False on timeout."""
        job = self._job
        return True if job is None else job.done.wait(timeout)

    # -- motion ---------------------------------------------------------------------------------------
    def execute(self, trajectory: Trajectory) -> None:
        """Start streaming a trajectory that passed `robot.validation`; returns at once."""
        if self.is_moving():
            raise KinovaBusyError("execute: a trajectory is still running; stop() it or wait for it first")
        self._check_trajectory(trajectory)
        q_now = self.measured_positions()
        gap = np.abs(np.asarray(trajectory.positions[0], dtype=np.float64) - q_now)
        if gap.max() > self.settings.start_tolerance_rad:
            j = int(gap.argmax())
            raise ValueError(
                f"trajectory starts {np.rad2deg(gap[j]):.2f}° from the current position of joint {j + 1} "
                f"(allowed {np.rad2deg(self.settings.start_tolerance_rad):.2f}°)"
            )
        job = _Job(trajectory, self.clock())
        job.threads = [
            threading.Thread(target=self._stream, args=(job,), name="kinova-stream", daemon=True),
            threading.Thread(target=self._watch, args=(job,), name="kinova-watchdog", daemon=True),
        ]
        self._job = job
        for thread in job.threads:
            thread.start()

    def stop(self) -> None:
        """Halt now: end the stream, send zero velocity, erase the controller's FIFO (also when idle)."""
        job = self._job
        if job is not None and not job.done.is_set():
            errors = self._halt(job)
            self._join(job)
        else:
            errors = self._halt_commands()
        if errors:
            raise errors[0]

    def close(self) -> None:
        """Stop any motion and end the driver's threads."""
        job = self._job
        if job is not None and not job.done.is_set():
            self.stop()

    def send_joint_velocity(self, velocity_rad_s) -> None:
        """One ANGULAR_VELOCITY point (rad/s, clipped to the joint speed limits): moves the arm for one cycle."""
        v = np.clip(np.asarray(velocity_rad_s, dtype=np.float64), -MAX_JOINT_SPEED_RAD_S, MAX_JOINT_SPEED_RAD_S)
        self.sdk.send_advance_trajectory(point_with_angles(PositionType.ANGULAR_VELOCITY, rad_to_deg(v)))

    def home(self, timeout_s: float = 60.0, pause_s: float = 1.0, poll_s: float = 0.05) -> None:
        """Drive to Kinova's Home pose and block until the arm reports READY_STANDBY."""
        if self.is_moving():
            raise KinovaBusyError("home: a trajectory is running; stop() it first")
        self.sdk.stop_control()
        time.sleep(pause_s)
        self.sdk.start_control()
        self.sdk.set_angular_control()
        self.sdk.move_home()
        deadline = time.monotonic() + timeout_s
        while True:
            if self.sdk.quick_status().RetractType == RetractType.READY_STANDBY:
                return
            if time.monotonic() > deadline:
                self._halt_commands()
                raise KinovaTimeoutError(f"MoveHome: the arm did not reach Home within {timeout_s:g} s")
            time.sleep(poll_s)

    # -- internals ------------------------------------------------------------------------------------
    @staticmethod
    def _check_trajectory(trajectory: Trajectory) -> None:
        times = np.asarray(trajectory.times, dtype=np.float64)
        q = np.asarray(trajectory.positions, dtype=np.float64)
        v = np.asarray(trajectory.velocities, dtype=np.float64)
        if times.ndim != 1 or len(times) == 0:
            raise ValueError("trajectory.times must be a non-empty 1-D array")
        for name, a in (("positions", q), ("velocities", v)):
            if a.shape != (len(times), DOF):
                raise ValueError(f"trajectory.{name} must have shape ({len(times)}, {DOF}), got {a.shape}")
        if not (np.isfinite(times).all() and np.isfinite(q).all() and np.isfinite(v).all()):
            raise ValueError("trajectory contains non-finite values")
        if len(times) > 1 and not (np.diff(times) > 0).all():
            raise ValueError("trajectory.times must be strictly increasing")

    def _stream(self, job: _Job) -> None:
        try:
            if self._stream_points(job):
                with self.sdk.lock:
                    if not job.abort.is_set():  # end on an explicit zero rather than an empty FIFO
                        self.sdk.send_advance_trajectory(point_with_angles(PositionType.ANGULAR_VELOCITY, [0.0] * DOF))
                job.progress = 1.0
        except BaseException as e:  # noqa: BLE001 - any failure must stop the arm
            job.fault = e
            self._halt(job)
        finally:
            with job.halt_lock:
                job.done.set()

    def _stream_points(self, job: _Job) -> bool:
        """The 100 Hz loop. True when the trajectory ran to its end and settled, False when aborted."""
        s = self.settings
        period = 1.0 / s.rate_hz
        next_tick = job.start
        while not job.abort.is_set():
            t = self.clock() - job.start
            reference, feedforward = job.sample(t)
            measured = self.measured_positions()
            error = reference - measured
            worst = float(np.abs(error).max())
            if worst > s.max_tracking_error_rad:
                j = int(np.abs(error).argmax())
                raise KinovaTrackingError(
                    f"joint {j + 1} is {np.rad2deg(error[j]):.1f}° off the planned trajectory at t={t:.2f} s "
                    f"(allowed {np.rad2deg(s.max_tracking_error_rad):.1f}°)"
                )
            if t >= job.duration and (worst <= s.settle_tolerance_rad or t >= job.duration + s.settle_s):
                return True
            command = np.clip(feedforward + s.feedback_gain * error, -MAX_JOINT_SPEED_RAD_S, MAX_JOINT_SPEED_RAD_S)
            if self.on_cycle is not None:
                self.on_cycle(StreamCycle(t, reference, measured, command))
            point = point_with_angles(PositionType.ANGULAR_VELOCITY, rad_to_deg(command))
            with self.sdk.lock:
                if job.abort.is_set():  # checked under the lock: nothing goes out after a halt
                    return False
                self.sdk.send_advance_trajectory(point)
            job.points_sent += 1
            job.beat = self.clock()
            job.progress = 1.0 if job.duration == 0 else min(1.0, t / job.duration)
            next_tick += period
            delay = next_tick - self.clock()
            if delay > 0:
                time.sleep(delay)
            elif delay < -period:
                next_tick = self.clock()  # fell behind: resume the rhythm, do not burst to catch up
        return False

    def _watch(self, job: _Job) -> None:
        timeout = self.settings.watchdog_timeout_s
        interval = min(timeout / 4.0, 1.0 / self.settings.rate_hz)
        while not job.done.wait(interval):
            silent = self.clock() - job.beat
            if silent > timeout and not job.abort.is_set():
                job.fault = KinovaStreamStalledError(
                    f"trajectory stream stalled: no point sent for {silent:.3f} s (watchdog {timeout:.3f} s); "
                    "arm stopped"
                )
                self._halt(job)
                return

    def _halt(self, job: _Job) -> list[KinovaError]:
        """Stop the arm once per job, whoever asks first (stream, watchdog or `stop`).

        `abort` is set under `halt_lock` and the stream marks itself done under it too, so `is_moving()`
        turns False only after the stop commands went out.
        """
        with job.halt_lock:
            job.abort.set()
            if job.halted:
                return []
            job.halted = True
            return self._halt_commands()

    def _halt_commands(self) -> list[KinovaError]:
        """Zero velocity, then EraseAllTrajectories; both attempted even if one fails."""
        errors: list[KinovaError] = []
        zero = point_with_angles(PositionType.ANGULAR_VELOCITY, [0.0] * DOF)
        for action in (lambda: self.sdk.send_advance_trajectory(zero), self.sdk.erase_all_trajectories):
            try:
                action()
            except KinovaError as e:
                errors.append(e)
        return errors

    def _join(self, job: _Job) -> None:
        me = threading.current_thread()
        for thread in job.threads:
            if thread is not me and thread.is_alive():
                thread.join(timeout=2.0)


# ----------------------------------------------------------------------------------------------------------
# The gripper


@dataclass(frozen=True)
class GripperSettings:
    """Finger motion monitoring. Stall = every finger moved less than `stall_units` over `stall_window_s`."""

    poll_s: float = 0.02
    stall_window_s: float = 0.2
    stall_units: float = 10.0
    reached_units: float = 30.0
    holding_margin_units: float = 200.0  # stalled this far short of closed = something between the fingers
    squeeze_units_per_newton: float = 20.0  # position lead kept past the contact point, per newton of limit
    # A held object keeps the fingers short of the squeeze target by the lead; fingers that have closed
    # more than this fraction of the lead past where they stalled have lost what they held.
    slip_fraction: float = 0.5
    timeout_s: float = 5.0


class KinovaGen2Gripper:
    """`robot.interfaces.Gripper` for the KG-2 hand via finger position commands (units 0 … 6800).

    Force limit: the Gen2 SDK has no finger force or current setting for position commands (the
    Limitation force parameters do not apply to the fingers). The limit is honoured the only way the API
    allows: the fingers close towards fully closed until they stall on the object, then the target is
    re-set to the stall position plus `force_limit_n · squeeze_units_per_newton` units, which bounds the
    position error the finger controller pushes against and so the steady squeeze. During the stall
    detection window (≈ 0.2 s) the force is bounded only by the hand firmware's own current limit.
    `squeeze_units_per_newton` is an uncalibrated default: calibrate it on the real hand.
    """

    pre_shape_exact = False  # open(width_m) maps the gap onto finger units uncalibrated (see open)

    def __init__(
        self,
        sdk: KinovaSDK,
        settings: GripperSettings | None = None,
        *,
        arm_busy: Callable[[], bool] = lambda: False,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.sdk = sdk
        self.settings = settings or GripperSettings()
        self.arm_busy = arm_busy
        self.clock = clock
        self._holding = False
        self._closing = False
        self._stalled_at = 0.0  # where the last close stalled (mean finger units), and the lead it squeezes with
        self._squeeze_units = 0.0
        self._monitor: threading.Thread | None = None
        self._cancel = threading.Event()
        self.fault: BaseException | None = None

    def finger_units(self) -> np.ndarray:
        return np.asarray(finger_values(self.sdk.angular_position().Fingers, FINGER_COUNT))

    def finger_positions(self) -> np.ndarray:
        """Finger joint positions (rad), 0 = open."""
        return self.finger_units() * FINGER_UNITS_TO_RAD

    def open(self, width_m: float | None = None) -> None:
        """Open fully, or to a pad gap of width_m. The gap is mapped linearly onto finger units (85 mm at
        0, closed at 6800): an uncalibrated approximation of the KG-2's curved finger path; the twin and the
        grasp planner only rely on the fingers ending no closer than that gap."""
        if width_m is None:
            self._start(0.0, closing=False, squeeze_units=0.0)
            return
        if not np.isfinite(width_m) or width_m < 0:
            raise ValueError(f"width_m must be a finite number ≥ 0, got {width_m}")
        gap = min(float(width_m), KG2.max_opening_m)
        self._start(FINGER_CLOSED_UNITS * (1.0 - gap / KG2.max_opening_m), closing=False, squeeze_units=0.0)

    def close(self, force_limit_n: float) -> None:
        if not np.isfinite(force_limit_n) or force_limit_n < 0:
            raise ValueError(f"force_limit_n must be a finite number ≥ 0, got {force_limit_n}")
        squeeze = force_limit_n * self.settings.squeeze_units_per_newton
        self._start(FINGER_CLOSED_UNITS, closing=True, squeeze_units=squeeze)

    def is_moving(self) -> bool:
        return self._monitor is not None and self._monitor.is_alive()

    def is_holding(self) -> bool:
        """True when the last close stalled short of closed and the fingers are still short of closed and,
        with a squeeze lead of at least twice `reached_units`, have not run on past the stall by
        `slip_fraction` of that lead: the hand's position loop drives fingers whose object slipped out on to
        the squeeze target (lighter squeezes are too close to the target to tell)."""
        if self.is_moving() or not (self._closing and self._holding):
            return False
        s = self.settings
        units = float(self.finger_units().mean())
        if units >= FINGER_CLOSED_UNITS - s.holding_margin_units:
            return False
        if self._squeeze_units >= 2 * s.reached_units:
            return units < self._stalled_at + s.slip_fraction * self._squeeze_units
        return True

    def wait(self, timeout: float | None = None) -> bool:
        monitor = self._monitor
        if monitor is not None:
            monitor.join(timeout)
        return not self.is_moving()

    def cancel(self) -> None:
        """Stop monitoring the current finger motion (the last target stays commanded)."""
        self._cancel.set()
        if self._monitor is not None and self._monitor is not threading.current_thread():
            self._monitor.join(timeout=2.0)

    # -- internals ------------------------------------------------------------------------------------
    def _command(self, target_units: float) -> None:
        """An ANGULAR_POSITION point at the current joint angles (the arm holds) with a finger target."""
        angles = actuator_values(self.sdk.angular_position().Actuators, DOF)
        target = min(max(float(target_units), 0.0), FINGER_CLOSED_UNITS)
        fingers = [target] * FINGER_COUNT + [0.0] * (3 - FINGER_COUNT)
        point = point_with_angles(PositionType.ANGULAR_POSITION, angles, fingers, HandMode.POSITION_MODE)
        self.sdk.send_basic_trajectory(point)

    def _start(self, target_units: float, closing: bool, squeeze_units: float) -> None:
        if self.arm_busy():
            raise KinovaBusyError("gripper: the arm is streaming a trajectory; finger commands wait until it ends")
        self.cancel()
        self._cancel = threading.Event()
        self._holding = False
        self._closing = closing
        self.fault = None
        self._command(target_units)
        self._monitor = threading.Thread(
            target=self._watch, args=(target_units, squeeze_units, self._cancel), name="kinova-fingers", daemon=True
        )
        self._monitor.start()

    def _watch(self, target: float, squeeze_units: float, cancel: threading.Event) -> None:
        s = self.settings
        history: list[tuple[float, np.ndarray]] = []
        start = self.clock()
        try:
            while not cancel.wait(s.poll_s):
                now, units = self.clock(), self.finger_units()
                history.append((now, units))
                if np.abs(units - target).max() <= s.reached_units:
                    return
                window = [u for (t, u) in history if t >= now - s.stall_window_s]
                if now - start >= s.stall_window_s and len(window) >= 2:
                    moved = np.abs(window[-1] - window[0]).max()
                    if moved < s.stall_units:
                        stalled_at = float(units.mean())
                        if self._closing and stalled_at < FINGER_CLOSED_UNITS - s.holding_margin_units:
                            self._holding = True
                            self._stalled_at, self._squeeze_units = stalled_at, squeeze_units
                            self._command(stalled_at + squeeze_units)
                        return
                if now - start > s.timeout_s:
                    raise KinovaTimeoutError(f"fingers did not reach {target:.0f} units within {s.timeout_s:g} s")
        except BaseException as e:  # noqa: BLE001 - reported through `fault`, the monitor just ends
            self.fault = e
