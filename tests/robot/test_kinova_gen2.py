"""The Kinova Gen2 driver against the stand-in JACO SDK (tests/robot/kinova_standin/standin.c, built with gcc)."""

from __future__ import annotations

import ctypes
import subprocess
import sys
import time

import numpy as np
import pytest

from robot.kinova_gen2 import (
    FINGER_CLOSED_UNITS,
    FINGER_UNITS_TO_RAD,
    HOME_RAD,
    JOINT_NAMES,
    EthernetSettings,
    KinovaBusyError,
    KinovaGen2Arm,
    KinovaGen2Gripper,
    KinovaStreamStalledError,
    KinovaTrackingError,
    StreamSettings,
    decode_reported_velocity,
    list_arms,
    start_up,
)
from robot.kinova_sdk import (
    STRUCT_SIZES,
    AngularPosition,
    CartesianPosition,
    HandMode,
    KinovaCommandRejectedError,
    KinovaCommLayerError,
    KinovaConnectionError,
    KinovaDevice,
    KinovaError,
    KinovaFileError,
    KinovaInvalidParameterError,
    KinovaLibraryLoadError,
    KinovaLibraryNotFoundError,
    KinovaNoDeviceError,
    KinovaNotInitializedError,
    KinovaTimeoutError,
    KinovaUnknownError,
    Limitation,
    PositionType,
    QuickStatus,
    SensorsInfo,
    TrajectoryFIFO,
    TrajectoryPoint,
    UserPosition,
    error_for_code,
    ip_to_sdk,
    load_sdk,
    point_with_angles,
)
from robot.types import Trajectory
from tests.robot.kinova_standin.standin import Standin, build_standin, shared_standin

# Test streams use a looser watchdog than the 0.1 s default: this machine's cores are shared.
RELAXED = StreamSettings(watchdog_timeout_s=0.3)


@pytest.fixture(scope="module")
def standin_dir(tmp_path_factory):
    return shared_standin(tmp_path_factory, "usb")


@pytest.fixture
def standin(standin_dir):
    s = Standin(standin_dir, "usb")
    s.reset()
    s.set_finger_speed(20000.0)
    yield s
    s.reset()


@pytest.fixture
def sdk(standin, standin_dir):
    return load_sdk("usb", standin_dir)


@pytest.fixture
def arm(sdk):
    start_up(sdk)
    a = KinovaGen2Arm(sdk, RELAXED)
    yield a
    a.close()


def _ramp(q0: np.ndarray, delta_deg, duration: float, rate: float = 100.0) -> Trajectory:
    """A smooth (cosine) joint move from q0 by delta_deg over duration, sampled at rate."""
    t = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    s = 0.5 * (1 - np.cos(np.pi * t / duration))
    ds = 0.5 * np.pi / duration * np.sin(np.pi * t / duration)
    dds = 0.5 * (np.pi / duration) ** 2 * np.cos(np.pi * t / duration)
    delta = np.deg2rad(np.asarray(delta_deg, dtype=float))
    return Trajectory(t, q0 + s[:, None] * delta, ds[:, None] * delta, dds[:, None] * delta)


def _velocity_commands(standin: Standin):
    return [c for c in standin.commands() if c.point.Position.Type == PositionType.ANGULAR_VELOCITY]


def _actuators(point: TrajectoryPoint) -> np.ndarray:
    a = point.Position.Actuators
    return np.array([getattr(a, f"Actuator{i}") for i in range(1, 7)])


# ---- ABI ------------------------------------------------------------------------------------------------


def test_struct_sizes_match_the_sdk():
    expected = {
        AngularPosition: 40,
        CartesianPosition: 36,
        Limitation: 36,
        UserPosition: 76,
        TrajectoryPoint: 120,
        TrajectoryFIFO: 12,
        SensorsInfo: 60,
        QuickStatus: 14,
        KinovaDevice: 60,
    }
    for struct, size in expected.items():
        assert ctypes.sizeof(struct) == size, struct.__name__
        assert STRUCT_SIZES[struct] == size
    # Field offsets where a layout slip would hide: every field 4 bytes, no padding.
    assert UserPosition.Actuators.offset == 32 and UserPosition.HandMode.offset == 60
    assert UserPosition.Fingers.offset == 64
    assert TrajectoryPoint.LimitationsActive.offset == 76 and TrajectoryPoint.Limitations.offset == 84
    assert QuickStatus.RetractType.offset == 3 and QuickStatus.RobotType.offset == 11
    assert KinovaDevice.VersionMajor.offset == 40 and KinovaDevice.DeviceID.offset == 56


