"""The hardware backend: Kinova Gen2 arm and hand + RealSense camera, built once from a JSON config file.

Config format (every field but `realsense.calibration_path` has a default; relative paths are relative to
the config file; unknown fields are errors, so a typo cannot silently fall back to a default):

    {
      "kinova": {
        "connection": "usb",                  // "usb" or "ethernet"
        "sdk_path": "/opt/JACO-SDK/API",      // folder of the JACO SDK libraries; null → $KINOVA_SDK_PATH
        "serial": null,                       // arm serial number; null → the first arm found
        "init_fingers_on_start": true,
        "home_on_start": false,
        "ethernet": {"local_ip": "192.168.100.100", "subnet_mask": "255.255.255.0",
                     "robot_ip": "192.168.100.11", "local_cmd_port": 25015,
                     "local_broadcast_port": 25025, "robot_port": 55000, "rx_timeout_ms": 1000}
      },
      "realsense": {"serial": null, "calibration_path": "camera_calibration.json",
                    "width": 640, "height": 480, "fps": 30},
      "control": {"rate_hz": 100, "feedback_gain": 3.0, "watchdog_timeout_s": 0.1}
    }

(JSON has no comments: see robot/config/hardware.example.json.)
"""

from __future__ import annotations

import json
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robot.interfaces import Backend, Camera
from robot.kinova_gen2 import (
    EthernetSettings,
    KinovaGen2Arm,
    KinovaGen2Gripper,
    StreamSettings,
    shut_down,
    start_up,
)
from robot.kinova_sdk import CONNECTIONS, KinovaDevice, KinovaSDK, load_sdk
from robot.realsense import RealSenseCamera


class HardwareConfigError(ValueError):
    """The hardware config is malformed; the message names the file and the field."""


@dataclass(frozen=True)
class KinovaConfig:
    connection: str = "usb"
    sdk_path: Path | None = None
    serial: str | None = None
    init_fingers_on_start: bool = True
    home_on_start: bool = False
    ethernet: EthernetSettings = field(default_factory=EthernetSettings)


@dataclass(frozen=True)
class RealSenseConfig:
    calibration_path: Path
    serial: str | None = None
    width: int = 640
    height: int = 480
    fps: int = 30


@dataclass(frozen=True)
class ControlConfig:
    rate_hz: float = 100.0
    feedback_gain: float = 3.0
    watchdog_timeout_s: float = 0.1

    def stream_settings(self) -> StreamSettings:
        return StreamSettings(
            rate_hz=self.rate_hz, feedback_gain=self.feedback_gain, watchdog_timeout_s=self.watchdog_timeout_s
        )


@dataclass(frozen=True)
class HardwareConfig:
    kinova: KinovaConfig
    realsense: RealSenseConfig
    control: ControlConfig = field(default_factory=ControlConfig)
    source: Path | None = None  # the file it was read from

    @staticmethod
    def load(path: str | Path) -> HardwareConfig:
        return load_hardware_config(path)


# ----------------------------------------------------------------------------------------------------------
# Parsing with field-level errors


class _Fields:
    """Typed reads from one JSON object; `finish()` rejects keys nobody read."""

    def __init__(self, data: Any, file: Path, prefix: str) -> None:
        if not isinstance(data, dict):
            raise HardwareConfigError(f"{file}: field {prefix or '<root>'!r}: expected a JSON object")
        self.data, self.file, self.prefix = data, file, prefix
        self.read: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix else key

    def error(self, key: str, expected: str, got: Any) -> HardwareConfigError:
        return HardwareConfigError(f"{self.file}: field {self._name(key)!r}: expected {expected}, got {got!r}")

    def get(self, key: str, default: Any) -> Any:
        self.read.add(key)
        return self.data.get(key, default)

    def string(self, key: str, default: str | None, nullable: bool = True) -> str | None:
        v = self.get(key, default)
        if v is None and nullable:
            return None
        if not isinstance(v, str) or not v:
            raise self.error(key, "a non-empty string" + (" or null" if nullable else ""), v)
        return v

    def path(self, key: str, required: bool = False) -> Path | None:
        if required and key not in self.data:
            raise HardwareConfigError(f"{self.file}: field {self._name(key)!r} is missing (expected a file path)")
        v = self.string(key, None, nullable=not required)
        if v is None:
            return None
        p = Path(v).expanduser()
        return p if p.is_absolute() else (self.file.parent / p)

    def boolean(self, key: str, default: bool) -> bool:
        v = self.get(key, default)
        if not isinstance(v, bool):
            raise self.error(key, "true or false", v)
        return v

    def integer(self, key: str, default: int, lo: int, hi: int) -> int:
        v = self.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise self.error(key, f"an integer in [{lo}, {hi}]", v)
        return v

    def number(self, key: str, default: float, lo: float, hi: float) -> float:
        v = self.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
            raise self.error(key, f"a number in [{lo:g}, {hi:g}]", v)
        return float(v)

    def choice(self, key: str, default: str, choices: tuple[str, ...]) -> str:
        v = self.get(key, default)
        if v not in choices:
            raise self.error(key, "one of " + ", ".join(repr(c) for c in choices), v)
        return v

    def ip(self, key: str, default: str) -> str:
        v = self.get(key, default)
        try:
            ok = isinstance(v, str) and v.count(".") == 3 and socket.inet_aton(v) is not None
        except OSError:
            ok = False
        if not ok:
            raise self.error(key, "an IPv4 address like '192.168.100.11'", v)
        return v

    def section(self, key: str) -> _Fields:
        return _Fields(self.get(key, {}), self.file, self._name(key))

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.read)
        if unknown:
            known = ", ".join(sorted(self.read))
            raise HardwareConfigError(f"{self.file}: field {self._name(unknown[0])!r}: unknown field (known: {known})")


