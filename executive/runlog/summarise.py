"""Turn any value into something small and JSON-safe for the log.

Blackboard values can be anything: a depth image, a list of 300 grasp candidates, a Pose, a torch
tensor. Logging them whole would blow the per-tick budget, so `summarise` keeps small values exactly
and replaces large ones with a description (arrays → shape, dtype, min, max; long lists → their
length and first items; strings → a truncated prefix; unknown objects → their repr). `to_jsonable`
does the lossless part only (numpy scalars, tuples, non-finite floats) for records that must stay
exact, such as decisions.

Non-finite floats become the strings "NaN", "Infinity", "-Infinity": JSON has no such numbers and
Foxglove rejects a message that contains them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

MAX_ITEMS = 16  # list/dict entries kept before truncating
MAX_STR = 200  # characters kept of a string or repr
MAX_DEPTH = 4  # nesting levels before falling back to repr
SMALL_ARRAY = 16  # arrays with at most this many elements are logged whole


def _float(x: float) -> float | str:
    if math.isfinite(x):
        return x
    return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")


def _short(text: str, max_str: int) -> str:
    if len(text) <= max_str:
        return text
    return f"{text[:max_str]}…(+{len(text) - max_str} chars)"


def _array_summary(a: np.ndarray) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "ndarray", "shape": list(a.shape), "dtype": str(a.dtype)}
    if a.size and (np.issubdtype(a.dtype, np.number) or a.dtype == np.bool_):
        finite = a[np.isfinite(a)] if np.issubdtype(a.dtype, np.floating) else a
        if finite.size:
            out["min"] = _float(float(finite.min()))
            out["max"] = _float(float(finite.max()))
        if finite.size != a.size:
            out["non_finite"] = int(a.size - finite.size)
    return out


def summarise(
    value: Any, *, max_items: int = MAX_ITEMS, max_str: int = MAX_STR, depth: int = MAX_DEPTH
) -> Any:
    """A JSON-safe, bounded-size stand-in for value (exact when value is small)."""
    if value is None or isinstance(value, (bool, int)):
        return value
    if isinstance(value, float):
        return _float(value)
    if isinstance(value, str):
        return _short(value, max_str)
    if isinstance(value, np.generic):
        return summarise(value.item(), max_items=max_items, max_str=max_str, depth=depth)
    if isinstance(value, (bytes, bytearray, memoryview)):
        return {"type": "bytes", "len": len(value)}
    if isinstance(value, np.ndarray):
        if value.size <= SMALL_ARRAY and value.dtype != object:
            return to_jsonable(value.tolist())
        return _array_summary(value)
    if hasattr(value, "detach") and hasattr(value, "shape") and hasattr(value, "dtype"):  # torch tensor, no import
        try:
            return summarise(value.detach().cpu().numpy(), max_items=max_items, max_str=max_str, depth=depth)
        except Exception:  # a tensor we cannot read is still described by its repr
            return _short(repr(value), max_str)
    if depth <= 0:
        return _short(repr(value), max_str)
    nested = {"max_items": max_items, "max_str": max_str, "depth": depth - 1}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out: dict[str, Any] = {"type": type(value).__name__}
        for f in dataclasses.fields(value):
            out[f.name] = summarise(getattr(value, f.name), **nested)
        return out
    if isinstance(value, Mapping):
        items = list(value.items())
        out = {str(k): summarise(v, **nested) for k, v in items[:max_items]}
        if len(items) > max_items:
            out["…"] = f"{len(items) - max_items} more keys"
        return out
    if isinstance(value, (list, tuple, set, frozenset)):
        seq = list(value)
        head = [summarise(v, **nested) for v in seq[:max_items]]
        if len(seq) <= max_items:
            return head
        return {"type": type(value).__name__, "len": len(seq), "head": head}
    return _short(repr(value), max_str)


def to_jsonable(value: Any) -> Any:
    """A lossless JSON-safe copy: numpy → Python, tuples → lists, dataclasses → dicts, NaN → "NaN".

    Objects JSON cannot hold exactly (arbitrary classes, bytes, large arrays of objects) fall back to
    `summarise`, so this never raises.
    """
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return _float(value)
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            return [to_jsonable(v) for v in value.tolist()]
        if np.issubdtype(value.dtype, np.floating) and not np.isfinite(value).all():
            return [to_jsonable(v) for v in value.tolist()]
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return summarise(value)