def test_points_pass_by_value_through_the_c_abi_unchanged(standin, sdk):
    start_up(sdk)
    point = TrajectoryPoint()
    raw = (ctypes.c_float * 30).from_buffer(point)
    for i in range(30):
        raw[i] = 0.5 + i  # every 4-byte slot distinct
    point.Position.Type = int(PositionType.TIME_DELAY)  # executed as nothing by the stand-in
    point.Position.HandMode = int(HandMode.VELOCITY_MODE)
    point.LimitationsActive, point.SynchroType = 1, 7
    sdk.send_advance_trajectory(point)
    logged = standin.commands()[-1]
    assert logged.function == "SendAdvanceTrajectory"
    assert bytes(logged.point) == bytes(point)


# ---- start-up, errors, loading ----------------------------------------------------------------------


def test_start_up_sequence_and_device_choice(standin, sdk):
    standin.set_device_count(2)
    device = start_up(sdk, serial="STANDIN-0002")
    assert device.serial == "STANDIN-0002" and standin.active_serial() == "STANDIN-0002"
    assert standin.call_sequence() == [
        "InitAPI", "RefresDevicesList", "GetDevices", "SetActiveDevice",
        "StopControlAPI", "StartControlAPI", "SetAngularControl", "InitFingers",
    ]
    assert standin.control_on()


def test_unknown_serial_names_the_connected_arms(standin, sdk):
    standin.set_device_count(2)
    with pytest.raises(KinovaNoDeviceError, match=r"serial 'NOPE'.*STANDIN-0001, STANDIN-0002"):
        start_up(sdk, serial="NOPE")
    assert standin.call_count("CloseAPI") == 1  # a failed start-up releases the API


def test_no_arm_is_error_1015_no_kinova_arm_found(standin, sdk):
    standin.set_device_count(0)
    with pytest.raises(KinovaNoDeviceError, match="no Kinova arm found") as info:
        start_up(sdk)
    assert info.value.code == 1015 and "1015" in str(info.value) and info.value.function == "InitAPI"
    assert list_arms(sdk) == []


@pytest.mark.parametrize(
    ("code", "exception", "text"),
    [
        (1015, KinovaNoDeviceError, "no Kinova arm found"),
        (1008, KinovaConnectionError, "ERROR_CLAIM_INTERFACE"),
        (1022, KinovaTimeoutError, "did not answer in time"),
        (9999, KinovaCommandRejectedError, "NACK"),
        (2100, KinovaInvalidParameterError, "ERROR_INVALID_PARAM"),
        (2101, KinovaNotInitializedError, "not initialised"),
        (2002, KinovaCommLayerError, "comm layer"),
        (5001, KinovaFileError, "ERROR_UNKNOWFILE"),
        (666, KinovaUnknownError, "UNKNOWN_ERROR"),
        (4242, KinovaUnknownError, "unknown Kinova SDK error code 4242"),
    ],
)
def test_return_codes_map_to_named_exceptions(standin, sdk, code, exception, text):
    start_up(sdk)
    standin.set_error("GetAngularPosition", code)
    with pytest.raises(exception, match=text) as info:
        sdk.angular_position()
    assert info.value.code == code and info.value.function == "GetAngularPosition"
    assert isinstance(error_for_code(code), exception)


def test_calls_before_init_api_are_not_initialised(standin, sdk):
    with pytest.raises(KinovaNotInitializedError, match="2101"):
        sdk.angular_position()


def test_get_devices_reports_its_error_through_result(standin, sdk):
    sdk.init_api()
    standin.set_error("GetDevices", 1014)
    with pytest.raises(KinovaConnectionError, match="GetDevices.*1014"):
        sdk.get_devices()
    standin.set_error("GetDevices", 1010)  # what some SDK versions answer when no arm is plugged in
    with pytest.raises(KinovaNoDeviceError, match="no Kinova arm found.*1010") as info:
        start_up(sdk)
    assert info.value.code == 1010


