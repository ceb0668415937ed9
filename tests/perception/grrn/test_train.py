"""Training: the loss falls when overfitting, phase 1 freezes the adjacency head, resume is exact."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from perception.grrn import weights as weights_io
from perception.grrn.data import TwinPiles, collate
from perception.grrn.grrn import build
from perception.grrn.losses import GrrnLoss
from perception.grrn.train import TrainOptions, epoch_shard, param_groups, parse_override, train
from tests.perception.grrn.conftest import small_config

# A narrow twin-small: every module of the real one, small enough for a few CPU steps per test.
TINY = {"input_width": 128, "input_height": 96, "queries": 10, "width": 0.25, "hidden": 64, "ffn": 128, "dropout": 0.0}


def _opts(tmp_path, data, name="w", **kw) -> TrainOptions:
    over = {**TINY, **kw.pop("overrides", {})}
    return TrainOptions(
        data=data,
        out=tmp_path / f"{name}.safetensors",
        checkpoint_dir=tmp_path / f"{name}-ckpt",
        overrides=over,
        progress=False,
        **kw,
    )


def test_overfitting_a_few_images_makes_every_loss_fall(piles):
    cfg = small_config(**TINY, lr=1e-3, lr_backbone=1e-3)
    ds = TwinPiles(piles, (cfg.input_width, cfg.input_height))
    images, targets = collate([ds[i] for i in range(2)])
    torch.manual_seed(0)
    model = build(cfg)
    criterion = GrrnLoss(cfg)
    opt = torch.optim.AdamW(param_groups(model, cfg), lr=cfg.lr, weight_decay=cfg.weight_decay)
    history = []
    for _ in range(40):
        parts = criterion(model(images), targets)
        opt.zero_grad()
        parts["loss"].backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.clip_max_norm)
        opt.step()
        history.append({k: float(parts[k].detach()) for k in ("loss", "cls", "l1", "giou", "adj")})
    first, last = history[:5], history[-5:]
    for k in ("loss", "l1", "giou", "adj"):
        assert np.mean([h[k] for h in last]) < 0.6 * np.mean([h[k] for h in first]), k


def test_phase_one_freezes_the_adjacency_head_and_phase_two_trains_it(tmp_path, piles):
    card = train(_opts(tmp_path, piles, "p1", epochs=1, batch_size=2, max_steps=2))
    assert [h["phase"] for h in card["training"]["history"]] == [1]
    assert "adj" not in card["training"]["history"][0]
    trained, _ = weights_io.load(tmp_path / "p1.safetensors")
    torch.manual_seed(trained.cfg.seed)
    initial = build(trained.cfg)
    for (name, a), b in zip(
        trained.adjacency_head.state_dict().items(), initial.adjacency_head.state_dict().values(), strict=True
    ):
        assert torch.equal(a, b), name
    assert not torch.equal(trained.backbone.conv1.weight, initial.backbone.conv1.weight)

    card = train(_opts(tmp_path, piles, "p2", epochs=2, batch_size=2, max_steps=2, overrides={"phase1_epochs": 1}))
    assert [h["phase"] for h in card["training"]["history"]] == [1, 2] and "adj" in card["training"]["history"][1]
    trained, _ = weights_io.load(tmp_path / "p2.safetensors")
    assert not torch.equal(trained.adjacency_head.token_conv.weight, initial.adjacency_head.token_conv.weight)


def test_resume_repeats_an_uninterrupted_run_exactly(tmp_path, piles):
    common = {"batch_size": 2, "max_steps": 2, "overrides": {"phase1_epochs": 1}}
    train(_opts(tmp_path, piles, "straight", epochs=2, **common))
    train(_opts(tmp_path, piles, "split", epochs=1, **common))
    card = train(_opts(tmp_path, piles, "split", epochs=2, resume=True, **common))
    assert [h["epoch"] for h in card["training"]["history"]] == [1, 2]
    a, _ = weights_io.load(tmp_path / "straight.safetensors")
    b, _ = weights_io.load(tmp_path / "split.safetensors")
    for (name, x), y in zip(a.state_dict().items(), b.state_dict().values(), strict=True):
        assert torch.equal(x, y), name
    # Only the last checkpoint is kept, and its tensors are safetensors.
    assert sorted(p.name for p in (tmp_path / "split-ckpt").iterdir()) == ["epoch-0001", "last.json"]
    assert sorted(p.name for p in (tmp_path / "split-ckpt" / "epoch-0001").iterdir()) == [
        "model.safetensors",
        "optimizer.safetensors",
        "state.json",
    ]


def test_init_continues_shipped_weights_and_their_history(tmp_path, piles):
    common = {"batch_size": 2, "max_steps": 2, "overrides": {"phase1_epochs": 1}}
    train(_opts(tmp_path, piles, "shipped", epochs=1, **common))
    # Nothing left to train: the weights come back unchanged, the history is the card's.
    same = train(_opts(tmp_path, piles, "same", epochs=1, init=tmp_path / "shipped.safetensors", **common))
    assert [h["epoch"] for h in same["training"]["history"]] == [1]
    a, _ = weights_io.load(tmp_path / "shipped.safetensors")
    b, _ = weights_io.load(tmp_path / "same.safetensors")
    for (name, x), y in zip(a.state_dict().items(), b.state_dict().values(), strict=True):
        assert torch.equal(x, y), name
    more = train(_opts(tmp_path, piles, "more", epochs=2, init=tmp_path / "shipped.safetensors", **common))
    assert [(h["epoch"], h["phase"]) for h in more["training"]["history"]] == [(1, 1), (2, 2)]
    assert more["training"]["steps"] == 4
    with pytest.raises(weights_io.WeightsError, match=r"another config \(fields \['hidden'"):
        train(_opts(tmp_path, piles, "other", epochs=2, init=tmp_path / "shipped.safetensors", batch_size=2,
                    max_steps=1, overrides={"hidden": 96}))
    # Fine-tuning may change what shapes only the training (loss weights, learning rates), not the network.
    tuned = train(_opts(tmp_path, piles, "tuned", epochs=2, init=tmp_path / "shipped.safetensors", batch_size=2,
                        max_steps=1, overrides={"phase1_epochs": 1, "loss_class": 5.0, "lr": 1e-4}))
    assert [h["epoch"] for h in tuned["training"]["history"]] == [1, 2]
    assert (tuned["config"]["loss_class"], tuned["config"]["lr"]) == (5.0, 1e-4)


def test_checkpoint_guards(tmp_path, piles):
    train(_opts(tmp_path, piles, "g", epochs=1, batch_size=2, max_steps=1))
    with pytest.raises(ValueError, match="holds a checkpoint already; pass --resume"):
        train(_opts(tmp_path, piles, "g", epochs=1, batch_size=2, max_steps=1))
    with pytest.raises(ValueError, match=r"another config \(fields \['hidden'"):
        train(_opts(tmp_path, piles, "g", epochs=2, batch_size=2, max_steps=1, resume=True, overrides={"hidden": 96}))


def test_shards_cover_the_epoch_once_and_change_every_epoch():
    a = epoch_shard(10, 0, 0, 0, 2)
    b = epoch_shard(10, 0, 0, 1, 2)
    assert len(a) == len(b) == 5 and sorted(a + b) == list(range(10))
    assert epoch_shard(10, 0, 1, 0, 1) != epoch_shard(10, 0, 0, 0, 1)
    assert len(epoch_shard(11, 0, 0, 0, 2)) == len(epoch_shard(11, 0, 0, 1, 2)) == 5  # equal steps per rank


def test_overrides_parse_by_field_type():
    assert parse_override("hidden=64") == ("hidden", 64)
    assert parse_override("box_refine=false") == ("box_refine", False)
    assert parse_override("jitter=0,0,0,0") == ("jitter", (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="--set colour: not a settable"):
        parse_override("colour=red")
    with pytest.raises(ValueError, match="--set hidden='big': expected a int"):
        parse_override("hidden=big")
    with pytest.raises(ValueError, match="expected KEY=VALUE"):
        parse_override("hidden")


def test_epochs_option_keeps_phase_one_and_the_final_low_rate_epoch():
    from perception.grrn.train import base_lr, phase_of, resolve_config

    cfg = resolve_config(TrainOptions(data=None, out=None, epochs=20))
    assert (cfg.epochs, cfg.phase1_epochs, cfg.lr_drop_epoch) == (20, 3, 19)
    assert [phase_of(cfg, e) for e in (0, 2, 3, 19)] == [1, 1, 2, 2]
    assert base_lr(cfg, 18) == cfg.lr_phase2 and base_lr(cfg, 19) == pytest.approx(cfg.lr_phase2 * 0.1)
    short = resolve_config(TrainOptions(data=None, out=None, epochs=2))
    assert (short.phase1_epochs, short.lr_drop_epoch) == (2, 1)
    pinned = resolve_config(TrainOptions(data=None, out=None, epochs=20, overrides={"lr_drop_epoch": 15}))
    assert pinned.lr_drop_epoch == 15
