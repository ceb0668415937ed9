"""Builders of Foxglove's well-known protobuf messages from our own types.

Each function takes plain data (numpy arrays, `robot.types`, `perception.types`) and returns a
`foxglove_schemas_protobuf` message, so Foxglove's image, 3D, plot and log panels open the log
with no configuration. Nothing here writes to a file; see writer.py.

Depth: `depth_image` writes either "16UC1" (unsigned millimetres, 0 = no reading; half the size of
float and exact to 1 mm, the default) or "32FC1" (float metres, lossless), optionally downsampled
by an integer factor (nearest pixel, so no invented depths at edges).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import cv2
import numpy as np
from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.CylinderPrimitive_pb2 import CylinderPrimitive
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.ImageAnnotations_pb2 import ImageAnnotations
from foxglove_schemas_protobuf.JointState_pb2 import JointState as FoxgloveJointState
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.Point2_pb2 import Point2
from foxglove_schemas_protobuf.Point3_pb2 import Point3
from foxglove_schemas_protobuf.PointsAnnotation_pb2 import PointsAnnotation
from foxglove_schemas_protobuf.Pose_pb2 import Pose as FoxglovePose
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.SpherePrimitive_pb2 import SpherePrimitive
from foxglove_schemas_protobuf.TextAnnotation_pb2 import TextAnnotation
from foxglove_schemas_protobuf.TextPrimitive_pb2 import TextPrimitive
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp

from executive.runlog.topics import FRAME_BASE, FRAME_CAMERA, FRAME_END_EFFECTOR
from perception.types import Detection, GraspRect
from robot.types import Intrinsics, Pose

# RGBA in [0, 1]; render.py draws the exported PNGs with the same colours.
COLOURS: dict[str, tuple[float, float, float, float]] = {
    "box": (1.0, 0.85, 0.1, 1.0),  # detections: yellow
    "target": (0.1, 0.9, 0.2, 1.0),  # the chosen target: green
    "grasp": (0.2, 0.5, 1.0, 1.0),  # grasp rectangles: blue
    "chosen_grasp": (1.0, 0.2, 0.2, 1.0),  # the chosen grasp: red
    "text_background": (0.0, 0.0, 0.0, 0.6),
    "trajectory": (1.0, 0.45, 0.0, 1.0),
    "object": (0.6, 0.6, 0.6, 1.0),
}

DEPTH_ENCODINGS = ("16UC1", "32FC1")
LOG_LEVELS = {"debug": Log.DEBUG, "info": Log.INFO, "warning": Log.WARNING, "warn": Log.WARNING,
              "error": Log.ERROR, "fatal": Log.FATAL, "critical": Log.FATAL}


def timestamp(stamp_ns: int) -> Timestamp:
    ts = Timestamp()
    ts.FromNanoseconds(int(stamp_ns))
    return ts


def color(rgba: Sequence[float]) -> Color:
    r, g, b, *a = (float(c) for c in rgba)
    return Color(r=r, g=g, b=b, a=a[0] if a else 1.0)


def pose_message(T: np.ndarray) -> FoxglovePose:
    """A 4×4 transform → foxglove.Pose (position + unit quaternion x, y, z, w)."""
    p = Pose.from_matrix(np.asarray(T, dtype=np.float64))
    x, y, z = (float(v) for v in p.position)
    qx, qy, qz, qw = (float(v) for v in p.quaternion)
    return FoxglovePose(position=Vector3(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


# --- camera ---------------------------------------------------------------------------------------


def compressed_image(stamp_ns: int, rgb: np.ndarray, *, fmt: str = "jpeg", jpeg_quality: int = 90,
                     frame_id: str = FRAME_CAMERA) -> CompressedImage:
    """An (H, W, 3) uint8 RGB image → foxglove.CompressedImage, JPEG (small) or PNG (lossless)."""
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"colour image must be (H, W, 3), got {rgb.shape}")
    bgr = cv2.cvtColor(np.ascontiguousarray(rgb, dtype=np.uint8), cv2.COLOR_RGB2BGR)
    if fmt == "jpeg":
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
    elif fmt == "png":
        ok, buf = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    else:
        raise ValueError(f"colour format must be 'jpeg' or 'png', got {fmt!r}")
    if not ok:
        raise ValueError(f"OpenCV could not encode a {rgb.shape} image as {fmt}")
    return CompressedImage(timestamp=timestamp(stamp_ns), frame_id=frame_id, data=buf.tobytes(), format=fmt)


def depth_image(stamp_ns: int, depth_m: np.ndarray, *, encoding: str = "16UC1", downsample: int = 1,
                frame_id: str = FRAME_CAMERA) -> RawImage:
    """(H, W) float metres → foxglove.RawImage in 16UC1 millimetres or 32FC1 metres (see module doc)."""
    if depth_m.ndim != 2:
        raise ValueError(f"depth must be (H, W), got {depth_m.shape}")
    if downsample < 1:
        raise ValueError(f"depth downsample must be a positive integer, got {downsample}")
    d = np.asarray(depth_m, dtype=np.float32)[::downsample, ::downsample]
    if encoding == "16UC1":
        mm = np.where(np.isfinite(d) & (d > 0), np.rint(d * 1000.0), 0.0)
        data = np.clip(mm, 0, 65535).astype("<u2")
        step = d.shape[1] * 2
    elif encoding == "32FC1":
        data = d.astype("<f4")  # exact, NaN kept
        step = d.shape[1] * 4
    else:
        raise ValueError(f"depth encoding must be one of {DEPTH_ENCODINGS}, got {encoding!r}")
    return RawImage(timestamp=timestamp(stamp_ns), frame_id=frame_id, width=d.shape[1], height=d.shape[0],
                    encoding=encoding, step=step, data=np.ascontiguousarray(data).tobytes())


def decode_depth(msg: Any) -> np.ndarray:
    """foxglove.RawImage (16UC1 mm or 32FC1 m) → (H, W) float32 metres (16UC1: 0 where there was no reading)."""
    if msg.encoding == "16UC1":
        a = np.frombuffer(msg.data, dtype="<u2").reshape(msg.height, msg.step // 2)[:, : msg.width]
        return a.astype(np.float32) / 1000.0
    if msg.encoding == "32FC1":
        return np.frombuffer(msg.data, dtype="<f4").reshape(msg.height, msg.step // 4)[:, : msg.width].copy()
    raise ValueError(f"depth image encoding {msg.encoding!r} is not one of {DEPTH_ENCODINGS}")


def decode_color(msg: Any) -> np.ndarray:
    """foxglove.CompressedImage (jpeg/png) → (H, W, 3) uint8 RGB."""
    bgr = cv2.imdecode(np.frombuffer(msg.data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"compressed image ({msg.format}, {len(msg.data)} bytes) does not decode")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def camera_calibration(stamp_ns: int, intrinsics: Intrinsics, *, frame_id: str = FRAME_CAMERA) -> CameraCalibration:
    """Pinhole intrinsics → foxglove.CameraCalibration (no distortion, identity rectification)."""
    k = intrinsics
    return CameraCalibration(
        timestamp=timestamp(stamp_ns), frame_id=frame_id, width=int(k.width), height=int(k.height),
        distortion_model="plumb_bob", D=[0.0] * 5,
        K=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P=[k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    )


def intrinsics_from_calibration(msg: Any) -> Intrinsics:
    return Intrinsics(int(msg.width), int(msg.height), msg.K[0], msg.K[4], msg.K[2], msg.K[5])


# --- perception overlay ---------------------------------------------------------------------------


def _loop(stamp: Timestamp, pts: Iterable[Sequence[float]], rgba: Sequence[float],
          thickness: float) -> PointsAnnotation:
    return PointsAnnotation(timestamp=stamp, type=PointsAnnotation.LINE_LOOP,
                            points=[Point2(x=float(x), y=float(y)) for x, y in pts],
                            outline_color=color(rgba), thickness=thickness)


def image_annotations(stamp_ns: int, detections: Sequence[Detection], grasps: Sequence[GraspRect],
                      object_ids: Sequence[int], target_id: int | None, chosen_grasp: int | None) -> ImageAnnotations:
    """Boxes with "id label score" texts, grasp rectangles as closed polygons; target and chosen grasp highlighted."""
    stamp = timestamp(stamp_ns)
    out = ImageAnnotations(timestamp=stamp)
    for det, oid in zip(detections, object_ids, strict=True):
        x1, y1, x2, y2 = det.box_xyxy
        is_target = target_id is not None and oid == target_id
        rgba = COLOURS["target"] if is_target else COLOURS["box"]
        out.points.append(_loop(stamp, [(x1, y1), (x2, y1), (x2, y2), (x1, y2)], rgba, 4.0 if is_target else 2.0))
        text = f"{oid} {det.label} {det.score:.2f}" + (" TARGET" if is_target else "")
        out.texts.append(TextAnnotation(timestamp=stamp, position=Point2(x=float(x1), y=float(y1)), text=text,
                                        font_size=14.0, text_color=color(rgba),
                                        background_color=color(COLOURS["text_background"])))
    for i, g in enumerate(grasps):
        chosen = chosen_grasp is not None and i == chosen_grasp
        rgba = COLOURS["chosen_grasp"] if chosen else COLOURS["grasp"]
        out.points.append(_loop(stamp, g.corners().tolist(), rgba, 3.0 if chosen else 1.0))
    return out


# --- robot ----------------------------------------------------------------------------------------


def joint_states(stamp_ns: int, names: Sequence[str], position: Sequence[float],
                 velocity: Sequence[float] | None = None) -> JointStates:
    """foxglove.JointStates: one entry per joint, so Plot panels address `.joints[:]{name=="j1"}.position`."""
    if len(names) != len(position) or (velocity is not None and len(velocity) != len(position)):
        raise ValueError(f"joint_state: {len(names)} names, {len(position)} positions, "
                         f"{None if velocity is None else len(velocity)} velocities")
    joints = []
    for i, n in enumerate(names):
        j = FoxgloveJointState(name=str(n), position=float(position[i]))
        if velocity is not None:
            j.velocity = float(velocity[i])
        joints.append(j)
    return JointStates(timestamp=timestamp(stamp_ns), joints=joints)


def frame_transform(stamp_ns: int, parent: str, child: str, T: np.ndarray) -> FrameTransform:
    p = pose_message(T)
    return FrameTransform(timestamp=timestamp(stamp_ns), parent_frame_id=parent, child_frame_id=child,
                          translation=p.position, rotation=p.orientation)


def frame_transforms(stamp_ns: int, T_base_camera: np.ndarray | None, T_base_ee: np.ndarray | None) -> FrameTransforms:
    out = FrameTransforms()
    if T_base_camera is not None:
        out.transforms.append(frame_transform(stamp_ns, FRAME_BASE, FRAME_CAMERA, T_base_camera))
    if T_base_ee is not None:
        out.transforms.append(frame_transform(stamp_ns, FRAME_BASE, FRAME_END_EFFECTOR, T_base_ee))
    return out


# --- 3-D scene ------------------------------------------------------------------------------------

TRAJECTORY_ENTITY = "planned_trajectory"
SHAPES = ("box", "cylinder", "sphere")


def trajectory_update(stamp_ns: int, ee_points: np.ndarray, *, frame_id: str = FRAME_BASE) -> SceneUpdate:
    """The planned end-effector path (N, 3) as a line strip; an empty path deletes the previous one."""
    stamp = timestamp(stamp_ns)
    pts = np.asarray(ee_points, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        return SceneUpdate(deletions=[SceneEntityDeletion(timestamp=stamp, type=SceneEntityDeletion.MATCHING_ID,
                                                          id=TRAJECTORY_ENTITY)])
    line = LinePrimitive(type=LinePrimitive.LINE_STRIP, pose=pose_message(np.eye(4)), thickness=0.005,
                         scale_invariant=False, color=color(COLOURS["trajectory"]),
                         points=[Point3(x=float(x), y=float(y), z=float(z)) for x, y, z in pts])
    entity = SceneEntity(timestamp=stamp, frame_id=frame_id, id=TRAJECTORY_ENTITY, lines=[line])
    return SceneUpdate(entities=[entity])


def scene_object_entity(stamp_ns: int, obj: Mapping[str, Any], *, frame_id: str = FRAME_BASE) -> SceneEntity:
    """One object dict → a SceneEntity with a cube, cylinder or sphere and a label.

    Keys: `id` (str|int), `shape` ("box"|"cylinder"|"sphere"), `size` (3 metres: box extents;
    cylinder diameter, diameter, height; sphere diameters), a pose as `T` (4×4) or `position`
    (3,) + optional `orientation` (x, y, z, w), optional `color` (r, g, b[, a] in [0, 1]) and `label`.
    """
    for key in ("id", "shape", "size"):
        if key not in obj:
            raise ValueError(f"scene object {obj!r} has no {key!r}")
    shape = obj["shape"]
    if shape not in SHAPES:
        raise ValueError(f"scene object {obj['id']}: shape must be one of {SHAPES}, got {shape!r}")
    if "T" in obj:
        T = np.asarray(obj["T"], dtype=np.float64)
    else:
        T = Pose(np.asarray(obj["position"], dtype=np.float64),
                 np.asarray(obj.get("orientation", (0.0, 0.0, 0.0, 1.0)), dtype=np.float64)).matrix()
    pose = pose_message(T)
    sx, sy, sz = (float(v) for v in obj["size"])
    size = Vector3(x=sx, y=sy, z=sz)
    rgba = color(obj.get("color", COLOURS["object"]))
    entity = SceneEntity(timestamp=timestamp(stamp_ns), frame_id=frame_id, id=str(obj["id"]))
    if shape == "box":
        entity.cubes.append(CubePrimitive(pose=pose, size=size, color=rgba))
    elif shape == "cylinder":
        entity.cylinders.append(CylinderPrimitive(pose=pose, size=size, bottom_scale=1.0, top_scale=1.0, color=rgba))
    else:
        entity.spheres.append(SpherePrimitive(pose=pose, size=size, color=rgba))
    label = obj.get("label")
    if label:
        above = T.copy()
        above[2, 3] += sz / 2 + 0.02
        entity.texts.append(TextPrimitive(pose=pose_message(above), billboard=True, font_size=14.0,
                                          scale_invariant=True, color=color((1, 1, 1, 1)), text=str(label)))
    return entity


def scene_update(stamp_ns: int, objects: Sequence[Mapping[str, Any]], removed_ids: Iterable[str] = (),
                 *, frame_id: str = FRAME_BASE) -> SceneUpdate:
    """All current objects, plus deletions of those no longer in the scene (a picked object vanishes)."""
    stamp = timestamp(stamp_ns)
    return SceneUpdate(
        deletions=[SceneEntityDeletion(timestamp=stamp, type=SceneEntityDeletion.MATCHING_ID, id=i)
                   for i in removed_ids],
        entities=[scene_object_entity(stamp_ns, o, frame_id=frame_id) for o in objects],
    )


# --- log lines ------------------------------------------------------------------------------------


def log_level(level: str | int) -> int:
    if isinstance(level, int):
        if level not in Log.Level.values():
            raise ValueError(f"log level {level} is not a foxglove.Log level {sorted(Log.Level.values())}")
        return level
    try:
        return LOG_LEVELS[level.lower()]
    except KeyError:
        raise ValueError(f"log level must be one of {sorted(LOG_LEVELS)}, got {level!r}") from None


def log_line(stamp_ns: int, level: str | int, text: str, *, name: str = "executive") -> Log:
    return Log(timestamp=timestamp(stamp_ns), level=log_level(level), message=str(text), name=name)

