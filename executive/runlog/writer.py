"""RunLogger: one MCAP file per run, every tick in it, readable after a crash.

The logger takes plain data (dicts, numpy arrays, the contract types) and knows nothing about
py_trees; the runtime turns its tree into node dicts (see timeline.py for the keys).

Layout of the file:
- MCAP metadata records first, written outside chunks so they survive anything: the caller's
  sections (tree file text, configuration, seeds, weight hashes, …) and `environment`
  (package versions, git revision) unless the caller gave one.
- Every schema and channel of topics.TOPICS, registered up front, then a `/run/status` "start"
  message, flushed at once: the first chunk defines every channel, so any later chunk that
  survives a crash can be decoded on its own.
- Messages in zstd chunks. A chunk is closed and written (`mcap.Writer.flush`) at least every
  `flush_interval_s` of wall time (checked on every write and by a small background thread, so
  a run blocked in a long inference is still on disk) and whenever the root status changes.
- `close(final_status)` writes the final `/run/status`, a `result` metadata record and the
  summary; the context manager does that on exceptions too (status "ERROR: …" or "INTERRUPTED").
  Stopping the arm first is the caller's job: do it before the `with` block exits.

Tick attribution: records written after `tick(n - 1)` and before `tick(n)` belong to tick n (the
runtime ticks the tree, whose nodes decide and perceive, then logs the snapshot). Set
`logger.current_tick` to override.
"""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import io
import json
import platform
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_protobuf.schema import register_schema as register_protobuf_schema

from executive.runlog import foxglove as fx
from executive.runlog import json_messages as jm
from executive.runlog import topics as T
from executive.runlog.summarise import summarise, to_jsonable
from executive.runlog.timeline import tree_tip
from perception.types import Detection, GraspRect
from robot.types import RGBDFrame

LIBRARY = "secure-unstacking-executive runlog"
# The Foxglove protobuf class of each protobuf schema name in topics.py.
_PROTOBUF_CLASSES = {
    "foxglove.CompressedImage": fx.CompressedImage,
    "foxglove.RawImage": fx.RawImage,
    "foxglove.CameraCalibration": fx.CameraCalibration,
    "foxglove.ImageAnnotations": fx.ImageAnnotations,
    "foxglove.JointStates": fx.JointStates,
    "foxglove.FrameTransforms": fx.FrameTransforms,
    "foxglove.SceneUpdate": fx.SceneUpdate,
    "foxglove.Log": fx.Log,
}
_PACKAGES = (
    "secure-unstacking-executive", "numpy", "torch", "py-trees", "pybullet", "ruckig", "opencv-python-headless",
    "scipy", "safetensors", "mcap", "mcap-protobuf-support", "foxglove-schemas-protobuf", "protobuf",
    "pyrealsense2",
)
STATUSES = ("SUCCESS", "FAILURE", "RUNNING", "INVALID", "IDLE", "SKIPPED")


def default_log_path(runs_dir: str | Path = "runs", now: _dt.datetime | None = None) -> Path:
    """runs/run-YYYYmmdd-HHMMSS.mcap (local time), the default of `executive run --log`."""
    now = now or _dt.datetime.now()
    return Path(runs_dir) / f"run-{now:%Y%m%d-%H%M%S}.mcap"


