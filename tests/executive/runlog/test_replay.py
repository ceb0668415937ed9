"""`executive replay` on a synthetic log: timeline, --tick, --json, --export, --tree."""

from __future__ import annotations

import argparse
import importlib.util
import io
import json

import cv2
import numpy as np
import pytest

from executive.commands import replay
from executive.errors import UsageError
from executive.runlog.foxglove import COLOURS
from tests.executive.runlog.synthetic import write_synthetic_log


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "run.mcap"
    write_synthetic_log(path)
    return path


def _run(path, **kw) -> tuple[int, str, str]:
    args = argparse.Namespace(**{"log": str(path), "tick": None, "export": None, "json": False, "tree": None, **kw})
    out, err = io.StringIO(), io.StringIO()
    code = replay.run(args, out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_register_adds_the_documented_options():
    parser = argparse.ArgumentParser()
    replay.register(parser.add_subparsers())
    args = parser.parse_args(["replay", "x.mcap", "--tick", "3", "--export", "d", "--json", "--tree", "t.xml"])
    assert (args.log, args.tick, args.export, args.json, args.tree, args.func) == (
        "x.mcap", 3, "d", True, "t.xml", replay.run)


def test_timeline_lists_spans_decisions_and_outcomes(log_path):
    code, out, err = _run(log_path)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert "10 ticks, 2 decisions, 1 perceptions, final status SUCCESS, tree trees/unstack.xml" in lines[0]
    body = lines[2:]
    assert len(body) == 3, out
    assert body[0].split()[:4] == ["0", "0.100s", "RUNNING", "Pick"]
    assert "decide target -> 2" in body[1] and "decide grasp -> 1" in body[1] and body[1].split()[0] == "1-8"
    assert body[2].split()[:4] == ["9", "1.000s", "SUCCESS", "Pick"] and "Pick: SUCCESS" in body[2]
    assert "PileCleared" not in out  # a condition that fails every tick is not news


def test_json_timeline_is_one_object_per_line(log_path):
    code, out, _ = _run(log_path, json=True)
    entries = [json.loads(line) for line in out.splitlines()]
    assert code == 0 and [(e["tick"], e["last_tick"]) for e in entries] == [(0, 0), (1, 8), (9, 9)]
    assert entries[1]["decisions"] == [{"kind": "target", "chosen": 2}, {"kind": "grasp", "chosen": 1}]
    assert entries[0]["outcomes"] == ["SelectTarget: SUCCESS"] and entries[2]["outcomes"] == ["Pick: SUCCESS"]
    assert entries[2]["root_status"] == "SUCCESS" and entries[0]["time_s"] == pytest.approx(0.1)


def test_one_tick_shows_the_tree_blackboard_decisions_and_adjacency(log_path):
    code, out, _ = _run(log_path, tick=1)
    assert code == 0
    assert out.splitlines()[0] == "tick 1  t=0.200s  root RUNNING  tip Pick"
    tree = out.split("tree:\n")[1].split("\n\n")[0].splitlines()
    assert tree == [
        "root (Sequence) [RUNNING] 2.00 ms",
        '|-- PileCleared (IsPileCleared) [FAILURE] 0.01 ms  "3 objects left"',
        "`-- Unstack (Sequence) [RUNNING] 1.90 ms",
        '    |-- SelectTarget [SUCCESS] 0.30 ms  "target 2"',
        '    `-- Pick (PickObject) [RUNNING] 1.00 ms  "step 1"  <- tip',
    ]
    assert "  write target_id by Pick = 2" in out and '"type": "ndarray"' in out
    assert "  target: chose 2" in out and "    2  score 0.9  nothing on it" in out
    assert "    reason: nearest rectangle to the box centre, K > 0.5" in out
    adjacency = out.split("* = target:\n")[1].splitlines()
    assert adjacency[0].split() == ["0", "1", "2"]
    assert adjacency[1].split() == ["0:box", "0.00", "0.92", "0.01"]
    assert adjacency[3].split() == ["2:cup*", "0.00", "0.10", "0.00"]


def test_one_tick_as_json(log_path):
    code, out, _ = _run(log_path, tick=4, json=True)
    record = json.loads(out)
    assert code == 0 and record["tick"] == 4 and record["tip"] == "Pick" and len(record["nodes"]) == 5
    assert record["blackboard_state"]["target_id"] == 2 and record["decisions"] == []
    assert record["adjacency"]["matrix"][0][1] == 0.92 and record["adjacency"]["target_id"] == 2


def test_a_tick_not_in_the_log_is_a_usage_error(log_path):
    with pytest.raises(UsageError, match=r"--tick 42: not in the log \(ticks 0\.\.9\)"):
        _run(log_path, tick=42)


def test_export_writes_annotated_images_and_the_adjacency_matrix(log_path, tmp_path):
    out_dir = tmp_path / "png"
    code, out, _ = _run(log_path, export=str(out_dir))
    assert code == 0 and out.strip() == f"wrote 2 images to {out_dir}"
    assert sorted(p.name for p in out_dir.iterdir()) == ["adjacency_000_tick000001.png",
                                                         "perception_000_tick000001.png"]
    img = cv2.imread(str(out_dir / "perception_000_tick000001.png"))
    assert img.shape == (120, 160, 3)
    r, g, b, _ = COLOURS["target"]
    target_edge = img[35, 90].astype(int)  # the left edge of the target box (x=90), drawn 3 px wide
    assert np.abs(target_edge - [b * 255, g * 255, r * 255]).max() < 40
    adjacency = cv2.imread(str(out_dir / "adjacency_000_tick000001.png"))
    assert adjacency is not None and adjacency.shape[0] > 3 * 48


def test_tree_counterfactual_is_reported_unavailable_until_it_exists(log_path, tmp_path):
    if importlib.util.find_spec("executive.runlog.counterfactual") is not None:
        pytest.skip("counterfactual replay exists; its own tests cover --tree")
    with pytest.raises(UsageError, match="not available yet"):
        _run(log_path, tree=str(tmp_path / "other.xml"))
