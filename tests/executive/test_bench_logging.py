"""`executive bench logging`: the same episode with and without its MCAP log, in turns, the fastest run of each
counting; a real tiny run through the CLI and a stand-in episode runner that checks the bookkeeping."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from executive.cli import main


def test_tiny_run_measures_a_real_log(capsys):
    rc = main(["bench", "logging", "--seeds", "1", "--repeats", "1", "--objects", "2", "--json"])
    assert rc == 0
    result = json.loads(capsys.readouterr().out)
    assert result["episodes"] == 1 and result["repeats"] == 1
    assert result["wall_s_with_log"] > 0 and result["wall_s_without_log"] > 0
    # Depth is logged as exact 32-bit metres: a removed object costs megabytes, not bytes.
    assert 0.1 < result["mb_per_object"] < 20
    assert 0 < result["log_ms_per_tick"]["median"] <= result["log_ms_per_tick"]["p95"]


def test_each_episode_runs_in_turns_and_the_fastest_of_each_counts(monkeypatch, capsys):
    calls: list[tuple[int, bool]] = []
    # Seed 7's runs without the log take 4, 2, 3 s and with it 5, 6, 2.5 s: the fastest are 2 and 2.5.
    walls = {(7, False): [4.0, 2.0, 3.0], (7, True): [5.0, 6.0, 2.5]}

    def fake_episode(tree, seed, objects, write_log=True, log_path=None, return_timings=False):
        logged = log_path is not None and write_log
        calls.append((seed, logged))
        summary = SimpleNamespace(wall_s=walls[(seed, logged)].pop(0), removed=2)
        if logged:
            Path(log_path).write_bytes(b"x" * 3_000_000)
        # Each logged run's ticks cost 0.1, 0.2 … 1.0 ms to log; pooled over the three runs the median is 0.55.
        return (summary, {"log_ms": [0.1 * k for k in range(1, 11)]}) if return_timings else summary

    monkeypatch.setattr("executive.twin_run.run_twin_episode", fake_episode)
    rc = main(["bench", "logging", "--seeds", "1", "--seed", "7", "--repeats", "3", "--json"])
    assert rc == 0
    result = json.loads(capsys.readouterr().out)
    assert calls == [(7, False), (7, True)] * 3
    assert result["wall_s_without_log"] == 2.0 and result["wall_s_with_log"] == 2.5
    assert result["overhead_pct"] == 25.0
    assert result["mb_per_object"] == 1.5
    assert result["log_ms_per_tick"]["median"] == 0.55
    assert 0.9 <= result["log_ms_per_tick"]["p95"] <= 1.0


@pytest.mark.parametrize("option", ["--repeats", "--seeds"])
def test_a_count_below_one_is_refused_by_name(option, capsys):
    assert main(["bench", "logging", option, "0"]) == 2
    assert option in capsys.readouterr().err
