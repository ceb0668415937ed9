"""Training: checkpoints, weights + card, and a resumed run that equals an uninterrupted one."""

import json

import pytest
import torch

from perception.csl_yolo.train import TrainArgs, _epoch_batches, lr_at, train
from perception.csl_yolo.weights import card_path, load_weights
from tests.perception.synth_piles import make_dataset


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    torch.set_num_threads(1)
    return make_dataset(tmp_path_factory.mktemp("d"), n_scenes=3, seed=21, width=96, height=64)


def _args(data, out, ckpt, **kw):
    base = dict(data=str(data), out=str(out), checkpoint_dir=str(ckpt), img=64, batch=2, epochs=2, lr=1e-3,
                warmup_epochs=1, progress=False)
    return TrainArgs(**{**base, **kw})


def test_resume_replays_the_uninterrupted_run(data, tmp_path):
    full = train(_args(data, tmp_path / "a.safetensors", tmp_path / "ca"))
    assert full["epochs_done"] == 2 and full["steps"] == 4  # 3 scenes, batch 2 → 2 steps per epoch
    # stop after epoch 1 (its checkpoint), then resume to epoch 2
    part = train(_args(data, tmp_path / "b.safetensors", tmp_path / "cb", max_steps=2))
    assert part["steps"] == 2 and (tmp_path / "cb" / "last.safetensors").is_file()
    resumed = train(_args(data, tmp_path / "b.safetensors", tmp_path / "cb", resume=True))
    assert resumed["steps"] == 4
    a, _ = load_weights(tmp_path / "a.safetensors")
    b, card = load_weights(tmp_path / "b.safetensors")
    for (k, va), vb in zip(a.state_dict().items(), b.state_dict().values(), strict=True):
        torch.testing.assert_close(va, vb, msg=k)
    assert card["training"]["epochs_done"] == 2 and len(card["training"]["history"]) == 2
    assert card["config"]["radius"] == 6.0 and card["training"]["data_index"]["scenes"] == 3
    assert json.loads(card_path(tmp_path / "b.safetensors").read_text())["model"] == "csl-yolo"


def test_resume_refuses_a_different_model(data, tmp_path):
    train(_args(data, tmp_path / "c.safetensors", tmp_path / "cc", epochs=1))
    with pytest.raises(ValueError, match="--resume: checkpoint .* was trained with"):
        train(_args(data, tmp_path / "c.safetensors", tmp_path / "cc", epochs=2, radius=4.0, resume=True))


@pytest.mark.parametrize(
    "kw, match",
    [({"size": "q"}, "--size"), ({"img": 70}, "--img"), ({"radius": -1}, "--radius"), ({"out": "w.pt"}, "--out"),
     ({"window": "hann"}, "--window"), ({"batch": 0}, "--batch")],
)
def test_bad_arguments(data, tmp_path, kw, match):
    with pytest.raises(ValueError, match=match):
        train(_args(data, kw.pop("out", tmp_path / "x.safetensors"), tmp_path / "cx", **kw))


def test_schedule_warms_up_then_decays():
    lrs = [lr_at(s, 100, 10, 1e-4, 0.01) for s in range(100)]
    assert lrs[0] == pytest.approx(1e-5) and lrs[9] == pytest.approx(1e-4)
    assert all(a <= b for a, b in zip(lrs[:10], lrs[1:10], strict=False))
    assert all(a >= b for a, b in zip(lrs[10:], lrs[11:], strict=False)) and lrs[-1] > 1e-6


def test_epoch_batches_split_evenly_across_processes():
    r0 = _epoch_batches(9, 2, epoch=3, seed=0, rank=0, world=2)
    r1 = _epoch_batches(9, 2, epoch=3, seed=0, rank=1, world=2)
    assert len(r0) == len(r1) == 2  # 8 of 9 items, 4 per process, batches of 2
    flat = sum(r0, []) + sum(r1, [])
    assert len(set(flat)) == 8
    assert _epoch_batches(9, 2, 3, 0, 0, 2) == r0 and _epoch_batches(9, 2, 4, 0, 0, 2) != r0


def test_init_starts_from_given_weights_and_keeps_their_anchors(data, tmp_path):
    trained = train(_args(data, tmp_path / "a.safetensors", tmp_path / "ca", epochs=4))
    init = str(tmp_path / "a.safetensors")
    tuned = train(_args(data, tmp_path / "b.safetensors", tmp_path / "cb", epochs=1, init=init))
    _, card_a = load_weights(tmp_path / "a.safetensors")
    _, card_b = load_weights(tmp_path / "b.safetensors")
    # a fresh run's first epoch is the trained run's first epoch; the fine-tune starts well below it
    assert tuned["final"]["loss"] < card_a["training"]["history"][0]["loss"]
    assert trained["final"]["loss"] <= card_a["training"]["history"][0]["loss"]
    assert card_b["config"]["anchors"] == card_a["config"]["anchors"]
    assert card_b["training"]["args"]["init"] == init


def test_init_refuses_weights_of_a_different_model(data, tmp_path):
    train(_args(data, tmp_path / "a.safetensors", tmp_path / "ca", epochs=1))
    with pytest.raises(ValueError, match="--init: .*a.safetensors was trained with"):
        init = str(tmp_path / "a.safetensors")
        train(_args(data, tmp_path / "b.safetensors", tmp_path / "cb", radius=4.0, init=init))
