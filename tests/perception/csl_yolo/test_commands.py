"""`executive train csl-yolo` and `executive eval csl-yolo`, called through their own parsers."""

import argparse
import json

import pytest
import torch

from executive.commands import eval_csl_yolo, train_csl_yolo
from executive.errors import UsageError
from tests.perception.synth_piles import make_dataset


def parse(module, argv):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="cmd", required=True)
    module.register(sub)
    return parser.parse_args(["csl-yolo", *argv])


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    torch.set_num_threads(1)
    return make_dataset(tmp_path_factory.mktemp("d"), n_scenes=2, seed=9, width=96, height=64, split="iw-test")


def test_train_then_eval_prints_the_metric_json(data, tmp_path, capsys):
    out = tmp_path / "w.safetensors"
    args = parse(train_csl_yolo, ["--data", str(data), "--size", "n", "--radius", "6", "--out", str(out), "--epochs",
                                  "1", "--img", "64", "--batch", "2", "--checkpoint-dir", str(tmp_path / "ck"),
                                  "--quiet"])
    assert args.func(args) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["steps"] == 1 and out.is_file()
    args = parse(eval_csl_yolo, ["--data", str(data), "--weights", str(out), "--json", "--quiet", "--conf", "0.0",
                                 "--record"])
    assert args.func(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) == {"image_top1", "object_top1", "images", "objects", "objects_by_outcome", "by_category"}
    assert sum(result["objects_by_outcome"].values()) == result["objects"]
    assert list(result["by_category"]) == ["bar"] and result["by_category"]["bar"]["objects"] == 5
    assert result["images"] == 2 and result["objects"] == 5  # 2 + 3 bars, all with grasps
    assert 0.0 <= result["image_top1"] <= 1.0
    card = json.loads(out.with_suffix(".json").read_text())
    assert card["metrics"]["iw-test"]["objects"] == 5


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--size", "x"], "--size"),
        (["--radius", "0"], "--radius"),
        (["--out", "w.bin"], "--out"),
        (["--img", "100"], "--img"),
    ],
)
def test_train_bad_options(data, tmp_path, argv, match):
    base = {"--data": str(data), "--out": str(tmp_path / "w.safetensors")}
    for k, v in zip(argv[::2], argv[1::2], strict=True):
        base[k] = v
    args = parse(train_csl_yolo, [x for kv in base.items() for x in kv] + ["--quiet"])
    with pytest.raises(UsageError, match=match):
        args.func(args)


def test_train_missing_dataset(tmp_path):
    args = parse(train_csl_yolo, ["--data", str(tmp_path / "none"), "--out", str(tmp_path / "w.safetensors")])
    with pytest.raises(UsageError, match="--data: .*index.json"):
        args.func(args)


def test_eval_bad_weights_and_data(data, tmp_path):
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"junk")
    args = parse(eval_csl_yolo, ["--data", str(data), "--weights", str(bad), "--json"])
    with pytest.raises(UsageError, match="--weights: .*bad.safetensors: not a readable safetensors file"):
        args.func(args)
    args = parse(eval_csl_yolo, ["--data", str(data), "--weights", str(tmp_path / "none.safetensors")])
    with pytest.raises(UsageError, match="no such weights file"):
        args.func(args)
    args = parse(eval_csl_yolo, ["--data", str(tmp_path), "--weights", str(bad)])
    with pytest.raises(UsageError, match="--data"):
        args.func(args)


def test_eval_scores_the_labels_themselves_with_ground_truth(data, tmp_path, capsys):
    args = parse(eval_csl_yolo, ["--data", str(data), "--ground-truth", "one-per-object", "--json", "--quiet"])
    assert args.func(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["images"] == 2 and result["objects"] == 5 and result["image_top1"] == 1.0
    args = parse(eval_csl_yolo, ["--data", str(data), "--ground-truth", "all", "--weights", str(tmp_path / "w")])
    with pytest.raises(UsageError, match="--ground-truth scores the labels"):
        args.func(args)
