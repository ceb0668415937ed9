"""Replay's insecure picks: which objects, how far, and during which node they went past the rule."""

from __future__ import annotations

import argparse
import io
import json

import numpy as np

from executive.commands import replay
from executive.runlog import RunLogger
from executive.runlog.disturbances import insecure_message, insecure_picks, parse_insecure
from executive.runlog.reader import read_log
from tests.executive.runlog.synthetic import DETECTIONS, GRASPS, make_frame

MS = 1_000_000


def _nodes(leaf: str) -> list[dict]:
    return [{"uid": 1, "parent_uid": None, "name": "root", "node_id": "Sequence", "status": "RUNNING", "message": "",
             "duration_s": 0.001, "kind": "control"},
            {"uid": 2, "parent_uid": 1, "name": leaf, "node_id": "ExecuteTrajectory", "status": "RUNNING",
             "message": "", "duration_s": 0.001, "kind": "action"}]


def _tilted(deg: float) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) of a turn by deg about the base x axis."""
    half = np.deg2rad(deg) / 2
    return (float(np.sin(half)), 0.0, 0.0, float(np.cos(half)))


def _write(path) -> None:
    """A round perceived at 1 s; the arm goes to the pre-grasp (ticks 1-4), approaches (5-8) and grips (9-12);
    object 2 leans on the target and tips 30° during the grip; object 3 slides 1 cm (within the rule)."""
    with RunLogger(path, {"tree": {"file": "trees/unstack.xml", "text": "<root/>"}}) as log:
        for tick in range(14):
            stamp = (tick + 1) * 1000 * MS
            if tick in (0, 13):
                log.perception(stamp, make_frame(stamp=stamp / 1e9), DETECTIONS, GRASPS, None, None, 0)
            leaf = "Perceive" if tick == 0 else "ToPregrasp" if tick <= 4 else "Approach" if tick <= 8 else "Grip"
            tilt = {10: 10.0, 11: 15.0}.get(tick, 30.0 if tick >= 12 else 0.0)
            log.scene_objects(stamp, [
                {"id": "object-1", "shape": "box", "size": [0.05, 0.05, 0.05],
                 "position": [0.0, -0.5, 0.025 + 0.01 * tick]},
                {"id": "object-2", "shape": "box", "size": [0.02, 0.1, 0.12], "position": [0.05, -0.5, 0.06],
                 "orientation": _tilted(tilt)},
                {"id": "object-3", "shape": "cylinder", "size": [0.06, 0.06, 0.1],
                 "position": [-0.1, -0.5 + 0.001 * tick, 0.05]},
            ])
            log.tick(tick, stamp, _nodes(leaf), [], "RUNNING")
        log.log(14 * 1000 * MS, "warning", insecure_message({2: (0.004, np.deg2rad(30.0)), 3: (0.013, 0.0)}))
        log.log(14 * 1000 * MS, "info", "summary: …")
        log.close("SUCCESS")


def test_the_warning_reads_back_and_other_lines_do_not():
    text = insecure_message({4: (0.0213, 0.5), 7: (0.001, 0.02)})
    assert parse_insecure(text) == {4: (0.0213, 0.5), 7: (0.001, 0.02)}
    assert parse_insecure("gripper slipped, retrying") is None
    assert parse_insecure("insecure pick: objects disturbed {broken") is None


def test_each_insecure_pick_says_during_which_node_an_object_went_past_the_rule(tmp_path):
    path = tmp_path / "run.mcap"
    _write(path)
    picks = insecure_picks(read_log(path))
    assert len(picks) == 1
    pick = picks[0]
    assert pick["round_s"] == 1.0 and pick["time_s"] == 14.0
    # Object 3 stayed within the rule (1.3 cm, upright): left out.
    [obj] = pick["objects"]
    assert obj["object"] == 2 and np.isclose(obj["tilt_deg"], 30.0)
    # 10° at tick 10, 15° at 11, 30° at 12: past 20° at tick 12 (13 s), while the hand gripped.
    assert obj["crossed"]["tip"] == "Grip" and np.isclose(obj["crossed"]["time_s"], 13.0)
    assert obj["crossed"]["tilt_deg"] > 20.0


def test_replay_insecure_prints_a_line_per_pick_and_json_on_request(tmp_path):
    path = tmp_path / "run.mcap"
    _write(path)
    out = io.StringIO()
    args = argparse.Namespace(log=str(path), tree=None, export=None, tick=None, json=False, insecure=True)
    assert replay.run(args, out=out, err=io.StringIO()) == 0
    text = out.getvalue()
    assert "1 insecure pick" in text and "object 2" in text and "during Grip" in text
    out = io.StringIO()
    assert replay.run(argparse.Namespace(**{**vars(args), "json": True}), out=out, err=io.StringIO()) == 0
    [line] = out.getvalue().splitlines()
    assert json.loads(line)["objects"][0]["crossed"]["tip"] == "Grip"
