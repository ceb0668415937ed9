"""`executive bench scaling`: a tiny run through the CLI (JSON, scaling.json, scaling.png) and its option checks.

The networks take seconds per forward pass on a CPU, so the CLI run leaves them out (--no-networks) and
a separate test swaps in stand-in networks to check that a decision runs them and the result says so.
"""

from __future__ import annotations

import json

import cv2
import pytest

from executive.bench import scaling
from executive.cli import main
from perception.types import Detection, GraspRect, StackGraph

TIMED = ("decision_ms", "reasoning_ms", "tick_ms", "mcap_write_ms", "tick_plus_log_ms")


def _check_sizes(result: dict, requested: set[int], piles: int) -> None:
    assert result["sizes"], "no size measured"
    assert sum(row["piles"] for row in result["sizes"]) == len(requested) * piles
    for row in result["sizes"]:
        # A pile holds at most what was asked for (objects that fall off while it is built are gone).
        assert 1 <= row["objects"] <= max(row["requested"])
        assert set(row["requested"]) <= requested
        for key in TIMED:
            stats = row[key]
            assert isinstance(stats["median"], float) and stats["median"] > 0, (row["objects"], key, stats)
            assert stats["p95"] >= stats["median"]
    assert [row["objects"] for row in result["sizes"]] == sorted({e["objects"] for e in result["episodes"]})


def test_tiny_run_prints_json_and_writes_the_plot(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["bench", "scaling", "--sizes", "2:3", "--piles", "1", "--frames", "1", "--max-ticks", "30"]
    rc = main([*argv, "--no-networks", "--seed", "3200000", "--json", "--out", str(out)])
    assert rc == 0
    result = json.loads(capsys.readouterr().out)
    _check_sizes(result, {2, 3}, piles=1)
    assert result["networks"] == [] and result["seed"] == 3_200_000
    assert [e["seed"] for e in result["episodes"]] == [3_200_200, 3_200_300]
    assert json.loads((out / "scaling.json").read_text()) == result
    png = out / "scaling.png"
    assert png.stat().st_size > 0
    image = cv2.imread(str(png))
    assert image is not None and image.shape[0] >= 300 and image.shape[1] >= 800


class _FakeGrrn:
    def __init__(self) -> None:
        self.calls = 0

    def predict(self, rgb) -> StackGraph:
        self.calls += 1
        h, w = rgb.shape[:2]
        return StackGraph([Detection((w / 4, h / 4, 3 * w / 4, 3 * h / 4), "box", 0.9, 0)], [[0.0]])


class _FakeCslYolo:
    def __init__(self) -> None:
        self.calls = 0

    def predict(self, rgb) -> list[GraspRect]:
        self.calls += 1
        h, w = rgb.shape[:2]
        return [GraspRect(w / 2, h / 2, 20.0, 40.0, 0.0, 0.8)]


def test_decision_runs_the_shipped_networks(tmp_path, monkeypatch):
    import executive.context as context

    grrn, csl = _FakeGrrn(), _FakeCslYolo()
    for name in ("grrn.safetensors", "csl.safetensors"):
        (tmp_path / name).write_bytes(b"stand-in")
    monkeypatch.setattr(context, "DEFAULT_GRRN_WEIGHTS", tmp_path / "grrn.safetensors")
    monkeypatch.setattr(context, "DEFAULT_CSL_YOLO_WEIGHTS", tmp_path / "csl.safetensors")
    monkeypatch.setattr(context.ModelCache, "grrn", lambda self, path: grrn)
    monkeypatch.setattr(context.ModelCache, "csl_yolo", lambda self, path: csl)
    result = scaling.measure(sizes=(2, 2), piles=1, frames=2, max_ticks=10, progress=False)
    assert result["networks"] == ["grrn", "csl_yolo"]
    assert grrn.calls == csl.calls == 3  # one untimed warm-up, then --frames timed decisions
    _check_sizes(result, {2}, piles=1)


def test_no_weights_means_no_networks(tmp_path, monkeypatch):
    import executive.context as context

    monkeypatch.setattr(context, "DEFAULT_GRRN_WEIGHTS", tmp_path / "missing-grrn.safetensors")
    monkeypatch.setattr(context, "DEFAULT_CSL_YOLO_WEIGHTS", tmp_path / "missing-csl.safetensors")
    assert scaling._load_networks(True) == {}


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--sizes", "5:2"),
        ("--sizes", "x"),
        ("--sizes", "2:11"),
        ("--piles", "0"),
        ("--piles", "101"),
        ("--frames", "0"),
    ],
)
def test_bad_options_exit_2_naming_the_option(option, value, capsys):
    assert main(["bench", "scaling", option, value]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0], err


def test_max_size_is_the_pile_builders():
    from twin.scene import MAX_OBJECTS

    assert scaling.MAX_SIZE == MAX_OBJECTS
