"""RealSenseCamera on frames injected into the real pyrealsense2 library (software_device → syncer → align)."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

rs = pytest.importorskip("pyrealsense2")

from robot.realsense import (  # noqa: E402 - after the importorskip
    CalibrationError,
    RealSenseCamera,
    RealSenseError,
    list_devices,
    load_calibration,
)
from robot.types import Pose  # noqa: E402

W, H = 64, 48
DEPTH_K = dict(fx=50.0, fy=50.0, ppx=32.0, ppy=24.0)
COLOR_K = dict(fx=60.0, fy=60.0, ppx=31.5, ppy=23.5)
BASELINE_M = 0.05  # depth → colour translation along x (a D435 has 0.015; larger shows the shift better)
# Camera 1 m above the base origin looking straight down: camera z = −base z, camera y = −base y.
T_BASE_CAMERA = np.array([[1.0, 0, 0, 0.4], [0, -1.0, 0, 0.0], [0, 0, -1.0, 1.0], [0, 0, 0, 1.0]])


def _intrinsics(k: dict) -> rs.intrinsics:
    i = rs.intrinsics()
    i.width, i.height, i.fx, i.fy, i.ppx, i.ppy = W, H, k["fx"], k["fy"], k["ppx"], k["ppy"]
    i.model, i.coeffs = rs.distortion.none, [0.0] * 5
    return i


def _stream(kind, uid: int, fmt, bpp: int, k: dict) -> rs.video_stream:
    v = rs.video_stream()
    v.type, v.index, v.uid, v.width, v.height, v.fps, v.bpp, v.fmt = kind, 0, uid, W, H, 30, bpp, fmt
    v.intrinsics = _intrinsics(k)
    return v


class SoftwareCamera:
    """A software_device with a depth and a colour sensor feeding an rs.syncer."""

    def __init__(self, depth_units: float = 0.001) -> None:
        self.device = rs.software_device()
        self.depth_sensor = self.device.add_sensor("Depth")
        self.color_sensor = self.device.add_sensor("Color")
        self.depth_profile = self.depth_sensor.add_video_stream(_stream(rs.stream.depth, 0, rs.format.z16, 2, DEPTH_K))
        self.color_profile = self.color_sensor.add_video_stream(_stream(rs.stream.color, 1, rs.format.rgb8, 3, COLOR_K))
        self.depth_sensor.add_read_only_option(rs.option.depth_units, depth_units)
        extrinsics = rs.extrinsics()
        extrinsics.rotation = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
        extrinsics.translation = [BASELINE_M, 0.0, 0.0]
        self.depth_profile.register_extrinsics_to(self.color_profile, extrinsics)
        self.device.create_matcher(rs.matchers.default)
        self.syncer = rs.syncer()
        self.depth_sensor.open(self.depth_profile)
        self.color_sensor.open(self.color_profile)
        self.depth_sensor.start(self.syncer)
        self.color_sensor.start(self.syncer)
        self.frame_number = 0
        # Frame times step by one frame period (the matcher expects that), starting in the recent past.
        self.next_stamp_ms = time.time() * 1000.0 - 1000.0
        self.alive: list = []  # pixel buffers and frames must outlive the injection
        # The matcher emits the first pair's colour alone (it has not seen depth yet): warm it up.
        self.inject(np.full((H, W), 1000, np.uint16), np.zeros((H, W, 3), np.uint8))
        self.syncer.wait_for_frames(1000)

    def inject(self, depth_raw: np.ndarray, color: np.ndarray, timestamp_ms: float | None = None) -> None:
        stamp = self.next_stamp_ms if timestamp_ms is None else timestamp_ms
        self.next_stamp_ms = stamp + 1000.0 / 30
        for sensor, profile, pixels, bpp in (
            (self.depth_sensor, self.depth_profile, np.ascontiguousarray(depth_raw), 2),
            (self.color_sensor, self.color_profile, np.ascontiguousarray(color), 3),
        ):
            frame = rs.software_video_frame()
            frame.pixels, frame.bpp, frame.stride = pixels, bpp, W * bpp
            frame.timestamp, frame.domain = stamp, rs.timestamp_domain.system_time
            frame.frame_number, frame.profile = self.frame_number, profile.as_video_stream_profile()
            sensor.on_video_frame(frame)
            self.alive += [pixels, frame]
        self.frame_number += 1

    def close(self) -> None:
        for sensor in (self.depth_sensor, self.color_sensor):
            sensor.stop()
            sensor.close()


@pytest.fixture
def software_camera():
    cam = SoftwareCamera()
    yield cam
    cam.close()


def _scene() -> tuple[np.ndarray, np.ndarray]:
    """The table 1 m from the camera, a box top 0.5 m from it; colour encodes the pixel position."""
    depth = np.full((H, W), 1000, np.uint16)  # raw units: 1000 × 0.001 m
    depth[18:30, 26:38] = 500
    color = np.zeros((H, W, 3), np.uint8)
    color[..., 0] = np.arange(W, dtype=np.uint8)[None, :]
    color[..., 1] = np.arange(H, dtype=np.uint8)[:, None]
    color[..., 2] = 77
    return depth, color


def test_frame_has_device_intrinsics_depth_in_metres_and_colour(software_camera):
    depth, color = _scene()
    software_camera.inject(depth, color)
    camera = RealSenseCamera(software_camera.syncer, T_BASE_CAMERA)
    frame = camera.capture()
    k = frame.intrinsics
    assert (k.width, k.height, k.fx, k.fy, k.cx, k.cy) == (W, H, 60.0, 60.0, 31.5, 23.5)  # the colour stream's
    assert frame.color.shape == (H, W, 3) and frame.color.dtype == np.uint8
    np.testing.assert_array_equal(frame.color, color)
    assert frame.depth_m.shape == (H, W) and frame.depth_m.dtype == np.float32
    assert frame.depth_m[2, 2] == pytest.approx(1.0, abs=1e-6)  # 1000 raw × depth units 0.001
    np.testing.assert_allclose(frame.T_base_camera, T_BASE_CAMERA)


def test_known_pixels_deproject_to_known_points(software_camera):
    depth, color = _scene()
    software_camera.inject(depth, color)
    frame = RealSenseCamera(software_camera.syncer, T_BASE_CAMERA).capture()
    k = frame.intrinsics

    # The table: a fronto-parallel plane 1 m away stays 1 m away after the sideways depth→colour shift,
    # so every colour pixel deprojects exactly, and lands on the base frame's z = 0 plane.
    for u, v in ((3, 4), (60, 5), (5, 44), (58, 40)):
        p = k.deproject(u, v, float(frame.depth_m[v, u]))
        np.testing.assert_allclose(p, [(u - 31.5) / 60.0, (v - 23.5) / 60.0, 1.0], atol=1e-6)
        p_base = (frame.T_base_camera @ np.append(p, 1.0))[:3]
        np.testing.assert_allclose(p_base, [0.4 + p[0], -p[1], 0.0], atol=1e-6)

    # The box top: depth pixel (32, 24) sees the point (0, 0, 0.5) of the depth camera, which is
    # (0.05, 0, 0.5) in the colour camera, i.e. colour pixel (31.5 + 60·0.05/0.5, 23.5) = (37.5, 23.5).
    expected_cam = np.array([BASELINE_M, 0.0, 0.5])
    u, v = 37, 23
    assert frame.depth_m[v, u] == pytest.approx(0.5, abs=1e-6)
    p = k.deproject(u, v, float(frame.depth_m[v, u]))
    np.testing.assert_allclose(p, expected_cam, atol=0.5 / 60.0)  # within a pixel at 0.5 m
    p_base = (frame.T_base_camera @ np.append(p, 1.0))[:3]
    np.testing.assert_allclose(p_base, [0.4 + BASELINE_M, 0.0, 0.5], atol=0.5 / 60.0)

    # Alignment moved the box by its disparity: its left edge (depth pixel 26) is at colour
    # u = fx_c·(x_d + b)/z + cx_c ≈ 30.3, not 26; the table it uncovers has no depth (0 m) there.
    x_edge_d = (26 - 32) / 50.0 * 0.5
    u_edge = 60.0 * (x_edge_d + BASELINE_M) / 0.5 + 31.5
    row = frame.depth_m[24]
    first_box_pixel = int(np.argmax(np.isclose(row, 0.5)))
    assert abs(first_box_pixel - u_edge) <= 1.0, (first_box_pixel, u_edge)
    assert row[28] == 0.0 and row[24] == pytest.approx(1.0)


def test_depth_units_come_from_the_device():
    cam = SoftwareCamera(depth_units=0.0001)
    try:
        _, color = _scene()
        cam.inject(np.full((H, W), 10000, np.uint16), color)  # 1 m in 0.1 mm units (10 m if read as mm)
        frame = RealSenseCamera(cam.syncer, T_BASE_CAMERA).capture()
        assert frame.depth_m[2, 2] == pytest.approx(1.0, abs=1e-6)
    finally:
        cam.close()


def test_stamp_uses_the_device_time_on_the_given_clock(software_camera):
    depth, color = _scene()
    captured_ms = software_camera.next_stamp_ms  # host wall time of the injected frame, in the past
    software_camera.inject(depth, color)
    frame = RealSenseCamera(software_camera.syncer, T_BASE_CAMERA, clock=lambda: 100.0).capture()
    age = time.time() - captured_ms / 1000.0
    assert 0.5 < age < 2.0
    assert frame.stamp == pytest.approx(100.0 - age, abs=0.05)  # on the given clock, back-dated by its age


def test_capture_times_out_with_a_clear_error(software_camera):
    camera = RealSenseCamera(software_camera.syncer, T_BASE_CAMERA, timeout_ms=150)
    with pytest.raises(RealSenseError, match="within 150 ms"):
        camera.capture()


def test_open_without_a_camera_says_so(tmp_path):
    if list_devices():
        pytest.skip("a RealSense camera is connected")
    calibration = tmp_path / "calibration.json"
    calibration.write_text(json.dumps({"T_base_camera": T_BASE_CAMERA.tolist()}))
    with pytest.raises(RealSenseError, match="no RealSense camera connected"):
        RealSenseCamera.open(calibration)


# ---- calibration file -------------------------------------------------------------------------------


def test_calibration_matrix_and_quaternion_forms(tmp_path):
    matrix = tmp_path / "m.json"
    matrix.write_text(json.dumps({"T_base_camera": T_BASE_CAMERA.tolist()}))
    np.testing.assert_allclose(load_calibration(matrix), T_BASE_CAMERA)
    pose = Pose.from_matrix(T_BASE_CAMERA)
    quat = tmp_path / "q.json"
    quat.write_text(json.dumps({"position_m": pose.position.tolist(), "quaternion_xyzw": pose.quaternion.tolist()}))
    np.testing.assert_allclose(load_calibration(quat), T_BASE_CAMERA, atol=1e-12)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "calibration file not found"),
        ('{"T_base_camera": [[1, 0, 0, 0],\n [0, 1, 0, 0] [0, 0, 1, 0]]}', r"m\.json:2:\d+: invalid JSON"),
        ('{"T_base_camera": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}', r"'T_base_camera': expected shape \[4, 4\]"),
        ('{"T_base_camera": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}', "not a rotation"),
        ('{"T_base_camera": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]}', "last row"),
        ('{"T_base_camera": [[1, 0, 0, "x"], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}', "expected numbers"),
        ('{"position_m": [0, 0, 1]}', "'quaternion_xyzw' is missing"),
        ('{"position_m": [0, 0, 1], "quaternion_xyzw": [0, 0, 0, 2]}', "unit quaternion"),
        ('{"pose": 1}', "expected field 'T_base_camera'"),
    ],
)
def test_calibration_errors_name_file_and_field(tmp_path, content, message):
    path = tmp_path / "m.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(CalibrationError, match=message) as info:
        load_calibration(path)
    assert str(path) in str(info.value)
