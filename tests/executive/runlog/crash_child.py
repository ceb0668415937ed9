"""A process that writes a run log and is then killed by the crash tests (never finishes its file).

    python -m tests.executive.runlog.crash_child PATH status|idle|busy

status: flushes only on root status changes; prints "flushed 31", writes ticks 32..35 unflushed, waits.
idle:   default logger; writes ticks 0..19 at once, prints "wrote 19", waits (the background flush must save them).
busy:   default logger; ticks at ~100 Hz with a perception every 20 ticks; prints "<tick> <wall time>" per tick.
"""

from __future__ import annotations

import sys
import time

from executive.runlog import RunLogger
from tests.executive.runlog.synthetic import DETECTIONS, GRASPS, make_frame


def _nodes(status: str) -> list[dict]:
    return [{"uid": 1, "parent_uid": None, "name": "root", "node_id": "Sequence", "status": status},
            {"uid": 2, "parent_uid": 1, "name": "Move", "node_id": "MoveArm", "status": "RUNNING"}]


def main(path: str, mode: str) -> None:
    if mode == "status":
        log = RunLogger(path, {"tree": {"text": "<root/>"}}, flush_interval_s=1e9, background_flush=False)
        for i in range(36):
            root = "SUCCESS" if i and i % 10 == 0 else "RUNNING"
            log.tick(i, i * 10_000_000, _nodes(root), [{"key": "i", "access": "write", "value": i}], root)
            if i == 31:
                print("flushed 31", flush=True)
        print("unflushed 35", flush=True)
    elif mode == "idle":
        log = RunLogger(path, {"tree": {"text": "<root/>"}})
        for i in range(20):
            log.tick(i, i * 10_000_000, _nodes("RUNNING"), [], "RUNNING")
        print("wrote 19", flush=True)
    elif mode == "busy":
        log = RunLogger(path, {"tree": {"text": "<root/>"}})
        frame = make_frame()
        print("ready", flush=True)
        i = 0
        while True:
            if i % 20 == 0:
                log.perception(i * 10_000_000, frame, DETECTIONS, GRASPS, None, None, 2)
            log.joint_state(i * 10_000_000, ["j1", "j2"], [0.1 * i, 0.2], [0.0, 0.0])
            log.tick(i, i * 10_000_000, _nodes("RUNNING"), [], "RUNNING")
            print(f"{i} {time.time():.6f}", flush=True)
            i += 1
            time.sleep(0.01)
    else:
        raise SystemExit(f"unknown mode {mode!r}")
    time.sleep(120)  # wait to be killed


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
