"""The camera's pose in the base frame: a right-handed OpenCV frame looking at its target, worked out once per
eye and target (the run loop asks for it every tick) and handed out as a copy."""

from dataclasses import replace

import numpy as np

from twin.camera import CameraModel


def test_the_pose_looks_at_the_target_with_image_x_level():
    cam = CameraModel(eye=(0.1, -0.9, 0.5), target=(0.0, -0.45, 0.0))
    t = cam.T_base_camera()
    forward = np.subtract(cam.target, cam.eye) / np.linalg.norm(np.subtract(cam.target, cam.eye))
    np.testing.assert_allclose(t[:3, 2], forward, atol=1e-12)
    np.testing.assert_allclose(t[:3, 3], cam.eye, atol=1e-12)
    assert abs(t[2, 0]) < 1e-12  # image x is level
    np.testing.assert_allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(t[:3, :3]) > 0


def test_a_caller_changing_the_pose_it_got_does_not_change_the_next_one():
    cam = CameraModel()
    first = cam.T_base_camera()
    first[:3, 3] = 99.0
    assert np.all(cam.T_base_camera()[:3, 3] == np.asarray(cam.eye, float))


def test_a_camera_moved_to_another_eye_gets_its_own_pose():
    cam = CameraModel()
    moved = replace(cam, eye=(0.2, -0.8, 0.6))
    assert not np.allclose(cam.T_base_camera(), moved.T_base_camera())
    np.testing.assert_allclose(moved.T_base_camera()[:3, 3], (0.2, -0.8, 0.6))
    cam.eye = (0.2, -0.8, 0.6)  # a field set in place: the pose follows it too
    np.testing.assert_allclose(cam.T_base_camera(), moved.T_base_camera())