def test_missing_library_says_where_it_looked(tmp_path, monkeypatch):
    nowhere = tmp_path / "no_sdk_here"
    with pytest.raises(KinovaLibraryNotFoundError) as info:
        load_sdk("usb", nowhere)
    message = str(info.value)
    assert str(nowhere / "Kinova.API.USBCommandLayerUbuntu.so") in message
    assert str(nowhere / "USBCommandLayerUbuntu.so") in message
    assert "KINOVA_SDK_PATH" in message and "sdk_path" in message

    a, b = tmp_path / "a", tmp_path / "b"
    monkeypatch.setenv("KINOVA_SDK_PATH", f"{a}:{b}")
    with pytest.raises(KinovaLibraryNotFoundError, match=r"\$KINOVA_SDK_PATH") as info:
        load_sdk("ethernet")
    assert info.value.searched == [
        str(a / "Kinova.API.EthCommandLayerUbuntu.so"), str(a / "EthCommandLayerUbuntu.so"),
        str(b / "Kinova.API.EthCommandLayerUbuntu.so"), str(b / "EthCommandLayerUbuntu.so"),
    ]

    monkeypatch.delenv("KINOVA_SDK_PATH")
    with pytest.raises(KinovaLibraryNotFoundError, match="default install folders") as info:
        load_sdk("usb")
    assert "/opt/JACO-SDK/API/Kinova.API.USBCommandLayerUbuntu.so" in str(info.value)


def test_command_layer_without_its_comm_layer_is_reported(tmp_path, standin_dir):
    (tmp_path / "Kinova.API.USBCommandLayerUbuntu.so").write_bytes(
        (standin_dir / "Kinova.API.USBCommandLayerUbuntu.so").read_bytes()
    )
    with pytest.raises(KinovaLibraryNotFoundError, match="USBCommLayerUbuntu.so"):
        load_sdk("usb", tmp_path)


def test_a_library_without_the_sdk_symbols_is_rejected(tmp_path, standin_dir):
    comm = (standin_dir / "USBCommLayerUbuntu.so").read_bytes()
    (tmp_path / "Kinova.API.USBCommandLayerUbuntu.so").write_bytes(comm)  # the wrong library
    (tmp_path / "USBCommLayerUbuntu.so").write_bytes(comm)
    with pytest.raises(KinovaLibraryLoadError, match="no symbol InitAPI"):
        load_sdk("usb", tmp_path)


def test_comm_layer_must_be_loaded_first(standin_dir):
    """The command layer opens its comm layer by bare name: without the RTLD_GLOBAL preload InitAPI fails."""
    script = (
        "import ctypes, os, sys\n"
        "d = sys.argv[1]\n"
        "if sys.argv[2] == 'preload':\n"
        "    ctypes.CDLL(os.path.join(d, 'USBCommLayerUbuntu.so'), mode=os.RTLD_NOW | os.RTLD_GLOBAL)\n"
        "lib = ctypes.CDLL(os.path.join(d, 'Kinova.API.USBCommandLayerUbuntu.so'))\n"
        "print(lib.InitAPI())\n"
    )
    env = {"PATH": "/usr/bin:/bin"}  # no LD_LIBRARY_PATH
    for mode, expected in (("bare", "2002"), ("preload", "1")):
        out = subprocess.run(
            [sys.executable, "-c", script, str(standin_dir), mode], capture_output=True, text=True, env=env, check=True
        )
        assert out.stdout.strip() == expected, (mode, out.stdout, out.stderr)
    assert isinstance(error_for_code(2002), KinovaCommLayerError)


def test_ethernet_flavour_passes_its_config(tmp_path):
    folder = build_standin(tmp_path / "eth", "ethernet")
    standin = Standin(folder, "ethernet")
    standin.reset()
    sdk = load_sdk("ethernet", folder)
    device = start_up(sdk, ethernet=EthernetSettings(robot_ip="10.0.0.7", robot_port=55001))
    assert device.serial == "STANDIN-0001"
    config = standin.ethernet_config()
    assert config.robotIpAddress == ip_to_sdk("10.0.0.7") and config.robotPort == 55001
    assert config.localIpAddress == ip_to_sdk("192.168.100.100")
    assert standin.call_sequence()[0] == "InitEthernetAPI"
    np.testing.assert_allclose(KinovaGen2Arm(sdk).joint_state().position, HOME_RAD, atol=1e-3)