def _git(args: list[str], cwd: Path) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def _cpu_model() -> str:
    """The processor's model name (Linux's /proc/cpuinfo; else what `platform` says): floating-point results, and
    so a seeded run's decisions, can differ from one processor to another under the same packages."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def collect_environment_metadata() -> dict[str, str]:
    """Python, platform, processor, package versions ("absent" when not installed) and the git revision
    of this checkout ("unknown" outside git; `git_dirty` says whether tracked files changed)."""
    out = {"python": sys.version.split()[0], "platform": platform.platform(), "cpu": _cpu_model()}
    for name in _PACKAGES:
        try:
            out[f"package.{name}"] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[f"package.{name}"] = "absent"
    root = Path(__file__).resolve().parents[2]
    revision = _git(["rev-parse", "HEAD"], root)
    out["git_revision"] = revision or "unknown"
    if revision:
        status = _git(["status", "--porcelain", "--untracked-files=no"], root)
        out["git_dirty"] = "unknown" if status is None else ("true" if status else "false")
    return out


def _metadata_section(name: str, section: Any) -> dict[str, str]:
    """MCAP metadata is str → str: strings stay, everything else is stored as JSON text."""
    if isinstance(section, str):
        return {"text": section}
    if not isinstance(section, Mapping):
        raise TypeError(f"metadata section {name!r} must be a mapping or a string, got {type(section).__name__}")
    return {str(k): v if isinstance(v, str) else json.dumps(to_jsonable(v), separators=(",", ":"))
            for k, v in section.items()}


def _stamp(stamp_ns: Any) -> int:
    s = int(stamp_ns)
    if s < 0:
        raise ValueError(f"stamp_ns must be ≥ 0, got {stamp_ns}")
    return s


def _node(n: Mapping[str, Any]) -> dict[str, Any]:
    try:
        out = {"uid": int(n["uid"]), "parent_uid": None if n.get("parent_uid") is None else int(n["parent_uid"]),
               "name": str(n["name"]), "node_id": str(n.get("node_id") or n["name"]), "status": str(n["status"]),
               "message": str(n.get("message") or ""), "duration_s": to_jsonable(float(n.get("duration_s", 0.0)))}
    except KeyError as e:
        raise ValueError(f"tick node {dict(n)!r} has no {e.args[0]!r}") from None
    for k, v in n.items():
        if k not in out:
            out[str(k)] = summarise(v)
    return out


def _blackboard_entry(e: Mapping[str, Any]) -> dict[str, Any]:
    access = e.get("access", "write")
    if access not in ("read", "write"):
        raise ValueError(f"blackboard entry {e.get('key')!r}: access must be 'read' or 'write', got {access!r}")
    out = {"key": str(e["key"]), "access": access, "value": summarise(e.get("value"))}
    if e.get("client"):
        out["client"] = str(e["client"])
    return out


class RunLogger:
    """Writes one run to an MCAP file; see the module docstring for what goes where.

    depth_encoding "16UC1" (millimetres, default) or "32FC1" (metres, exact); depth_downsample an
    integer factor; color_format "jpeg" (default, quality jpeg_quality) or "png" (lossless).
    """

    def __init__(
        self,
        path: str | Path,
        metadata: Mapping[str, Any] | None = None,
        *,
        depth_encoding: str = "16UC1",
        depth_downsample: int = 1,
        color_format: str = "jpeg",
        jpeg_quality: int = 90,
        chunk_size: int = 1024 * 1024,
        flush_interval_s: float = 1.0,
        background_flush: bool = True,
    ) -> None:
        if depth_encoding not in fx.DEPTH_ENCODINGS:
            raise ValueError(f"depth_encoding must be one of {fx.DEPTH_ENCODINGS}, got {depth_encoding!r}")
        if color_format not in ("jpeg", "png"):
            raise ValueError(f"color_format must be 'jpeg' or 'png', got {color_format!r}")
        if int(depth_downsample) < 1:
            raise ValueError(f"depth_downsample must be a positive integer, got {depth_downsample}")
        sections = {name: _metadata_section(name, s) for name, s in (metadata or {}).items()}
        if "environment" not in sections:
            sections["environment"] = collect_environment_metadata()

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.depth_encoding = depth_encoding
        self.depth_downsample = int(depth_downsample)
        self.color_format = color_format
        self.jpeg_quality = int(jpeg_quality)
        self.flush_interval_s = float(flush_interval_s)
        self.current_tick = 0
        self.ticks_written = 0
        self.last_tick: int | None = None
        self.closed = False
        self._root_status: str | None = None
        self._perception_seq = 0
        self._scene_ids: set[str] = set()
        self._last_stamp_ns = 0

        self._file: io.BufferedWriter = open(self.path, "wb")  # closed in close()
        self._mcap = McapWriter(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._mcap.start(profile="", library=LIBRARY)
        for name, section in sections.items():
            self._mcap.add_metadata(name, section)
        self._channels: dict[str, int] = {}
        for topic in T.TOPICS:
            self._channels[topic.name] = self._register(topic)

        self._lock = threading.Lock()
        self._dirty = False
        self._last_flush = time.monotonic()
        self._write_json(T.RUN_STATUS, 0, {"event": "start", "status": "STARTED", "ticks": 0, "last_tick": None,
                                           "wall_time_ns": time.time_ns()})
        self.flush()
        self._stop = threading.Event()
        self._flusher: threading.Thread | None = None
        if background_flush:
            self._flusher = threading.Thread(target=self._flush_periodically, name="runlog-flush", daemon=True)
            self._flusher.start()

    # --- plumbing ---------------------------------------------------------------------------------

    def _register(self, topic: T.Topic) -> int:
        if topic.encoding == "protobuf":
            schema_id = register_protobuf_schema(self._mcap, _PROTOBUF_CLASSES[topic.schema])
            encoding = MessageEncoding.Protobuf
        else:
            schema_id = self._mcap.register_schema(topic.schema, SchemaEncoding.JSONSchema,
                                                   jm.schema_bytes(topic.schema))
            encoding = MessageEncoding.JSON
        return self._mcap.register_channel(topic.name, encoding, schema_id, metadata={"description": topic.description})

    def _write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        if self.closed:
            raise RuntimeError(f"run log {self.path} is closed")
        with self._lock:
            self._mcap.add_message(self._channels[topic], stamp_ns, data, stamp_ns)
            self._dirty = True
            self._last_stamp_ns = max(self._last_stamp_ns, stamp_ns)
            if time.monotonic() - self._last_flush >= self.flush_interval_s:
                self._flush_locked()

    def _write_proto(self, topic: str, stamp_ns: int, message: Any) -> None:
        self._write(topic, stamp_ns, message.SerializeToString())

    def _write_json(self, topic: str, stamp_ns: int, message: Mapping[str, Any]) -> None:
        self._write(topic, stamp_ns, jm.encode(message))

    def _flush_locked(self) -> None:
        self._mcap.flush()
        self._dirty = False
        self._last_flush = time.monotonic()

    def flush(self) -> None:
        """Close the current chunk and push it to the file: what is written so far survives a kill."""
        with self._lock:
            if not self.closed:
                self._flush_locked()

    def _flush_periodically(self) -> None:
        period = max(0.05, self.flush_interval_s / 4)
        while not self._stop.wait(period):
            with self._lock:
                if self.closed:
                    return
                if self._dirty and time.monotonic() - self._last_flush >= self.flush_interval_s:
                    self._flush_locked()

    def _tick_of(self, tick: int | None) -> int:
        return self.current_tick if tick is None else int(tick)

    # --- the tree ---------------------------------------------------------------------------------

    def tick(self, tick_index: int, stamp_ns: int, nodes: Sequence[Mapping[str, Any]],
             blackboard: Sequence[Mapping[str, Any]], root_status: str) -> None:
        """One tree tick: the visited nodes (dicts with uid, parent_uid, name, node_id, status, message,
        duration_s; extra keys kept, summarised) and the blackboard entries (key, access "read"|"write",
        value, optional client). Flushes when the root status changed."""
        stamp_ns = _stamp(stamp_ns)
        tick_index = int(tick_index)
        snapshot_nodes = [_node(n) for n in nodes]
        root_status = str(root_status)
        self._write_json(T.TICK, stamp_ns, {"tick": tick_index, "time_s": stamp_ns / 1e9, "root_status": root_status,
                                            "tip": tree_tip(snapshot_nodes), "nodes": snapshot_nodes})
        if blackboard:
            self._write_json(T.BLACKBOARD, stamp_ns,
                             {"tick": tick_index, "entries": [_blackboard_entry(e) for e in blackboard]})
        self.ticks_written += 1
        self.last_tick = tick_index
        self.current_tick = tick_index + 1
        if root_status != self._root_status:
            self._root_status = root_status
            self.flush()

    def decision(self, stamp_ns: int, kind: str, chosen: Any, candidates: Sequence[Any], scores: Sequence[Any],
                 reasons: Any, *, tick: int | None = None) -> None:
        """A decision (e.g. kind "target" or "grasp"): the chosen option, every candidate with its
        score, and the reasons (a string, a list, or a dict per candidate). Logged exactly."""
        self._write_json(T.DECISION, _stamp(stamp_ns), {
            "tick": self._tick_of(tick), "kind": str(kind), "chosen": to_jsonable(chosen),
            "candidates": to_jsonable(list(candidates)), "scores": to_jsonable(list(scores)),
            "reasons": to_jsonable(reasons)})

    # --- perception -------------------------------------------------------------------------------

    def perception(self, stamp_ns: int, frame: RGBDFrame | None, detections: Sequence[Detection],
                   grasps: Sequence[GraspRect], adjacency: np.ndarray | None, object_ids: Sequence[int] | None,
                   target_id: int | None, *, chosen_grasp: int | None = None, tick: int | None = None) -> None:
        """One perception: the frame's images and calibration, the overlay, the exact results
        (detections, grasps, ids, target, chosen grasp index) and the adjacency matrix when given.
        object_ids default to each detection's object_id (or its index when that is −1)."""
        stamp_ns = _stamp(stamp_ns)
        tick_index = self._tick_of(tick)
        if object_ids is None:
            object_ids = [d.object_id if d.object_id >= 0 else i for i, d in enumerate(detections)]
        object_ids = [int(i) for i in object_ids]
        if len(object_ids) != len(detections):
            raise ValueError(f"perception: {len(object_ids)} object ids for {len(detections)} detections")
        if adjacency is not None:
            adjacency = np.asarray(adjacency, dtype=np.float64)
            if adjacency.shape != (len(object_ids), len(object_ids)):
                raise ValueError(f"perception: adjacency {adjacency.shape} does not match {len(object_ids)} objects")
        seq = self._perception_seq
        self._perception_seq += 1
        if frame is not None:
            self._write_proto(T.COLOR_IMAGE, stamp_ns, fx.compressed_image(
                stamp_ns, frame.color, fmt=self.color_format, jpeg_quality=self.jpeg_quality))
            self._write_proto(T.COLOR_CALIBRATION, stamp_ns, fx.camera_calibration(stamp_ns, frame.intrinsics))
            depth = fx.depth_image(stamp_ns, frame.depth_m, encoding=self.depth_encoding,
                                   downsample=self.depth_downsample)
            self._write_proto(T.DEPTH_IMAGE, stamp_ns, depth)
            self._write_proto(T.DEPTH_CALIBRATION, stamp_ns,
                              fx.camera_calibration(stamp_ns, frame.intrinsics.scaled(depth.width, depth.height)))
            self._write_proto(T.TF, stamp_ns, fx.frame_transforms(stamp_ns, frame.T_base_camera, None))
        self._write_proto(T.ANNOTATIONS, stamp_ns, fx.image_annotations(
            stamp_ns, detections, grasps, object_ids, target_id, chosen_grasp))
        self._write_json(T.DETECTIONS, stamp_ns, jm.perception_message(
            seq, tick_index, frame.stamp if frame is not None else stamp_ns / 1e9,
            frame.intrinsics if frame is not None else None, frame.T_base_camera if frame is not None else None,
            detections, grasps, object_ids, target_id, chosen_grasp))
        if adjacency is not None:
            self._write_json(T.ADJACENCY, stamp_ns, {
                "seq": seq, "tick": tick_index, "object_ids": object_ids, "labels": [str(d.label) for d in detections],
                "matrix": to_jsonable(adjacency)})

    # --- the robot --------------------------------------------------------------------------------

    def joint_state(self, stamp_ns: int, names: Sequence[str], position: Sequence[float],
                    velocity: Sequence[float] | None = None) -> None:
        stamp_ns = _stamp(stamp_ns)
        self._write_proto(T.JOINT_STATES, stamp_ns, fx.joint_states(stamp_ns, names, position, velocity))

    def gripper(self, stamp_ns: int, positions: Sequence[float], holding: bool) -> None:
        self._write_json(T.GRIPPER, _stamp(stamp_ns), {"positions": to_jsonable([float(p) for p in positions]),
                                                       "holding": bool(holding)})

    def transforms(self, stamp_ns: int, T_base_camera: np.ndarray | None = None,
                   T_base_ee: np.ndarray | None = None) -> None:
        stamp_ns = _stamp(stamp_ns)
        self._write_proto(T.TF, stamp_ns, fx.frame_transforms(stamp_ns, T_base_camera, T_base_ee))

    def trajectory(self, stamp_ns: int, ee_points: np.ndarray) -> None:
        """The planned end-effector path (N, 3) in the base frame; an empty array clears it."""
        stamp_ns = _stamp(stamp_ns)
        self._write_proto(T.TRAJECTORY, stamp_ns, fx.trajectory_update(stamp_ns, ee_points))

    def scene_objects(self, stamp_ns: int, objects: Sequence[Mapping[str, Any]]) -> None:
        """The twin's objects (see foxglove.scene_object_entity for the keys); objects missing since
        the previous call are deleted from the 3-D scene."""
        stamp_ns = _stamp(stamp_ns)
        ids = {str(o["id"]) for o in objects if "id" in o}
        removed = sorted(self._scene_ids - ids)
        self._write_proto(T.SCENE_OBJECTS, stamp_ns, fx.scene_update(stamp_ns, objects, removed))
        self._scene_ids = ids

    def log(self, stamp_ns: int, level: str | int, text: str, *, name: str = "executive") -> None:
        """A log line; level "debug", "info", "warning", "error" or "fatal" (or a foxglove.Log level)."""
        stamp_ns = _stamp(stamp_ns)
        self._write_proto(T.LOG, stamp_ns, fx.log_line(stamp_ns, level, text, name=name))

    # --- the end ----------------------------------------------------------------------------------

    def close(self, final_status: str = "UNKNOWN") -> None:
        """Write the final status and finish the file (summary, footer). Idempotent."""
        if self.closed:
            return
        self._stop.set()
        if self._flusher is not None:
            self._flusher.join(timeout=2.0)
        result = {"event": "end", "status": str(final_status), "ticks": self.ticks_written,
                  "last_tick": self.last_tick, "wall_time_ns": time.time_ns()}
        self._write_json(T.RUN_STATUS, self._last_stamp_ns, result)
        with self._lock:
            self.closed = True
            self._mcap.add_metadata("result", {k: str(v) for k, v in result.items() if k != "event"})
            self._mcap.finish()
            self._file.close()

    def __enter__(self) -> RunLogger:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: Any) -> None:
        if self.closed:
            return
        if exc_type is None:
            self.close(self._root_status or "UNKNOWN")
            return
        status = "INTERRUPTED" if issubclass(exc_type, KeyboardInterrupt) else f"ERROR: {exc_type.__name__}: {exc}"
        try:
            text = "".join(traceback.format_exception(exc_type, exc, tb))
            self.log(self._last_stamp_ns, "fatal", f"run ended by {exc_type.__name__}: {exc}\n{text}")
        finally:
            self.close(status)
