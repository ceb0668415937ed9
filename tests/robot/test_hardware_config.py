"""The hardware config file and `build_hardware_backend` (against the stand-in JACO SDK)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from robot.hardware import (
    HardwareBackend,
    HardwareConfigError,
    WallClock,
    build_hardware_backend,
    load_hardware_config,
)
from robot.interfaces import Arm, Clock, Gripper
from robot.kinova_gen2 import KinovaGen2Arm, KinovaGen2Gripper
from robot.kinova_sdk import KinovaLibraryNotFoundError, KinovaNoDeviceError, PositionType
from robot.types import Intrinsics, RGBDFrame
from tests.robot.kinova_standin.standin import Standin, shared_standin

EXAMPLE = Path(__file__).resolve().parents[2] / "robot" / "config" / "hardware.example.json"


def _write(tmp_path: Path, data) -> Path:
    path = tmp_path / "hardware.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data, indent=2))
    return path


def test_example_config_loads():
    config = load_hardware_config(EXAMPLE)
    assert config.kinova.connection == "usb"
    assert config.kinova.sdk_path == Path("/opt/JACO-SDK/API")
    assert config.kinova.serial is None and config.kinova.init_fingers_on_start and not config.kinova.home_on_start
    assert config.kinova.ethernet.robot_ip == "192.168.100.11" and config.kinova.ethernet.robot_port == 55000
    assert config.realsense.calibration_path == EXAMPLE.parent / "camera_calibration.json"
    assert (config.realsense.width, config.realsense.height, config.realsense.fps) == (640, 480, 30)
    assert config.control.rate_hz == 100.0 and config.control.watchdog_timeout_s == 0.1
    assert config.source == EXAMPLE


def test_minimal_config_takes_defaults_and_resolves_paths(tmp_path):
    path = _write(tmp_path, {"realsense": {"calibration_path": "cal/camera.json", "serial": "123456"}})
    config = load_hardware_config(path)
    assert config.realsense.calibration_path == tmp_path / "cal" / "camera.json"
    assert config.realsense.serial == "123456"
    assert config.kinova.connection == "usb" and config.kinova.sdk_path is None
    assert config.control.stream_settings().rate_hz == 100.0


def test_ethernet_config(tmp_path):
    path = _write(tmp_path, {
        "kinova": {"connection": "ethernet", "sdk_path": "sdk", "ethernet": {"robot_ip": "10.1.2.3", "robot_port": 5}},
        "realsense": {"calibration_path": "/abs/cal.json"},
        "control": {"rate_hz": 200, "feedback_gain": 1.5, "watchdog_timeout_s": 0.05},
    })
    config = load_hardware_config(path)
    assert config.kinova.connection == "ethernet" and config.kinova.sdk_path == tmp_path / "sdk"
    assert config.kinova.ethernet.robot_ip == "10.1.2.3" and config.kinova.ethernet.robot_port == 5
    assert config.kinova.ethernet.local_ip == "192.168.100.100"
    assert config.realsense.calibration_path == Path("/abs/cal.json")
    settings = config.control.stream_settings()
    assert (settings.rate_hz, settings.feedback_gain, settings.watchdog_timeout_s) == (200.0, 1.5, 0.05)


CAL = {"calibration_path": "c.json"}


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ('{"kinova": {"connection": "usb",}\n}', r"hardware\.json:1:\d+: invalid JSON"),
        ("[1, 2]", "expected a JSON object"),
        ({"realsense": {}}, r"'realsense\.calibration_path' is missing"),
        ({"realsense": CAL, "kinova_typo": {}}, r"'kinova_typo': unknown field"),
        ({"realsense": CAL, "kinova": {"conection": "usb"}}, r"'kinova\.conection': unknown field \(known: .*conn"),
        ({"realsense": CAL, "kinova": {"connection": "serial"}}, r"'kinova\.connection': expected one of 'usb', 'eth"),
        ({"realsense": CAL, "kinova": {"sdk_path": 3}}, r"'kinova\.sdk_path': expected a non-empty string or null"),
        ({"realsense": CAL, "kinova": {"home_on_start": "yes"}}, r"'kinova\.home_on_start': expected true or false"),
        ({"realsense": CAL, "kinova": {"ethernet": {"robot_ip": "10.0.0"}}}, r"'kinova\.ethernet\.robot_ip': .*IPv4"),
        ({"realsense": CAL, "kinova": {"ethernet": {"robot_port": True}}}, r"'kinova\.ethernet\.robot_port': .*int"),
        ({"realsense": CAL, "kinova": {"ethernet": {"robot_port": 70000}}}, r"integer in \[1, 65535\], got 70000"),
        ({"realsense": {**CAL, "width": 0}}, r"'realsense\.width': expected an integer in \[1, 4096\]"),
        ({"realsense": {**CAL, "fps": 30.5}}, r"'realsense\.fps': expected an integer"),
        ({"realsense": CAL, "control": {"rate_hz": 50}}, r"'control\.rate_hz': expected a number in \[100, 1000\]"),
        ({"realsense": CAL, "control": {"rate_hz": "fast"}}, r"'control\.rate_hz'"),
        ({"realsense": CAL, "control": []}, r"'control': expected a JSON object"),
    ],
)
def test_config_errors_name_the_file_and_field(tmp_path, data, message):
    path = _write(tmp_path, data)
    with pytest.raises(HardwareConfigError, match=message) as info:
        load_hardware_config(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_config_file(tmp_path):
    with pytest.raises(HardwareConfigError, match="hardware config file not found"):
        load_hardware_config(tmp_path / "absent.json")


# ---- building the backend -------------------------------------------------------------------------


class RecordingCamera:
    """A camera double for the assembly tests (the RealSense itself is tested in test_realsense.py)."""

    def __init__(self) -> None:
        self.closed = False

    def capture(self) -> RGBDFrame:
        k = Intrinsics(4, 3, 2.0, 2.0, 2.0, 1.5)
        return RGBDFrame(np.zeros((3, 4, 3), np.uint8), np.ones((3, 4), np.float32), k, np.eye(4), time.monotonic())

    def close(self) -> None:
        self.closed = True


@pytest.fixture(scope="module")
def standin_dir(tmp_path_factory):
    return shared_standin(tmp_path_factory, "usb")


@pytest.fixture
def standin(standin_dir):
    s = Standin(standin_dir, "usb")
    s.reset()
    yield s
    s.reset()


def _config(tmp_path: Path, standin_dir: Path, **kinova) -> Path:
    return _write(tmp_path, {
        "kinova": {"sdk_path": str(standin_dir), **kinova},
        "realsense": {"calibration_path": "cal.json"},
        "control": {"rate_hz": 125, "feedback_gain": 2.5, "watchdog_timeout_s": 0.2},
    })


def test_build_hardware_backend(tmp_path, standin_dir, standin):
    config = load_hardware_config(_config(tmp_path, standin_dir))
    camera = RecordingCamera()
    backend = build_hardware_backend(config, camera=camera)
    assert isinstance(backend, HardwareBackend) and backend.name == "hardware"
    assert isinstance(backend.arm, KinovaGen2Arm) and isinstance(backend.arm, Arm)
    assert isinstance(backend.gripper, KinovaGen2Gripper) and isinstance(backend.gripper, Gripper)
    assert isinstance(backend.clock, WallClock) and isinstance(backend.clock, Clock)
    assert backend.camera is camera and backend.device.serial == "STANDIN-0001"
    s = backend.arm.settings
    assert (s.rate_hz, s.feedback_gain, s.watchdog_timeout_s) == (125.0, 2.5, 0.2)
    assert standin.call_sequence()[:8] == [
        "InitAPI", "RefresDevicesList", "GetDevices", "SetActiveDevice",
        "StopControlAPI", "StartControlAPI", "SetAngularControl", "InitFingers",
    ]
    np.testing.assert_allclose(backend.arm.joint_state().position, np.deg2rad(standin.angles()), atol=1e-6)

    backend.stop()  # Ctrl-C path: zero velocity, then erase the FIFO
    last = standin.commands()[-1].point
    assert last.Position.Type == PositionType.ANGULAR_VELOCITY and last.Position.Actuators.Actuator1 == 0.0
    assert standin.call_count("EraseAllTrajectories") == 1

    backend.close()
    assert standin.call_sequence()[-2:] == ["StopControlAPI", "CloseAPI"]
    assert camera.closed


def test_build_homes_when_asked(tmp_path, standin_dir, standin):
    standin.set_home_speed(3000.0)
    standin.set_angles([200.0, 180.0, 90.0, 0.0, 10.0, 20.0])
    config = load_hardware_config(_config(tmp_path, standin_dir, home_on_start=True, init_fingers_on_start=False))
    backend = build_hardware_backend(config, camera=RecordingCamera())
    try:
        assert "InitFingers" not in standin.call_sequence()
        assert standin.call_count("MoveHome") == 1
        assert backend.sdk.quick_status().RetractType == 1
    finally:
        backend.close()


def test_build_without_an_arm_closes_the_sdk(tmp_path, standin_dir, standin):
    standin.set_device_count(0)
    camera = RecordingCamera()
    with pytest.raises(KinovaNoDeviceError, match="no Kinova arm found"):
        build_hardware_backend(load_hardware_config(_config(tmp_path, standin_dir)), camera=camera)
    assert standin.call_count("CloseAPI") == 1
    assert not camera.closed  # an injected camera stays the caller's until a backend owns it


def test_build_without_the_sdk_says_where_it_looked(tmp_path):
    config = load_hardware_config(_config(tmp_path, tmp_path / "no_sdk"))
    with pytest.raises(KinovaLibraryNotFoundError, match="no_sdk/Kinova.API.USBCommandLayerUbuntu.so"):
        build_hardware_backend(config, camera=RecordingCamera())


def test_wall_clock():
    clock = WallClock()
    t0 = clock.now()
    clock.advance(0.05)
    assert 0.05 <= clock.now() - t0 < 0.5
