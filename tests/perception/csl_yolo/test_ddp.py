"""DDP under torchrun: 2 processes, gloo on CPU, a few steps; rank 0 writes weights and checkpoint."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.perception.synth_piles import make_dataset

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.slow
def test_two_process_gloo_training(tmp_path):
    data = make_dataset(tmp_path / "d", n_scenes=4, seed=5, width=96, height=64)
    out = tmp_path / "ddp.safetensors"
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
           "-m", "perception.csl_yolo.train", "--data", str(data), "--out", str(out),
           "--checkpoint-dir", str(tmp_path / "ck"), "--img", "64", "--batch", "1", "--epochs", "2", "--quiet"]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summaries = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert len(summaries) == 1  # only rank 0 reports
    # 4 scenes over 2 processes, batch 1: 2 steps per epoch and process
    assert summaries[0]["steps_per_epoch"] == 2 and summaries[0]["steps"] == 4
    card = json.loads(out.with_suffix(".json").read_text())
    assert card["training"]["processes"] == 2 and card["training"]["epochs_done"] == 2
    assert (tmp_path / "ck" / "last.safetensors").is_file()