def load_hardware_config(path: str | Path) -> HardwareConfig:
    """Read and check a hardware config file; raises `HardwareConfigError` naming the file and field."""
    file = Path(path)
    try:
        data = json.loads(file.read_text())
    except FileNotFoundError:
        raise HardwareConfigError(f"{file}: hardware config file not found") from None
    except json.JSONDecodeError as e:
        raise HardwareConfigError(f"{file}:{e.lineno}:{e.colno}: invalid JSON: {e.msg}") from None
    root = _Fields(data, file, "")

    k = root.section("kinova")
    e = k.section("ethernet")
    d = EthernetSettings()
    ethernet = EthernetSettings(
        local_ip=e.ip("local_ip", d.local_ip),
        subnet_mask=e.ip("subnet_mask", d.subnet_mask),
        robot_ip=e.ip("robot_ip", d.robot_ip),
        local_cmd_port=e.integer("local_cmd_port", d.local_cmd_port, 1, 65535),
        local_broadcast_port=e.integer("local_broadcast_port", d.local_broadcast_port, 1, 65535),
        robot_port=e.integer("robot_port", d.robot_port, 1, 65535),
        rx_timeout_ms=e.integer("rx_timeout_ms", d.rx_timeout_ms, 1, 60000),
    )
    e.finish()
    kinova = KinovaConfig(
        connection=k.choice("connection", "usb", CONNECTIONS),
        sdk_path=k.path("sdk_path"),
        serial=k.string("serial", None),
        init_fingers_on_start=k.boolean("init_fingers_on_start", True),
        home_on_start=k.boolean("home_on_start", False),
        ethernet=ethernet,
    )
    k.finish()

    r = root.section("realsense")
    realsense = RealSenseConfig(
        calibration_path=r.path("calibration_path", required=True),
        serial=r.string("serial", None),
        width=r.integer("width", 640, 1, 4096),
        height=r.integer("height", 480, 1, 4096),
        fps=r.integer("fps", 30, 1, 300),
    )
    r.finish()

    c = root.section("control")
    control = ControlConfig(
        rate_hz=c.number("rate_hz", 100.0, 100.0, 1000.0),
        feedback_gain=c.number("feedback_gain", 3.0, 0.1, 20.0),
        watchdog_timeout_s=c.number("watchdog_timeout_s", 0.1, 0.02, 1.0),
    )
    c.finish()
    root.finish()
    return HardwareConfig(kinova=kinova, realsense=realsense, control=control, source=file)


# ----------------------------------------------------------------------------------------------------------
# The backend


class WallClock:
    """`robot.interfaces.Clock` on hardware: monotonic wall time; advancing sleeps."""

    def now(self) -> float:
        return time.monotonic()

    def advance(self, dt: float) -> None:
        if dt > 0:
            time.sleep(dt)


@dataclass
class HardwareBackend(Backend):
    """A Backend that owns the SDK session and the camera stream and releases them in `close()`."""

    sdk: KinovaSDK | None = None
    device: KinovaDevice | None = None

    def stop(self) -> None:
        try:
            self.arm.stop()
        finally:
            if isinstance(self.gripper, KinovaGen2Gripper):
                self.gripper.cancel()

    def close(self) -> None:
        try:
            self.stop()
        finally:
            try:
                if self.sdk is not None:
                    shut_down(self.sdk)
                    self.sdk = None
            finally:
                close = getattr(self.camera, "close", None)
                if close is not None:
                    close()


def build_hardware_backend(config: HardwareConfig, *, camera: Camera | None = None) -> HardwareBackend:
    """Load the SDK, start the arm (and home it if configured), open the camera.

    `camera` replaces the RealSense (e.g. a test's software-device camera). On any failure whatever was
    opened is released before the error propagates.
    """
    kc = config.kinova
    sdk = load_sdk(kc.connection, kc.sdk_path)
    clock = WallClock()
    opened_camera = None
    try:
        if camera is None:
            rc = config.realsense
            camera = opened_camera = RealSenseCamera.open(
                rc.calibration_path, rc.serial, rc.width, rc.height, rc.fps, clock=clock.now
            )
        device = start_up(
            sdk,
            serial=kc.serial,
            ethernet=kc.ethernet if kc.connection == "ethernet" else None,
            init_fingers=kc.init_fingers_on_start,
        )
    except BaseException:
        if opened_camera is not None:
            opened_camera.close()
        raise
    arm = KinovaGen2Arm(sdk, config.control.stream_settings(), clock=clock.now)
    gripper = KinovaGen2Gripper(sdk, arm_busy=arm.is_moving, clock=clock.now)
    backend = HardwareBackend(
        name="hardware", arm=arm, gripper=gripper, camera=camera, clock=clock, sdk=sdk, device=device
    )
    if kc.home_on_start:
        try:
            arm.home()
        except BaseException:
            backend.close()
            raise
    return backend