# ---- units ------------------------------------------------------------------------------------------


def test_joint_state_is_degrees_converted_to_radians(standin, arm):
    deg = [180.0, 90.0, -30.0, 400.0, 0.0, 45.0]  # angles are not wrapped to [0, 360)
    standin.set_angles(deg)
    state = arm.joint_state()
    np.testing.assert_allclose(state.position, np.deg2rad(deg), atol=1e-6)
    assert state.names == JOINT_NAMES
    np.testing.assert_allclose(state.velocity, 0.0)


def test_decode_reported_velocity():
    np.testing.assert_allclose(decode_reported_velocity([5.0, 355.0, 0.0, -3.0, 24.0]), [10.0, -10.0, 0.0, -6.0, 48.0])


@pytest.mark.parametrize("negative_encoding", [False, True])
def test_velocity_quirk_is_undone(standin, sdk, arm, negative_encoding):
    standin.set_negative_speed_encoding(negative_encoding)
    true_deg_s = np.array([10.0, -20.0, 5.0, 30.0, -40.0, 48.0])
    before = np.array(standin.angles())
    for _ in range(60):  # 0.6 s of motion queued in the controller's FIFO
        arm.send_joint_velocity(np.deg2rad(true_deg_s))
    time.sleep(0.2)
    raw = np.array([getattr(sdk.angular_velocity().Actuators, f"Actuator{i}") for i in range(1, 7)])
    expected_raw = true_deg_s / 2
    if negative_encoding:
        expected_raw = np.where(expected_raw < 0, expected_raw + 360, expected_raw)
    np.testing.assert_allclose(raw, expected_raw, atol=1e-4)  # the stand-in reports the firmware's way
    np.testing.assert_allclose(arm.joint_state().velocity, np.deg2rad(true_deg_s), atol=1e-5)
    deadline = time.monotonic() + 3.0
    while standin.fifo_count() and time.monotonic() < deadline:
        time.sleep(0.05)
    # Each point is one 10 ms cycle at the commanded deg/s: the command went out in the right units.
    np.testing.assert_allclose(np.array(standin.angles()) - before, true_deg_s * 0.6, atol=1e-2)


# ---- streaming --------------------------------------------------------------------------------------


