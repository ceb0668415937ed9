"""Weights round trip, every way a weights file can be wrong, and the detector's contract."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from perception.grrn import weights as weights_io
from perception.grrn.detector import GrrnDetector
from perception.grrn.grrn import build
from perception.types import StackGraph
from tests.perception.grrn.conftest import small_config


@pytest.fixture
def saved(tmp_path):
    torch.manual_seed(0)
    model = build(small_config()).eval()
    path = tmp_path / "grrn-test.safetensors"
    weights_io.save(model, path, {"data": {"scenes": 8, "seed": 7}, "metrics": {"iw-test": {"OR": 0.5}}})
    return model, path


def test_round_trip_gives_the_same_network_and_card(saved):
    model, path = saved
    loaded, card = weights_io.load(path)
    x = torch.rand(1, 3, 96, 128)
    with torch.no_grad():
        a, b = model(x), loaded(x)
    for k in ("pred_logits", "pred_boxes", "adj_logits"):
        assert torch.equal(a[k], b[k])
    assert card["config"]["name"] == "twin-small" and card["data"] == {"scenes": 8, "seed": 7}
    assert card["metrics"] == {"iw-test": {"OR": 0.5}}
    assert card["sha256"] == weights_io.sha256_of(path) and card["git_revision"]
    assert not loaded.training


def test_loading_never_unpickles(saved, monkeypatch):
    import pickle

    def refuse(*args, **kwargs):
        raise AssertionError("unpickling")

    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(torch, "load", refuse)
    weights_io.load(saved[1])


def test_missing_corrupt_and_mismatching_files_are_named(saved, tmp_path):
    _, path = saved
    with pytest.raises(weights_io.WeightsError, match="nothing.safetensors: weights file is missing"):
        weights_io.load(tmp_path / "nothing.safetensors")
    card = weights_io.card_path(path)
    good_card = card.read_text()

    card.unlink()
    with pytest.raises(weights_io.WeightsError, match="grrn-test.json: the card of grrn-test.safetensors is missing"):
        weights_io.load(path)
    card.write_text("{oops")
    with pytest.raises(weights_io.WeightsError, match="grrn-test.json: not a JSON card"):
        weights_io.load(path)

    # A card whose config describes another network: the tensors that disagree are named.
    other = json.loads(good_card)
    other["config"]["hidden"] = 64
    other.pop("sha256")
    card.write_text(json.dumps(other))
    with pytest.raises(
        weights_io.WeightsError, match=r"grrn-test.safetensors .*does not match the network.*of another shape"
    ):
        weights_io.load(path)
    other["config"]["depth"] = 101
    card.write_text(json.dumps(other))
    with pytest.raises(weights_io.WeightsError, match="field 'depth' is 101"):
        weights_io.load(path)

    # The card of another file.
    card.write_text(good_card)
    torch.manual_seed(1)
    weights_io.save_tensors(build(small_config()).state_dict(), path)
    with pytest.raises(weights_io.WeightsError, match="does not match the card grrn-test.json"):
        weights_io.load(path)

    # A truncated tensor file.
    path.write_bytes(path.read_bytes()[:1000])
    without_hash = json.loads(good_card)
    without_hash.pop("sha256")
    card.write_text(json.dumps(without_hash))
    with pytest.raises(weights_io.WeightsError, match="grrn-test.safetensors: not a readable safetensors file"):
        weights_io.load(path)


def test_missing_tensors_are_listed(tmp_path):
    model = build(small_config())
    path = tmp_path / "partial.safetensors"
    weights_io.save(model, path)
    state = {k: v for k, v in model.state_dict().items() if not k.startswith("adjacency_head.")}
    weights_io.save_tensors(state, path)
    weights_io.update_card(path, sha256=weights_io.sha256_of(path))
    with pytest.raises(weights_io.WeightsError, match=r"missing: adjacency_head\."):
        weights_io.load(path)


def test_detector_returns_a_stack_graph_in_full_image_pixels(saved):
    model, path = saved
    det = GrrnDetector.load(path, score_threshold=0.0)  # random weights: keep every query
    rgb = np.random.default_rng(0).integers(0, 255, size=(480, 640, 3), dtype=np.uint8)
    graph = det.predict(rgb)
    assert isinstance(graph, StackGraph)
    q = model.cfg.queries
    assert len(graph.detections) == q and graph.adjacency.shape == (q, q)
    assert np.all(np.diag(graph.adjacency) == 0) and np.all((graph.adjacency >= 0) & (graph.adjacency <= 1))
    scores = [d.score for d in graph.detections]
    assert scores == sorted(scores, reverse=True)
    assert [d.object_id for d in graph.detections] == list(range(q))
    for d in graph.detections:
        x1, y1, x2, y2 = d.box_xyxy
        assert 0 <= x1 <= x2 <= 640 and 0 <= y1 <= y2 <= 480
        assert d.label in model.cfg.categories
    # The same boxes as the network's, scaled from the normalised input to 640 × 480.
    with torch.no_grad():
        from perception.grrn.data import resize_rgb, to_tensor

        out = model(to_tensor(resize_rgb(rgb, 128, 96).astype(np.float32) / 255.0)[None])
    best = int(out["pred_logits"][0].sigmoid().max(-1).values.argmax())
    cx, cy, w, h = out["pred_boxes"][0, best].tolist()
    expect = np.clip(
        [(cx - w / 2) * 640, (cy - h / 2) * 480, (cx + w / 2) * 640, (cy + h / 2) * 480], 0, [640, 480, 640, 480]
    )
    assert np.allclose(graph.detections[0].box_xyxy, expect, atol=1e-3)
    p = out["adj_logits"][0].sigmoid()
    order = out["pred_logits"][0].sigmoid().max(-1).values.argsort(descending=True)
    assert graph.adjacency[0, 1] == pytest.approx(float(p[order[0], order[1]]), abs=1e-6)


def test_detector_threshold_and_bad_input(saved):
    _, path = saved
    det = GrrnDetector.load(path, score_threshold=1.0)
    graph = det.predict(np.zeros((240, 320, 3), dtype=np.uint8))
    assert graph.detections == [] and graph.adjacency.shape == (0, 0)
    with pytest.raises(ValueError, match=r"\(H, W, 3\).*got shape \(240, 320\)"):
        det.predict(np.zeros((240, 320), dtype=np.uint8))
    with pytest.raises(ValueError, match="got shape \\(240, 320, 4\\)"):
        det.predict(np.zeros((240, 320, 4), dtype=np.uint8))
    with pytest.raises(ValueError, match="expected dtype uint8, got float32"):
        det.predict(np.zeros((240, 320, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="numpy array, got list"):
        det.predict([[0, 0, 0]])
    with pytest.raises(ValueError, match="score_threshold"):
        GrrnDetector.load(path, score_threshold=2.0)


def test_ce_detector_drops_no_object(tmp_path):
    model = build(replace(small_config(), cls_loss="ce").with_categories(["a", "b"]))
    with torch.no_grad():
        model.class_embed[-1].weight.zero_()
        model.class_embed[-1].bias.copy_(torch.tensor([0.0, 0.0, 10.0]))  # "no object" wins everywhere
    path = tmp_path / "ce.safetensors"
    weights_io.save(model, path)
    assert GrrnDetector.load(path, score_threshold=0.01).predict(np.zeros((96, 128, 3), np.uint8)).detections == []
