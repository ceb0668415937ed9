"""The RealSense RGB-D camera (`robot.interfaces.Camera`) via pyrealsense2.

Colour and depth arrive as one frameset; depth is aligned to colour with `rs.align`, converted to metres
with the depth units the device reports for the frame (`depth_frame.get_units()`, 0.001 on a D435), and
paired with the colour stream's intrinsics from the device. The camera pose in the robot base frame
(`T_base_camera`, colour optical frame: x right, y down, z forward) comes from a calibration JSON file:

    {"T_base_camera": [[r00, r01, r02, x], [r10, r11, r12, y], [r20, r21, r22, z], [0, 0, 0, 1]]}

or, equivalently, {"position_m": [x, y, z], "quaternion_xyzw": [qx, qy, qz, qw]}.

The frame source is injected: anything with `wait_for_frames(timeout_ms)` returning a frameset. Live it is
an `rs.pipeline` (`RealSenseCamera.open`); in tests an `rs.syncer` fed by an `rs.software_device`.
Depth 0 means "no depth" (RealSense convention) and stays 0 m.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import pyrealsense2 as rs

from robot.types import Intrinsics, Pose, RGBDFrame


class CalibrationError(ValueError):
    """The camera calibration file is missing or malformed; the message names the file and field."""


class RealSenseError(RuntimeError):
    """No camera, or the camera delivered something unusable."""


class FrameSource(Protocol):
    def wait_for_frames(self, timeout_ms: int = ...) -> rs.composite_frame: ...


# ----------------------------------------------------------------------------------------------------------
# Calibration


def _matrix_field(path: Path, name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise CalibrationError(f"{path}: field {name!r}: expected numbers, got {value!r}") from None
    if a.shape != shape:
        raise CalibrationError(f"{path}: field {name!r}: expected shape {list(shape)}, got {list(a.shape)}")
    if not np.isfinite(a).all():
        raise CalibrationError(f"{path}: field {name!r}: contains non-finite values")
    return a


def load_calibration(path: str | Path) -> np.ndarray:
    """T_base_camera (4×4) from a calibration JSON file, checked to be a rigid transform."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise CalibrationError(f"{path}: camera calibration file not found") from None
    except json.JSONDecodeError as e:
        raise CalibrationError(f"{path}:{e.lineno}:{e.colno}: invalid JSON: {e.msg}") from None
    expected = "field 'T_base_camera' (4×4) or 'position_m' + 'quaternion_xyzw'"
    if not isinstance(data, dict):
        raise CalibrationError(f"{path}: expected a JSON object with {expected}")
    if "T_base_camera" in data:
        t = _matrix_field(path, "T_base_camera", data["T_base_camera"], (4, 4))
        if not np.allclose(t[3], [0.0, 0.0, 0.0, 1.0]):
            raise CalibrationError(f"{path}: field 'T_base_camera': last row must be [0, 0, 0, 1], got {t[3].tolist()}")
        r = t[:3, :3]
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-4) or np.linalg.det(r) < 0:
            raise CalibrationError(f"{path}: field 'T_base_camera': the 3×3 block is not a rotation matrix")
        return t
    if "position_m" in data or "quaternion_xyzw" in data:
        for key in ("position_m", "quaternion_xyzw"):
            if key not in data:
                raise CalibrationError(f"{path}: field {key!r} is missing")
        p = _matrix_field(path, "position_m", data["position_m"], (3,))
        q = _matrix_field(path, "quaternion_xyzw", data["quaternion_xyzw"], (4,))
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > 1e-3:
            raise CalibrationError(f"{path}: field 'quaternion_xyzw': expected a unit quaternion, norm is {norm:.4f}")
        return Pose(p, q / norm).matrix()
    raise CalibrationError(f"{path}: expected {expected}")


# ----------------------------------------------------------------------------------------------------------
# Devices


@dataclass(frozen=True)
class RealSenseDeviceInfo:
    name: str
    serial: str
    firmware: str
    usb: str


def _info(device: rs.device, key: rs.camera_info) -> str:
    return device.get_info(key) if device.supports(key) else "?"


def list_devices(context: rs.context | None = None) -> list[RealSenseDeviceInfo]:
    """The RealSense devices connected now (empty without a camera)."""
    ctx = context if context is not None else rs.context()
    return [
        RealSenseDeviceInfo(
            _info(d, rs.camera_info.name),
            _info(d, rs.camera_info.serial_number),
            _info(d, rs.camera_info.firmware_version),
            _info(d, rs.camera_info.usb_type_descriptor),
        )
        for d in ctx.query_devices()
    ]


# ----------------------------------------------------------------------------------------------------------
# The camera

_COLOR_CHANNELS = {rs.format.rgb8: (3, False), rs.format.bgr8: (3, True), rs.format.rgba8: (4, False),
                   rs.format.bgra8: (4, True)}