def test_trajectory_streams_at_100_hz_and_tracks(standin, arm):
    errors = []
    arm.on_cycle = lambda c: errors.append(np.abs(c.reference - c.measured).max())
    traj = _ramp(arm.joint_state().position, [10, -5, 5, 20, -20, 10], duration=1.0)
    arm.execute(traj)
    assert arm.is_moving()
    assert arm.wait(5.0)
    assert arm.fault is None and arm.progress() == 1.0 and not arm.is_moving()
    commands = _velocity_commands(standin)
    t0 = commands[0].t
    in_window = [c for c in commands if t0 + 0.2 <= c.t < t0 + 0.8]  # 0.6 s → 60 points at 100 Hz
    assert 42 <= len(in_window) <= 78, len(in_window)
    assert np.abs(_actuators(commands[len(commands) // 2].point)).max() > 5.0  # moving mid-way (deg/s)
    np.testing.assert_allclose(_actuators(commands[-1].point), 0.0)  # ends on an explicit zero
    assert max(errors) < np.deg2rad(1.0)
    np.testing.assert_allclose(arm.joint_state().position, traj.positions[-1], atol=np.deg2rad(0.3))


def test_exception_in_the_stream_stops_the_arm(standin, arm):
    def explode(cycle):
        if cycle.t > 0.2:
            raise RuntimeError("planner callback failed")

    arm.on_cycle = explode
    arm.execute(_ramp(arm.joint_state().position, [20, 0, 0, 20, 0, 0], duration=1.5))
    assert arm.wait(3.0)
    assert isinstance(arm.fault, RuntimeError) and not arm.is_moving()
    assert 0.1 < arm.progress() < 0.5
    commands = _velocity_commands(standin)
    np.testing.assert_allclose(_actuators(commands[-1].point), 0.0)
    assert np.abs(_actuators(commands[-2].point)).max() > 0  # it was moving, then the zero
    assert standin.call_count("EraseAllTrajectories") == 1
    frozen = standin.angles()
    time.sleep(0.1)
    np.testing.assert_allclose(standin.angles(), frozen)
    assert len(standin.commands()) == len(commands)  # nothing more was sent


def test_sdk_error_mid_stream_stops_the_arm(standin, arm):
    standin.set_error("GetAngularPosition", 1022, after_calls=25)
    arm.execute(_ramp(arm.joint_state().position, [15, 0, 0, 0, 0, 15], duration=1.0))
    assert arm.wait(3.0)
    assert isinstance(arm.fault, KinovaTimeoutError)
    np.testing.assert_allclose(_actuators(_velocity_commands(standin)[-1].point), 0.0)
    assert standin.call_count("EraseAllTrajectories") == 1


def test_watchdog_stops_a_stalled_stream(standin, sdk):
    start_up(sdk)
    arm = KinovaGen2Arm(sdk, StreamSettings(watchdog_timeout_s=0.1))
    arm.execute(_ramp(arm.joint_state().position, [20, 0, 0, 20, 0, 0], duration=1.5))
    time.sleep(0.2)
    standin.set_delay("GetAngularPosition", 500)  # the stream thread hangs in an SDK call
    assert arm.wait(3.0)
    standin.set_delay("GetAngularPosition", 0)
    assert isinstance(arm.fault, KinovaStreamStalledError)
    commands = _velocity_commands(standin)
    np.testing.assert_allclose(_actuators(commands[-1].point), 0.0)
    assert standin.call_count("EraseAllTrajectories") == 1
    assert arm.progress() < 0.5


def test_tracking_error_stops_the_arm(standin, sdk, arm):
    sdk.stop_control()  # the controller ignores the API: the arm will not follow
    arm.execute(_ramp(arm.joint_state().position, [40, 0, 0, 0, 0, 0], duration=1.5))
    assert arm.wait(3.0)
    assert isinstance(arm.fault, KinovaTrackingError) and "joint 1" in str(arm.fault)
    np.testing.assert_allclose(_actuators(_velocity_commands(standin)[-1].point), 0.0)


def test_stop_halts_at_once(standin, arm):
    arm.execute(_ramp(arm.joint_state().position, [30, 0, 0, 30, 0, 0], duration=2.0))
    time.sleep(0.3)
    started = time.monotonic()
    arm.stop()
    assert time.monotonic() - started < 0.5
    assert not arm.is_moving() and arm.fault is None
    assert 0.05 < arm.progress() < 0.5
    np.testing.assert_allclose(_actuators(_velocity_commands(standin)[-1].point), 0.0)
    assert standin.call_count("EraseAllTrajectories") == 1
    frozen = standin.angles()
    time.sleep(0.1)
    np.testing.assert_allclose(standin.angles(), frozen)


def test_execute_refuses_bad_trajectories(standin, arm):
    q = arm.joint_state().position
    with pytest.raises(ValueError, match="joint 2"):
        arm.execute(_ramp(q + np.deg2rad([0, 10, 0, 0, 0, 0]), [5, 0, 0, 0, 0, 0], 1.0))
    bad = _ramp(q, [5, 0, 0, 0, 0, 0], 1.0)
    with pytest.raises(ValueError, match="shape"):
        arm.execute(Trajectory(bad.times, bad.positions[:, :5], bad.velocities[:, :5], bad.accelerations[:, :5]))
    bad.positions[3, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        arm.execute(bad)
    assert standin.commands() == [] and not arm.is_moving()


def test_execute_while_moving_is_refused(standin, arm):
    traj = _ramp(arm.joint_state().position, [10, 0, 0, 0, 0, 0], 1.0)
    arm.execute(traj)
    with pytest.raises(KinovaBusyError):
        arm.execute(traj)
    arm.stop()


# ---- homing -----------------------------------------------------------------------------------------


def test_homing(standin, arm, sdk):
    standin.set_home_speed(3000.0)
    standin.set_angles([200.0, 180.0, 90.0, 0.0, 10.0, 20.0])
    arm.home(timeout_s=2.0, pause_s=0.01)
    np.testing.assert_allclose(arm.joint_state().position, HOME_RAD, atol=1e-3)
    assert sdk.quick_status().RetractType == 1
    sequence = standin.call_sequence()
    i = sequence.index("MoveHome")
    assert sequence[i - 3 : i + 1] == ["StopControlAPI", "StartControlAPI", "SetAngularControl", "MoveHome"]


def test_homing_timeout(standin, arm):
    standin.set_home_speed(1.0)
    standin.set_angles([200.0, 180.0, 90.0, 0.0, 10.0, 20.0])
    with pytest.raises(KinovaTimeoutError, match="Home"):
        arm.home(timeout_s=0.2, pause_s=0.01)


# ---- fingers ----------------------------------------------------------------------------------------


def _finger_targets(standin: Standin) -> list[float]:
    return [c.point.Position.Fingers.Finger1 for c in standin.commands() if c.point.Position.HandMode == 1]


def test_gripper_closes_fully_when_empty(standin, arm, sdk):
    gripper = KinovaGen2Gripper(sdk, arm_busy=arm.is_moving)
    gripper.close(force_limit_n=10.0)
    assert gripper.wait(3.0) and gripper.fault is None
    np.testing.assert_allclose(gripper.finger_positions(), FINGER_CLOSED_UNITS * FINGER_UNITS_TO_RAD, atol=1e-3)
    np.testing.assert_allclose(gripper.finger_positions(), np.deg2rad(80.0), atol=1e-3)
    assert not gripper.is_holding()
    point = standin.commands()[0].point  # the finger command holds the arm where it is
    assert point.Position.Type == PositionType.ANGULAR_POSITION
    np.testing.assert_allclose(_actuators(point), standin.angles(), atol=1e-4)


@pytest.mark.parametrize("force_n", [0.0, 10.0, 25.0])
def test_gripper_stalls_on_an_object_and_limits_the_squeeze(standin, arm, sdk, force_n):
    standin.set_finger_obstacle(3000.0)
    gripper = KinovaGen2Gripper(sdk, arm_busy=arm.is_moving)
    gripper.close(force_limit_n=force_n)
    assert gripper.is_moving()
    assert gripper.wait(3.0) and gripper.fault is None
    assert gripper.is_holding()
    np.testing.assert_allclose(gripper.finger_units(), 3000.0, atol=1.0)
    targets = _finger_targets(standin)
    assert targets[0] == FINGER_CLOSED_UNITS
    assert targets[-1] == pytest.approx(3000.0 + force_n * gripper.settings.squeeze_units_per_newton, abs=1.0)
    gripper.open()
    assert gripper.wait(3.0)
    np.testing.assert_allclose(gripper.finger_positions(), 0.0, atol=1e-3)
    assert not gripper.is_holding()


def test_gripper_notices_an_object_slipping_out(standin, arm, sdk):
    """The hand's position loop drives fingers whose object is gone on to the squeeze target: the driver then
    says it holds nothing (StillHeld before the release sees an object lost on the way to the drop zone)."""
    standin.set_finger_obstacle(3000.0)
    gripper = KinovaGen2Gripper(sdk, arm_busy=arm.is_moving)
    gripper.close(force_limit_n=20.0)
    assert gripper.wait(3.0) and gripper.is_holding()
    standin.set_finger_obstacle(1e9)  # the object slips out
    time.sleep(0.2)
    np.testing.assert_allclose(gripper.finger_units(), 3000.0 + 20.0 * gripper.settings.squeeze_units_per_newton,
                               atol=1.0)
    assert not gripper.is_holding()


def test_gripper_refuses_while_the_arm_streams(standin, arm, sdk):
    gripper = KinovaGen2Gripper(sdk, arm_busy=arm.is_moving)
    arm.execute(_ramp(arm.joint_state().position, [10, 0, 0, 0, 0, 0], 1.0))
    with pytest.raises(KinovaBusyError):
        gripper.close(5.0)
    with pytest.raises(ValueError):
        gripper.close(-1.0)
    arm.stop()


def test_driver_errors_are_kinova_errors():
    for cls in (KinovaStreamStalledError, KinovaTrackingError, KinovaBusyError):
        assert issubclass(cls, KinovaError)
    assert point_with_angles(PositionType.ANGULAR_VELOCITY, [1.0] * 6).Position.Actuators.Actuator6 == 1.0
