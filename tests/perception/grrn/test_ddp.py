"""DistributedDataParallel under torchrun: 2 CPU processes over gloo train a few steps in lockstep.

About 11 s on the shared 2-core machine (21 s at its busiest): kept in the default run, because
it is the only test of the DDP path.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

from tests.perception.grrn.test_train import TINY

REPO = Path(__file__).resolve().parents[3]


def test_two_process_ddp_keeps_the_ranks_identical(tmp_path, piles):
    out = tmp_path / "ddp.safetensors"
    cmd = [
        sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2",
        "-m", "perception.grrn.train",
        "--data", str(piles), "--out", str(out), "--epochs", "2", "--batch-size", "1", "--max-steps", "2",
        "--threads", "1", "--no-progress", "--set", "phase1_epochs=1",
    ]  # fmt: skip
    for k, v in TINY.items():
        cmd += ["--set", f"{k}={v}"]
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"}
    run = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    sums = dict(re.findall(r"grrn-train rank (\d)/2: parameter checksum ([0-9.]+)", run.stderr))
    assert set(sums) == {"0", "1"} and sums["0"] == sums["1"], run.stderr[-2000:]
    card = json.loads(out.with_suffix(".json").read_text())
    assert card["training"]["processes"] == 2
    # Each rank took 4 of the 8 scenes per epoch, in steps of 1, capped at 2 steps per epoch.
    assert [h["steps"] for h in card["training"]["history"]] == [2, 2]
    assert [h["phase"] for h in card["training"]["history"]] == [1, 2]
