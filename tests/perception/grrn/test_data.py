"""The twin dataset reader: sizes, augmentation that keeps boxes and relations consistent, errors."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from perception.dataset.layout import ScenePaths
from perception.grrn.data import TwinPiles, collate, read_scene
from tests.perception.grrn.synthetic import CATEGORIES, make_dataset


def test_samples_have_the_config_size_and_normalised_targets(piles):
    ds = TwinPiles(piles, (128, 96))
    img, target = ds[0]
    assert img.shape == (3, 96, 128) and img.dtype == torch.float32 and 0 <= img.min() and img.max() <= 1
    label = json.loads(ScenePaths(piles, ds.index.scene_ids[0]).label.read_text())
    x1, y1, x2, y2 = label["objects"][0]["box_xyxy"]
    assert target["boxes"][0].tolist() == pytest.approx(
        [(x1 + x2) / 1280, (y1 + y2) / 960, (x2 - x1) / 640, (y2 - y1) / 480]
    )
    assert target["adjacency"].tolist() == label["adjacency"]
    assert target["labels"][0] == CATEGORIES.index(label["objects"][0]["category"])
    images, targets = collate([ds[0], ds[1]])
    assert images.shape == (2, 3, 96, 128) and len(targets) == 2


def test_flip_mirrors_image_and_boxes_and_keeps_relations(piles):
    plain = TwinPiles(piles, (128, 96))
    flipped = TwinPiles(piles, (128, 96), augment=True, hflip=1.0, jitter=(0, 0, 0, 0))
    for i in range(3):
        img0, t0 = plain[i]
        img1, t1 = flipped[i]
        assert torch.allclose(img1, img0.flip(-1), atol=1e-6)
        assert torch.allclose(t1["boxes"][:, 0], 1 - t0["boxes"][:, 0], atol=1e-6)
        assert torch.allclose(t1["boxes"][:, 1:], t0["boxes"][:, 1:], atol=1e-6)
        assert torch.equal(t1["adjacency"], t0["adjacency"]) and torch.equal(t1["labels"], t0["labels"])
        # The topmost object (drawn last) keeps its colour at its mirrored box centre.
        cx, cy = t1["boxes"][-1, :2].tolist()
        px, py = min(int(cx * 128), 127), min(int(cy * 96), 95)
        assert torch.allclose(img1[:, py, px], img0[:, py, 127 - px], atol=1e-6)


def test_augmentation_is_deterministic_per_seed_epoch_and_index(piles):
    a = TwinPiles(piles, (128, 96), augment=True, seed=3)
    b = TwinPiles(piles, (128, 96), augment=True, seed=3)
    assert torch.equal(a[2][0], b[2][0])
    b.set_epoch(1)
    assert not torch.equal(a[2][0], b[2][0])


def test_objects_outside_the_image_are_dropped_with_their_relations(tmp_path):
    root = make_dataset(tmp_path / "d", scenes=1, seed=1, objects=(3, 3))
    ds = TwinPiles(root, (128, 96))
    path = ScenePaths(root, ds.index.scene_ids[0]).label
    label = json.loads(path.read_text())
    label["objects"][1]["box_xyxy"] = [700.0, 10.0, 760.0, 40.0]
    label["adjacency"] = [[0, 1, 1], [0, 0, 1], [0, 0, 0]]
    path.write_text(json.dumps(label))
    scene = read_scene(root, ds.index.scene_ids[0], CATEGORIES)
    assert len(scene.labels) == 2 and scene.adjacency.tolist() == [[0, 1], [0, 0]]


def test_bad_files_name_the_file_and_the_problem(tmp_path):
    root = make_dataset(tmp_path / "d", scenes=2, seed=1)
    ds = TwinPiles(root, (128, 96))
    sid = ds.index.scene_ids[0]
    paths = ScenePaths(root, sid)
    good = paths.label.read_text()
    paths.label.write_text("{ not json")
    with pytest.raises(ValueError, match=f"{sid}.json: not a scene label file"):
        ds[0]
    label = json.loads(good)
    label["objects"][0]["category"] = "purple"
    paths.label.write_text(json.dumps(label))
    with pytest.raises(ValueError, match="category 'purple'"):
        ds[0]
    label = json.loads(good)
    label["adjacency"] = [[0]]
    paths.label.write_text(json.dumps(label))
    with pytest.raises(ValueError, match="field 'adjacency'"):
        ds[0]
    paths.label.write_text(good)
    paths.color.write_bytes(b"not a jpeg")
    with pytest.raises(ValueError, match=f"{sid}.jpg: not a readable image"):
        ds[0]
    paths.color.unlink()
    with pytest.raises(ValueError, match=f"{sid}.jpg: image file is missing"):
        ds[0]
    shutil.rmtree(root / "Labels")
    (root / "index.json").write_text("[]")
    with pytest.raises(ValueError, match="index.json"):
        TwinPiles(root, (128, 96))
    with pytest.raises(ValueError, match="unknown to the model"):
        TwinPiles(make_dataset(tmp_path / "e", scenes=1), (128, 96), categories=["red"])


def test_color_jitter_keeps_range_and_changes_pixels(piles):
    ds = TwinPiles(piles, (128, 96), augment=True, hflip=0.0, jitter=(0.4, 0.4, 0.4, 0.05))
    img, _ = ds[0]
    plain, _ = TwinPiles(piles, (128, 96))[0]
    assert 0 <= img.min() and img.max() <= 1
    assert not np.allclose(img.numpy(), plain.numpy(), atol=1e-3)