class RealSenseCamera:
    """Colour + depth aligned to colour, in metres, with the colour intrinsics and the calibrated pose."""

    def __init__(
        self,
        source: FrameSource,
        T_base_camera: np.ndarray,
        *,
        clock: Callable[[], float] = time.monotonic,
        timeout_ms: int = 2000,
        on_close: Callable[[], None] | None = None,
    ) -> None:
        t = np.asarray(T_base_camera, dtype=np.float64)
        if t.shape != (4, 4):
            raise ValueError(f"T_base_camera must be 4×4, got {t.shape}")
        self.source = source
        self.T_base_camera = t
        self.clock = clock
        self.timeout_ms = timeout_ms
        self._on_close = on_close
        self._align = rs.align(rs.stream.color)

    @classmethod
    def open(
        cls,
        calibration_path: str | Path,
        serial: str | None = None,
        width: int = 640,
        height: int = 480,
        fps: int = 30,
        clock: Callable[[], float] = time.monotonic,
    ) -> RealSenseCamera:
        """Start a live pipeline on the camera with `serial` (or the only one connected)."""
        T_base_camera = load_calibration(calibration_path)
        devices = list_devices()
        if not devices:
            raise RealSenseError("no RealSense camera connected")
        if serial and serial not in {d.serial for d in devices}:
            found = ", ".join(d.serial for d in devices)
            raise RealSenseError(f"no RealSense camera with serial {serial!r} connected (found: {found})")
        config = rs.config()
        if serial:
            config.enable_device(serial)
        config.enable_stream(rs.stream.depth, width, height, rs.format.z16, fps)
        config.enable_stream(rs.stream.color, width, height, rs.format.rgb8, fps)
        pipeline = rs.pipeline()
        try:
            pipeline.start(config)
        except RuntimeError as e:
            raise RealSenseError(f"cannot start RealSense streams {width}×{height}@{fps}: {e}") from None
        return cls(pipeline, T_base_camera, clock=clock, on_close=pipeline.stop)

    def capture(self) -> RGBDFrame:
        frames = self._wait_for_pair()
        aligned = self._align.process(frames)
        depth, color = aligned.get_depth_frame(), aligned.get_color_frame()
        if not depth or not color:
            raise RealSenseError("alignment produced no depth or colour frame")
        profile = color.profile.as_video_stream_profile()
        k = profile.get_intrinsics()
        intrinsics = Intrinsics(int(k.width), int(k.height), float(k.fx), float(k.fy), float(k.ppx), float(k.ppy))
        depth_m = np.asanyarray(depth.get_data()).astype(np.float32) * np.float32(depth.get_units())
        rgb = self._rgb(color, profile.format())
        if depth_m.shape != rgb.shape[:2]:
            raise RealSenseError(f"aligned depth {depth_m.shape} does not match colour {rgb.shape[:2]}")
        return RGBDFrame(rgb, depth_m, intrinsics, self.T_base_camera.copy(), self._stamp(color))

    def close(self) -> None:
        if self._on_close is not None:
            self._on_close()
            self._on_close = None

    # -- internals ------------------------------------------------------------------------------------
    def _wait_for_pair(self) -> rs.composite_frame:
        """The next frameset holding both streams (a syncer may hand out a lone frame first)."""
        deadline = time.monotonic() + self.timeout_ms / 1000.0
        while True:
            remaining = int((deadline - time.monotonic()) * 1000)
            if remaining <= 0:
                raise RealSenseError(f"no colour + depth frameset within {self.timeout_ms} ms")
            try:
                frames = self.source.wait_for_frames(remaining)
            except RuntimeError as e:
                raise RealSenseError(f"no colour + depth frameset within {self.timeout_ms} ms ({e})") from None
            if frames.get_depth_frame() and frames.get_color_frame():
                return frames

    @staticmethod
    def _rgb(color: rs.video_frame, fmt: rs.format) -> np.ndarray:
        if fmt not in _COLOR_CHANNELS:
            raise RealSenseError(f"colour format {fmt} not supported (use rgb8, bgr8, rgba8 or bgra8)")
        channels, bgr = _COLOR_CHANNELS[fmt]
        a = np.asanyarray(color.get_data()).reshape(color.get_height(), color.get_width(), channels)
        a = a[..., 2::-1] if bgr else a[..., :3]
        return np.array(a, dtype=np.uint8, copy=True, order="C")  # a copy: the frame's buffer goes back to the camera

    def _stamp(self, frame: rs.frame) -> float:
        """Capture time on `clock`: the device stamp when it is host wall time, else the arrival time."""
        now = self.clock()
        domain = frame.get_frame_timestamp_domain()
        if domain in (rs.timestamp_domain.system_time, rs.timestamp_domain.global_time):
            age = time.time() - frame.get_timestamp() / 1000.0
            if 0.0 <= age < 10.0 and math.isfinite(age):  # ignore stamps from a clock we do not share
                return now - age
        return now
