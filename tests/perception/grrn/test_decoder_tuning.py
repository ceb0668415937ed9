"""Decoder tuning: GrRN's encode/decode split, the feature cache, and `executive train grrn-decoder`."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from executive.cli import main as executive
from perception.grrn import decoder_tuning
from perception.grrn import weights as weights_io
from perception.grrn.decoder_tuning import TuneOptions, build_cache, decoder_parameters, tune
from perception.grrn.grrn import build
from tests.perception.grrn.conftest import small_config
from tests.perception.grrn.test_train import TINY


@pytest.fixture
def tiny_weights(tmp_path):
    torch.manual_seed(0)
    path = tmp_path / "start.safetensors"
    weights_io.save(build(small_config(**TINY)), path, {"data": {"path": "pretraining"}})
    return path


def _opts(tmp_path, weights, piles, **kw) -> TuneOptions:
    base = {"variants": 2, "epochs": 2, "batch_size": 4, "lr": 1e-3, "progress": False, "cache": tmp_path / "cache"}
    return TuneOptions(init=weights, data=piles, out=tmp_path / "tuned.safetensors", **{**base, **kw})


def test_encode_then_decode_is_forward_to_the_bit(tiny_weights):
    model, _ = weights_io.load(tiny_weights)
    images = torch.rand(2, 3, 96, 128, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        whole, split = model(images), model.decode(model.encode(images))
    for key in ("pred_logits", "pred_boxes", "adj_logits"):
        assert torch.equal(whole[key], split[key])


def test_tuning_changes_only_the_decoder_and_heads_and_lowers_the_loss(tmp_path, tiny_weights, piles):
    card = tune(_opts(tmp_path, tiny_weights, piles, epochs=6))
    before = weights_io.load_tensors(tiny_weights)
    model, saved_card = weights_io.load(tmp_path / "tuned.safetensors")
    after = model.state_dict()
    trained = {id(p) for p in decoder_parameters(model)}
    trained_names = {name for name, p in model.named_parameters() if id(p) in trained}
    assert any(n.startswith("transformer.decoder.") for n in trained_names)
    assert any(n.startswith("adjacency_head.") for n in trained_names)
    assert not any(n.startswith(("backbone.", "input_proj.", "transformer.encoder.")) for n in trained_names)
    for name in after:
        same = torch.equal(before[name], after[name])
        assert same == (name not in trained_names), name
    tuning = saved_card["training"]["decoder_tuning"]
    assert tuning == card["training"]["decoder_tuning"]
    assert tuning["cache"]["entries"] == 16 and tuning["steps"] == 6 * 4
    assert tuning["from"]["data"] == {"path": "pretraining"} and saved_card["data"]["scenes"] == 8
    history = tuning["history"]
    assert [h["epoch"] for h in history] == [1, 2, 3, 4, 5, 6]
    assert history[-1]["loss"] < history[0]["loss"]


def test_the_cache_holds_each_variant_of_each_image_and_fills_on_after_an_interruption(tmp_path, tiny_weights, piles):
    model, _ = weights_io.load(tiny_weights)
    full = build_cache(model, tiny_weights, piles, tmp_path / "a", variants=2, seed=3, progress=False)
    assert len(full) == 16 and full.src.shape[0] == 16 and full.src.dtype == np.float16
    assert [t["variant"] for t in full.targets] == [0] * 8 + [1] * 8
    assert full.targets[0]["scene_id"] == full.targets[8]["scene_id"]
    # Variant 1 draws other flips and colours: the cached features differ from variant 0's.
    assert not np.array_equal(full.memory[:8], full.memory[8:])
    # The same cache made again, then cut back to its first 8 entries as if stopped there: filling it on
    # gives the same features as the uninterrupted one.
    cut = build_cache(model, tiny_weights, piles, tmp_path / "b", variants=2, seed=3, progress=False)
    (tmp_path / "b" / "progress.json").write_text(json.dumps({"filled": 8}))
    cut.memory[8:] = 0
    del cut
    resumed = build_cache(model, tiny_weights, piles, tmp_path / "b", variants=2, seed=3, progress=False)
    assert np.array_equal(resumed.memory, full.memory) and np.array_equal(resumed.src, full.src)
    assert resumed.targets == full.targets


def test_a_cache_made_otherwise_is_refused_by_name(tmp_path, tiny_weights, piles):
    model, _ = weights_io.load(tiny_weights)
    build_cache(model, tiny_weights, piles, tmp_path / "c", variants=1, seed=0, progress=False)
    with pytest.raises(ValueError, match=r"cache\.json: the cache was made from other.*'variants'"):
        build_cache(model, tiny_weights, piles, tmp_path / "c", variants=2, seed=0, progress=False)


def test_a_rerun_resumes_from_the_checkpoints(tmp_path, tiny_weights, piles, monkeypatch):
    straight = tmp_path / "straight"
    straight.mkdir()
    tune(_opts(straight, tiny_weights, piles, epochs=3, cache=tmp_path / "cache"))
    # The same run stopped after its second epoch's checkpoint, then run again.
    real_save = decoder_tuning.save_checkpoint

    def save_then_stop(ckpt_dir, model, opt, state):
        real_save(ckpt_dir, model, opt, state)
        if state["epoch"] == 1:
            raise KeyboardInterrupt

    monkeypatch.setattr(decoder_tuning, "save_checkpoint", save_then_stop)
    with pytest.raises(KeyboardInterrupt):
        tune(_opts(tmp_path, tiny_weights, piles, epochs=3))
    monkeypatch.setattr(decoder_tuning, "save_checkpoint", real_save)
    card = tune(_opts(tmp_path, tiny_weights, piles, epochs=3))
    assert [h["epoch"] for h in card["training"]["decoder_tuning"]["history"]] == [1, 2, 3]
    a = weights_io.load_tensors(tmp_path / "tuned.safetensors")
    b = weights_io.load_tensors(straight / "tuned.safetensors")
    assert all(torch.equal(a[k], b[k]) for k in a)
    # Other options than the checkpoint's run had: refused by name, not silently mixed.
    with pytest.raises(ValueError, match=r"other options \(fields \['epochs'\]\)"):
        tune(_opts(tmp_path, tiny_weights, piles, epochs=5))


def test_command_bad_input_is_a_one_line_error(tmp_path, tiny_weights, piles, capsys):
    def main(*argv: str) -> int:
        return executive(["train", "grrn-decoder", *argv])

    out = str(tmp_path / "w.safetensors")
    assert main("--init", str(tmp_path / "none.safetensors"), "--data", str(piles), "--out", out) == 2
    assert "--init" in capsys.readouterr().err
    assert main("--init", str(tiny_weights), "--data", str(tmp_path), "--out", out) == 2
    assert "no index.json" in capsys.readouterr().err
    assert main("--init", str(tiny_weights), "--data", str(piles), "--out", out, "--variants", "0") == 2
    assert "--variants 0: expected a positive integer" in capsys.readouterr().err
    assert main("--init", str(tiny_weights), "--data", str(piles), "--out", out, "--lr", "3") == 2
    assert "--lr 3.0" in capsys.readouterr().err


def test_command_tunes_and_prints_the_tuning_record(tmp_path, tiny_weights, piles, capsys):
    out = tmp_path / "w.safetensors"
    rc = executive(["train", "grrn-decoder", "--init", str(tiny_weights), "--data", str(piles), "--out", str(out),
                     "--variants", "1", "--epochs", "1", "--batch-size", "4", "--no-progress"])  # fmt: skip
    assert rc == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["weights"] == str(out) and printed["decoder_tuning"]["steps"] == 2
    assert (tmp_path / "w-cache" / "cache.json").is_file() and (tmp_path / "w-checkpoints" / "last.json").is_file()
    weights_io.load(out)
