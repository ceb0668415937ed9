"""Large blackboard values are logged as small summaries; small ones exactly."""

from __future__ import annotations

import json

import numpy as np

from executive.runlog.summarise import MAX_ITEMS, summarise, to_jsonable
from perception.types import Detection
from robot.types import Pose


def test_small_values_are_kept_exactly():
    assert summarise(3) == 3 and summarise("ok") == "ok" and summarise(None) is None and summarise(True) is True
    assert summarise([1, 2.5, "a"]) == [1, 2.5, "a"] and summarise({"a": (1, 2)}) == {"a": [1, 2]}
    assert summarise(np.float32(0.5)) == 0.5 and summarise(np.arange(4)) == [0, 1, 2, 3]


def test_arrays_become_shape_dtype_min_max():
    depth = np.full((480, 640), 0.7, np.float32)
    depth[0, 0] = np.nan
    depth[1, 1] = 0.2
    assert summarise(depth) == {"type": "ndarray", "shape": [480, 640], "dtype": "float32",
                                "min": float(np.float32(0.2)), "max": float(np.float32(0.7)), "non_finite": 1}
    assert summarise(np.zeros((0, 3))) == [] and summarise(np.eye(5))["shape"] == [5, 5]


def test_long_lists_strings_and_dicts_are_truncated():
    s = summarise(list(range(100)))
    assert s == {"type": "list", "len": 100, "head": list(range(MAX_ITEMS))}
    text = summarise("x" * 1000)
    assert text.startswith("x" * 200) and text.endswith("(+800 chars)")
    d = summarise({f"k{i}": i for i in range(40)})
    assert len(d) == MAX_ITEMS + 1 and d["…"] == f"{40 - MAX_ITEMS} more keys"
    assert summarise(b"\x00" * 5000) == {"type": "bytes", "len": 5000}


def test_objects_dataclasses_and_non_finite_floats_are_json_safe():
    det = summarise(Detection((1, 2, 3, 4), "box", 0.5, 3))
    assert det == {"type": "Detection", "box_xyxy": [1, 2, 3, 4], "label": "box", "score": 0.5, "object_id": 3}
    pose = summarise(Pose(np.array([0.1, 0.2, 0.3])))
    assert pose["type"] == "Pose" and pose["position"] == [0.1, 0.2, 0.3]

    class Opaque:
        def __repr__(self) -> str:
            return "<Opaque thing>"

    assert summarise(Opaque()) == "<Opaque thing>"
    values = [float("nan"), float("inf"), -float("inf"), np.array([1.0, np.nan])]
    assert to_jsonable(values) == ["NaN", "Infinity", "-Infinity", [1.0, "NaN"]]
    json.dumps(summarise({"a": values, "b": Opaque()}), allow_nan=False)  # never invalid JSON


def test_deep_nesting_falls_back_to_repr():
    deep = [[[[[[1]]]]]]
    assert summarise(deep) == [[[["[[1]]"]]]]
