"""Attempt memories that live on the blackboard: what was already tried on the current frame.

A memory is a dict {"stamp": frame time, "items": [...]} bound to an inout port. It belongs to one
frame: reading it for another frame gives an empty memory, so a new perception starts afresh without
any node keeping hidden state.
"""

from __future__ import annotations

from typing import Any


def tried_on(memory: Any, stamp: float) -> list:
    if isinstance(memory, dict) and memory.get("stamp") == stamp:
        return list(memory.get("items", []))
    return []


def remember(memory: Any, stamp: float, item: Any) -> dict:
    return {"stamp": stamp, "items": tried_on(memory, stamp) + [item]}
