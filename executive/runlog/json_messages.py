"""Our own JSON messages: their jsonschemas (registered with each channel, so Foxglove knows the
fields for plots and message paths) and the conversions of perception results to and from JSON.

The perception record is written exactly (no summarising): counterfactual replay feeds it to
another tree's decision nodes and must reproduce the logged decisions bit for bit.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from executive.runlog import topics as T
from perception.types import Detection, GraspRect
from robot.types import Intrinsics

ANY: dict[str, Any] = {}  # a jsonschema that accepts every value
_INT = {"type": "integer"}
_NUM = {"type": "number"}
_STR = {"type": "string"}
_NUM_OR_TEXT = {"type": ["number", "string"]}  # non-finite floats are logged as "NaN"/"Infinity"
_OPT_INT = {"type": ["integer", "null"]}


def _obj(props: dict[str, Any], required: Sequence[str] = ()) -> dict[str, Any]:
    return {"type": "object", "properties": props, "required": list(required)}


def _arr(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


NODE_SCHEMA = _obj(
    {
        "uid": _INT,
        "parent_uid": _OPT_INT,
        "name": _STR,
        "node_id": _STR,
        "status": _STR,
        "message": _STR,
        "duration_s": _NUM_OR_TEXT,
    },
    required=["uid", "parent_uid", "name", "node_id", "status", "message", "duration_s"],
)

SCHEMAS: dict[str, dict[str, Any]] = {
    "executive.RunStatus": _obj(
        {"event": {"type": "string", "enum": ["start", "end"]}, "status": _STR, "ticks": _INT,
         "last_tick": _OPT_INT, "wall_time_ns": _INT},
        required=["event", "status"],
    ),
    "executive.TickSnapshot": _obj(
        {"tick": _INT, "time_s": _NUM, "root_status": _STR, "tip": _STR, "nodes": _arr(NODE_SCHEMA)},
        required=["tick", "time_s", "root_status", "tip", "nodes"],
    ),
    "executive.BlackboardActivity": _obj(
        {"tick": _INT, "entries": _arr(_obj(
            {"key": _STR, "access": {"type": "string", "enum": ["read", "write"]}, "value": ANY, "client": _STR},
            required=["key", "access", "value"]))},
        required=["tick", "entries"],
    ),
    "executive.Decision": _obj(
        {"tick": _INT, "kind": _STR, "chosen": ANY, "candidates": {"type": "array"}, "scores": {"type": "array"},
         "reasons": ANY},
        required=["tick", "kind", "chosen", "candidates", "scores", "reasons"],
    ),
    "executive.Perception": _obj(
        {
            "seq": _INT,
            "tick": _INT,
            "frame_stamp_s": _NUM,
            "intrinsics": _obj({k: _NUM for k in ("width", "height", "fx", "fy", "cx", "cy")}),
            "T_base_camera": _arr(_arr(_NUM)),
            "detections": _arr(_obj({"object_id": _INT, "box_xyxy": _arr(_NUM), "label": _STR, "score": _NUM},
                                    required=["object_id", "box_xyxy", "label", "score"])),
            "grasps": _arr(_obj({k: _NUM for k in ("cx", "cy", "h", "w", "theta_deg", "score")},
                                required=["cx", "cy", "h", "w", "theta_deg", "score"])),
            "object_ids": _arr(_INT),
            "target_id": _OPT_INT,
            "chosen_grasp": _OPT_INT,
        },
        required=["seq", "tick", "detections", "grasps", "object_ids", "target_id", "chosen_grasp"],
    ),
    "executive.Adjacency": _obj(
        {"seq": _INT, "tick": _INT, "object_ids": _arr(_INT), "labels": _arr(_STR), "matrix": _arr(_arr(_NUM))},
        required=["seq", "tick", "object_ids", "matrix"],
    ),
    "executive.GripperState": _obj(
        {"positions": _arr(_NUM), "holding": {"type": "boolean"}},
        required=["positions", "holding"],
    ),
}

# Every JSON topic in topics.py has a schema here (checked at import, so the two cannot drift).
_missing = [t.schema for t in T.TOPICS if t.encoding == "json" and t.schema not in SCHEMAS]
if _missing:
    raise RuntimeError(f"topics.py names JSON schemas with no definition in json_messages.py: {_missing}")


def schema_bytes(name: str) -> bytes:
    """The jsonschema registered for a JSON channel (with a title, which Foxglove shows)."""
    return json.dumps({"title": name, **SCHEMAS[name]}, separators=(",", ":")).encode()


def encode(message: Mapping[str, Any]) -> bytes:
    # Messages are already JSON-safe (see summarise.to_jsonable); allow_nan=False makes a slip loud.
    return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()


# --- perception ↔ JSON ----------------------------------------------------------------------------


def perception_message(seq: int, tick: int, frame_stamp_s: float, intrinsics: Intrinsics | None,
                       T_base_camera: np.ndarray | None, detections: Sequence[Detection],
                       grasps: Sequence[GraspRect], object_ids: Sequence[int], target_id: int | None,
                       chosen_grasp: int | None) -> dict[str, Any]:
    msg: dict[str, Any] = {
        "seq": seq,
        "tick": tick,
        "frame_stamp_s": float(frame_stamp_s),
        "detections": [
            {"object_id": int(d.object_id), "box_xyxy": [float(v) for v in d.box_xyxy], "label": str(d.label),
             "score": float(d.score)}
            for d in detections
        ],
        "grasps": [
            {"cx": float(g.cx), "cy": float(g.cy), "h": float(g.h), "w": float(g.w), "theta_deg": float(g.theta_deg),
             "score": float(g.score)}
            for g in grasps
        ],
        "object_ids": [int(i) for i in object_ids],
        "target_id": None if target_id is None else int(target_id),
        "chosen_grasp": None if chosen_grasp is None else int(chosen_grasp),
    }
    if intrinsics is not None:
        k = intrinsics
        msg["intrinsics"] = {"width": int(k.width), "height": int(k.height), "fx": float(k.fx), "fy": float(k.fy),
                             "cx": float(k.cx), "cy": float(k.cy)}
    if T_base_camera is not None:
        msg["T_base_camera"] = np.asarray(T_base_camera, dtype=np.float64).tolist()
    return msg


def parse_detections(msg: Mapping[str, Any]) -> list[Detection]:
    return [Detection(tuple(d["box_xyxy"]), d["label"], d["score"], d["object_id"]) for d in msg["detections"]]


def parse_grasps(msg: Mapping[str, Any]) -> list[GraspRect]:
    return [GraspRect(g["cx"], g["cy"], g["h"], g["w"], g["theta_deg"], g["score"]) for g in msg["grasps"]]


def parse_intrinsics(msg: Mapping[str, Any]) -> Intrinsics | None:
    k = msg.get("intrinsics")
    if k is None:
        return None
    return Intrinsics(int(k["width"]), int(k["height"]), k["fx"], k["fy"], k["cx"], k["cy"])
