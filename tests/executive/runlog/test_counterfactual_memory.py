"""Counterfactual replay restores what a tree carries across rounds (the set-back objects) before each point."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from executive.runlog.counterfactual import decision_points
from executive.runlog.reader import DecisionRecord, LoggedMessage, PerceptionRecord, RunLog, TickRecord

SET_BACK = [{"box": [10.0, 20.0, 30.0, 40.0], "riser_uv": [25, 45]}]


def _perception(tick: int) -> PerceptionRecord:
    return PerceptionRecord(tick, tick, tick * 1000, tick / 20, [], [], [], None, None, None, None, None)


def _log() -> RunLog:
    log = RunLog(Path("synthetic.mcap"), 0)
    bb = {
        5: [{"key": "set_back", "access": "write", "value": SET_BACK, "client": "VerifyLiftedAlone.set_back"}],
        # The next round starts in the tick its predecessor's VerifyRemoved clears the memory.
        20: [{"key": "set_back", "access": "write", "value": [], "client": "VerifyRemoved.set_back"},
             {"key": "set_back", "access": "read", "value": [], "client": "SelectTarget.set_back"}],
    }
    log.ticks = [TickRecord(n, n * 1000, "RUNNING", "", [], bb.get(n, [])) for n in range(25)]
    log.perceptions = [_perception(n) for n in (0, 10, 20)]
    log.decisions = [DecisionRecord(n, n * 1000, "target", 0, [], [], {}) for n in (0, 10, 20)]
    joints = SimpleNamespace(joints=[SimpleNamespace(position=0.0)] * 6)
    log.messages["/robot/joint_states"] = [LoggedMessage("/robot/joint_states", 0, "", joints, 0)]
    return log


def test_each_point_gets_the_set_back_memory_it_decided_with():
    points = decision_points(_log())
    assert [p.memory for p in points] == [{}, {"set_back": SET_BACK}, {"set_back": []}]
    assert np.allclose(points[1].joint_positions, 0.0)
