"""When an insecure pick disturbed what, read back from a twin run's log.

The run logs each insecure pick as a warning on /log (`insecure_message`: the objects it disturbed, each with
its largest move in metres and tilt in radians). The twin's object poses are logged too (/scene/objects, every
10 ticks). `insecure_picks` reads both back: for each warning, every object it names that broke the insecure
rule (twin.episode.disturbed_too_much) is followed from the round's perception before the warning, where the
arm was still at the observe pose, to the first logged sample where it had moved or tipped past the rule, and
the node at the tree's tip then says what the robot was doing: the grip, the test lift, the way back after a
set-back. A crossing between two samples that had settled again by the next one is not seen (`crossed` None).
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from typing import Any

import numpy as np

from executive.runlog import topics as T
from executive.runlog.reader import RunLog

INSECURE_PREFIX = "insecure pick: objects disturbed "


def insecure_message(disturbed: Mapping[int, tuple[float, float]]) -> str:
    """The /log warning for an insecure pick: object index → (largest move m, largest tilt rad)."""
    return INSECURE_PREFIX + repr({int(k): (float(m), float(t)) for k, (m, t) in disturbed.items()})


def parse_insecure(text: str) -> dict[int, tuple[float, float]] | None:
    """The objects an insecure-pick warning names, or None when the text is no such warning."""
    if not text.startswith(INSECURE_PREFIX):
        return None
    try:
        value = ast.literal_eval(text[len(INSECURE_PREFIX):])
        return {int(k): (float(m), float(t)) for k, (m, t) in value.items()}
    except (ValueError, SyntaxError, TypeError, AttributeError):
        return None


def _scene_samples(log: RunLog) -> list[tuple[float, dict[int, tuple[np.ndarray, np.ndarray]]]]:
    """(time s, {object index: (position, quaternion x y z w)}) for every /scene/objects message."""
    samples = []
    for m in log.topic(T.SCENE_OBJECTS):
        objects = {}
        for e in m.data.entities:
            shapes = list(e.cubes) + list(e.cylinders) + list(e.spheres)
            index = e.id.rsplit("-", 1)[-1]
            if not shapes or not index.isdigit():
                continue
            p, q = shapes[0].pose.position, shapes[0].pose.orientation
            objects[int(index)] = (np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]))
        samples.append((m.log_time_ns / 1e9, objects))
    return samples


def _tip_at(log: RunLog, time_s: float) -> str:
    tip = ""
    for t in log.ticks:
        if t.time_s > time_s:
            break
        tip = t.tip
    return tip


def _first_crossing(log: RunLog, samples: list, index: int, start: float, end: float) -> dict[str, Any] | None:
    """The first scene sample in [start, end] where object index had moved or tipped past the rule from where it
    was at the first sample at or after start; None when no sample shows it past the rule."""
    from twin.episode import disturbed_too_much, tilt_between  # the rule and the tilt, where the twin keeps them

    base = next((objs.get(index) for t, objs in samples if t >= start), None)
    if base is None:
        return None
    p0, q0 = base
    for t, objs in samples:
        if start <= t <= end and index in objs:
            p, q = objs[index]
            move, tilt = float(np.linalg.norm(p - p0)), tilt_between(q0, q)
            if disturbed_too_much(move, tilt):
                return {"time_s": t, "tip": _tip_at(log, t), "move_m": move, "tilt_deg": float(np.degrees(tilt))}
    return None


def insecure_picks(log: RunLog) -> list[dict[str, Any]]:
    """Every insecure pick the log's warnings name: {"time_s": the warning's, "round_s": the round's perception,
    "objects": [{"object", "move_m", "tilt_deg", "crossed": {"time_s", "tip", "move_m", "tilt_deg"} or None}]},
    in the order logged. Objects the warning names that stayed within the rule are left out."""
    from twin.episode import disturbed_too_much

    samples = _scene_samples(log)
    rounds = sorted(p.stamp_ns / 1e9 for p in log.perceptions)
    picks = []
    for m in log.topic(T.LOG):
        disturbed = parse_insecure(getattr(m.data, "message", ""))
        if disturbed is None:
            continue
        end = m.log_time_ns / 1e9
        # The perception that ends a pick is stamped when the warning is: the round's is the one before it.
        start = max((t for t in rounds if t < end - 0.1), default=None)
        objects = [
            {"object": index, "move_m": move, "tilt_deg": float(np.degrees(tilt)),
             "crossed": None if start is None else _first_crossing(log, samples, index, start, end)}
            for index, (move, tilt) in sorted(disturbed.items())
            if disturbed_too_much(move, tilt)
        ]
        picks.append({"time_s": end, "round_s": start, "objects": objects})
    return picks


def format_insecure(pick: Mapping[str, Any]) -> str:
    """One line per insecure pick: when, and for each object how far it went and during which node."""
    parts = []
    for o in pick["objects"]:
        what = f"object {o['object']} moved {o['move_m'] * 100:.1f} cm, tipped {o['tilt_deg']:.0f}°"
        c = o["crossed"]
        parts.append(what + (f", past the rule at {c['time_s']:.2f} s during {c['tip'] or '?'}" if c
                             else ", past the rule between two logged scene samples"))
    since = f" (round perceived at {pick['round_s']:.2f} s)" if pick["round_s"] is not None else ""
    return f"{pick['time_s']:9.3f}s insecure pick{since}: " + "; ".join(parts)
