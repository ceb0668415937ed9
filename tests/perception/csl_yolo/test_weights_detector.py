"""Weights files (safetensors + card, never pickle) and the GraspDetector's input checks and output."""

import json

import numpy as np
import pytest
import torch
from safetensors.torch import save_file

from perception.csl_yolo.detector import GraspDetector
from perception.csl_yolo.model import build
from perception.csl_yolo.weights import card_path, load_weights, save_weights


@pytest.fixture(scope="module")
def weights(tmp_path_factory):
    torch.set_num_threads(1)
    torch.manual_seed(0)
    m = build("n", img_size=64)
    path = tmp_path_factory.mktemp("w") / "g.safetensors"
    save_weights(path, m, {"metrics": {"image_top1": 0.5}})
    return path, m


def test_round_trip_gives_the_same_network(weights):
    path, m = weights
    loaded, card = load_weights(path)
    assert card["config"] == m.config.to_dict() and card["metrics"] == {"image_top1": 0.5}
    assert json.loads(card_path(path).read_text())["format"] == "csl-yolo/1"
    x = torch.rand(1, 3, 64, 64)
    m.eval()
    with torch.no_grad():
        for a, b in zip(m(x), loaded(x), strict=True):
            torch.testing.assert_close(a, b)


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="no such weights file"):
        load_weights(tmp_path / "none.safetensors")


def test_garbage_and_truncated_files(weights, tmp_path):
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"\x80\x04definitely a pickle, not safetensors" * 10)
    with pytest.raises(ValueError, match="bad.safetensors: not a readable safetensors file"):
        load_weights(bad)
    cut = tmp_path / "cut.safetensors"
    cut.write_bytes(weights[0].read_bytes()[:5000])
    with pytest.raises(ValueError, match="cut.safetensors: not a readable safetensors file"):
        load_weights(cut)


def test_mismatching_tensors(weights, tmp_path):
    path, m = weights
    loaded, _ = load_weights(path)
    tensors = {k: v.contiguous() for k, v in loaded.state_dict().items()}
    config = {**m.config.to_dict(), "size": "s"}  # says "s", holds an "n"
    wrong = tmp_path / "wrong.safetensors"
    save_file(tensors, str(wrong), metadata={"format": "csl-yolo/1", "config": json.dumps(config)})
    with pytest.raises(ValueError, match="wrong.safetensors: the weights does not match its config.*shape"):
        load_weights(wrong)
    del tensors["b0.conv.weight"]
    save_file(tensors, str(wrong), metadata={"format": "csl-yolo/1", "config": json.dumps(m.config.to_dict())})
    with pytest.raises(ValueError, match="missing 1 tensors"):
        load_weights(wrong)


def test_wrong_metadata(weights, tmp_path):
    path, _ = weights
    loaded, _ = load_weights(path)
    tensors = {k: v.contiguous() for k, v in loaded.state_dict().items()}
    other = tmp_path / "other.safetensors"
    save_file(tensors, str(other), metadata={"format": "grrn/1"})
    with pytest.raises(ValueError, match="expected 'csl-yolo/1'"):
        load_weights(other)
    save_file(tensors, str(other), metadata={"format": "csl-yolo/1", "config": "{not json"})
    with pytest.raises(ValueError, match="'config' is invalid"):
        load_weights(other)


def test_bad_card(weights, tmp_path):
    path, m = weights
    p = tmp_path / "c.safetensors"
    p.write_bytes(path.read_bytes())
    _, card = load_weights(p)  # no card: the file's metadata is enough
    assert card["config"] == m.config.to_dict()
    card_path(p).write_text("{oops")
    with pytest.raises(ValueError, match="c.json: the weights card is not JSON"):
        load_weights(p)


@pytest.mark.parametrize(
    "image, match",
    [
        (np.zeros((48, 64), np.uint8), r"shape \(H, W, 3\)"),
        (np.zeros((48, 64, 4), np.uint8), r"shape \(H, W, 3\)"),
        (np.zeros((48, 64, 3), np.float32), "uint8"),
        (np.zeros((4, 64, 3), np.uint8), "at least 8"),
        ([[0, 0, 0]], "numpy array"),
    ],
)
def test_predict_rejects_bad_images(weights, image, match):
    det = GraspDetector.load(weights[0])
    with pytest.raises(ValueError, match=match):
        det.predict(image)


def test_predict_returns_sorted_rectangles_in_image_pixels(weights):
    det = GraspDetector.load(weights[0], conf_threshold=0.0, max_det=50)
    rgb = np.random.default_rng(0).integers(0, 255, (96, 128, 3), dtype=np.uint8)
    rects = det.predict(rgb)
    assert 0 < len(rects) <= 50
    scores = [r.score for r in rects]
    assert scores == sorted(scores, reverse=True)
    assert all(-90 <= r.theta_deg < 90 and r.w > 0 and r.h > 0 for r in rects)
    # letterbox: 128 wide → scale 0.5, pad_y = 16; model centres in [−16, 80] map to x ∈ [−32, 160]
    assert all(-40 < r.cx < 170 and -60 < r.cy < 150 for r in rects)
    # the same as running the pieces by hand for the best one
    from perception.csl_yolo.letterbox import letterbox

    img, lb = letterbox(rgb, 64)
    with torch.no_grad():
        x = torch.from_numpy(img.transpose(2, 0, 1).copy())[None].float() / 255
        boxes, obj, ang = det.model.decode(det.model(x))
    k = int(obj[0].argmax())
    best = rects[0]
    assert best.score == pytest.approx(float(obj[0, k].sigmoid()), rel=1e-5)
    assert best.cx == pytest.approx(float(boxes[0, k, 0]) / lb.scale - lb.pad_x, abs=1e-3)
    assert best.cy == pytest.approx(float(boxes[0, k, 1]) / lb.scale - lb.pad_y, abs=1e-3)
    assert best.theta_deg == pytest.approx(float(ang[0, k].argmax()) - 90)


def test_detector_rejects_bad_thresholds(weights):
    with pytest.raises(ValueError, match="conf_threshold"):
        GraspDetector.load(weights[0], conf_threshold=1.5)


def test_predict_threshold_overrides_the_detectors_own(weights):
    det = GraspDetector.load(weights[0], conf_threshold=0.0, max_det=50)
    rgb = np.random.default_rng(1).integers(0, 255, (96, 128, 3), dtype=np.uint8)
    everything = det.predict(rgb)
    cut = float(np.median([r.score for r in everything]))
    fewer = det.predict(rgb, conf_threshold=cut)
    assert 0 < len(fewer) < len(everything)
    assert all(r.score > cut for r in fewer)
    assert det.predict(rgb) == everything  # the override does not stick
    with pytest.raises(ValueError, match="conf_threshold"):
        det.predict(rgb, conf_threshold=1.0)
