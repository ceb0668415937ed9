"""`executive train grrn` and `executive eval grrn`, called through their modules' entry points."""

from __future__ import annotations

import json

import pytest
import torch

from executive.commands import eval_grrn, train_grrn
from perception.grrn import weights as weights_io
from perception.grrn.grrn import build
from tests.perception.grrn.conftest import small_config
from tests.perception.grrn.test_train import TINY


@pytest.fixture
def random_weights(tmp_path):
    torch.manual_seed(0)
    path = tmp_path / "grrn.safetensors"
    weights_io.save(build(small_config(**TINY)), path)
    return path


def test_eval_prints_the_metrics_json_and_updates_the_card(piles, random_weights, capsys):
    # An untrained network may detect nothing; the numbers must still be well-formed fractions.
    rc = eval_grrn.main(["--data", str(piles), "--weights", str(random_weights), "--json", "--score-threshold", "0.0",
                         "--update-card"])  # fmt: skip
    assert rc == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) == {"OR", "OP", "RR", "RP", "IA", "IA_by_count", "images", "objects_by_outcome"}
    assert result["images"] == 8
    # Every ground-truth object gets one outcome; at threshold 0 none can be "low_score".
    outcomes = result["objects_by_outcome"]
    assert set(outcomes) == {"found", "low_score", "wrong_class", "loose_box", "missed"}
    assert sum(outcomes.values()) >= 8 and outcomes["low_score"] == 0
    assert all(0.0 <= result[k] <= 1.0 for k in ("OR", "OP", "RR", "RP", "IA"))
    assert sum(t for _, t in result["IA_by_count"].values()) == 8
    assert result["OP"] < 0.5  # 10 random queries per image kept at threshold 0: mostly false
    card = weights_io.read_card(random_weights)
    assert card["metrics"]["synthetic"]["images"] == 8
    weights_io.load(random_weights)  # the card update kept the file loadable


def test_eval_bad_input_is_a_one_line_error(piles, random_weights, tmp_path, capsys):
    assert eval_grrn.main(["--data", str(tmp_path / "none"), "--weights", str(random_weights)]) == 2
    assert "--data" in capsys.readouterr().err
    assert eval_grrn.main(["--data", str(piles), "--weights", str(tmp_path / "none.safetensors")]) == 2
    err = capsys.readouterr().err
    assert "--weights" in err and "none.safetensors: weights file is missing" in err and "Traceback" not in err
    assert eval_grrn.main(["--data", str(piles), "--weights", str(random_weights), "--limit", "-1"]) == 2
    assert "--limit" in capsys.readouterr().err
    assert eval_grrn.main(["--data", str(piles), "--weights", str(random_weights), "--score-threshold", "2"]) == 2
    assert "--score-threshold" in capsys.readouterr().err


def test_train_bad_input_is_a_one_line_error(piles, tmp_path, capsys):
    assert train_grrn.main(["--data", str(tmp_path / "none"), "--out", str(tmp_path / "w.safetensors")]) == 2
    assert "--data" in capsys.readouterr().err
    assert train_grrn.main(["--data", str(piles), "--out", str(tmp_path / "w.pt")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "ending in .safetensors" in err
    assert train_grrn.main(["--data", str(piles), "--out", str(tmp_path / "w.safetensors"), "--epochs", "0"]) == 2
    assert "--epochs 0" in capsys.readouterr().err
    assert train_grrn.main(["--data", str(piles), "--out", str(tmp_path / "w.safetensors"), "--set", "depth=7"]) == 2
    assert "'depth' is 7" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train_grrn.main(["--data", str(piles), "--out", str(tmp_path / "w.safetensors"), "--config", "huge"])
    assert train_grrn.main(["--data", str(piles), "--out", str(tmp_path / "w.safetensors"), "--device", "gpu0"]) == 2
    assert "--device gpu0: not a torch device" in capsys.readouterr().err


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a CUDA device")
def test_train_on_cuda_without_one_is_a_one_line_error(piles, tmp_path, capsys):
    assert train_grrn.main(["--data", str(piles), "--out", str(tmp_path / "w.safetensors"), "--device", "cuda"]) == 2
    err = capsys.readouterr().err
    assert "--device cuda: this torch" in err and "sees no CUDA device" in err


def test_train_command_trains_and_writes_weights_and_card(piles, tmp_path, capsys):
    out = tmp_path / "cmd.safetensors"
    args = ["--data", str(piles), "--out", str(out), "--epochs", "1", "--batch-size", "2", "--max-steps", "1",
            "--no-progress", "--device", "cpu"]  # fmt: skip
    for k, v in TINY.items():
        args += ["--set", f"{k}={v}"]
    assert train_grrn.main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["weights"] == str(out) and summary["training"]["steps"] == 1
    card = weights_io.read_card(out)
    assert card["data"]["scenes"] == 8 and card["data"]["seed"] == 7 and card["config"]["hidden"] == 64
    assert card["training"]["device"] == "cpu"
    assert (tmp_path / "cmd-checkpoints" / "last.json").is_file()
