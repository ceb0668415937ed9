"""Loss eq. 11: CIoU by hand, target assignment, and the loss falls when over-fitting a few images."""

import math

import pytest
import torch

from perception.csl_yolo.data import GraspDataset, collate
from perception.csl_yolo.loss import CslYoloLoss, LossWeights, bbox_ciou
from perception.csl_yolo.model import build
from perception.csl_yolo.train import _param_groups
from tests.perception.synth_piles import make_dataset


def test_ciou_by_hand():
    a = torch.tensor([[5.0, 5.0, 2.0, 2.0]])
    assert float(bbox_ciou(a, a)) == pytest.approx(1.0, abs=1e-6)
    # same shape, shifted by 1: IoU 1/3, centre distance² 1, enclosing diagonal² 3² + 2² = 13
    b = torch.tensor([[6.0, 5.0, 2.0, 2.0]])
    assert float(bbox_ciou(a, b)) == pytest.approx(1 / 3 - 1 / 13, abs=1e-5)
    # same centre, 2×2 vs 4×1: intersection 2, union 6, no centre distance, aspect penalty v·α
    c = torch.tensor([[5.0, 5.0, 4.0, 1.0]])
    v = 4 / math.pi**2 * (math.atan(4) - math.atan(1)) ** 2
    iou = 2 / 6
    assert float(bbox_ciou(a, c)) == pytest.approx(iou - v * v / (v - iou + 1), abs=1e-5)


def test_targets_go_to_cell_and_neighbours():
    torch.manual_seed(0)
    m = build("n", img_size=64)
    loss = CslYoloLoss(m.detect.anchors, m.detect.strides, 64)
    out = m(torch.rand(1, 3, 64, 64))
    # one rectangle at (21, 13) px with a size close to the first anchors
    w, h = m.detect.anchors[0, 0].tolist()
    t = torch.tensor([[0.0, 21.0, 13.0, w, h, 10.0]])
    (b, a, gj, gi), tbox, anch, theta = loss.build_targets(out, t)[0]
    # stride 8: cell (2, 1) holds the centre (2.625, 1.625); x fraction 0.625 > 0.5 → right neighbour (3, 1)
    # y fraction 0.625 → lower neighbour (2, 2); every assigned anchor gets all three cells
    cells = set(zip(gi.tolist(), gj.tolist(), strict=True))
    assert cells == {(2, 1), (3, 1), (2, 2)}
    assert bool((theta == 10.0).all())
    total, parts = loss(out, t)
    assert total.requires_grad and all(v > 0 for v in parts.values())


def test_no_targets_is_only_objectness():
    m = build("n", img_size=64)
    loss = CslYoloLoss(m.detect.anchors, m.detect.strides, 64)
    total, parts = loss(m(torch.rand(2, 3, 64, 64)), torch.zeros((0, 6)))
    assert parts["box"] == 0 and parts["angle"] == 0 and parts["obj"] > 0
    total.backward()


def test_loss_weights_scale_their_terms():
    torch.manual_seed(0)
    m = build("n", img_size=64)
    out = m(torch.rand(1, 3, 64, 64))
    t = torch.tensor([[0.0, 30.0, 30.0, 20.0, 6.0, -40.0]])
    _, base = CslYoloLoss(m.detect.anchors, m.detect.strides, 64)(out, t)
    _, twice = CslYoloLoss(m.detect.anchors, m.detect.strides, 64, weights=LossWeights(box=0.1, angle=1.0))(out, t)
    assert twice["box"] == pytest.approx(2 * base["box"]) and twice["angle"] == pytest.approx(2 * base["angle"])
    assert twice["obj"] == pytest.approx(base["obj"])


def test_loss_falls_when_overfitting_a_handful_of_images(tmp_path):
    torch.set_num_threads(1)
    torch.manual_seed(0)
    root = make_dataset(tmp_path / "d", n_scenes=4, seed=11, width=128, height=96)
    ds = GraspDataset(root, 96)
    imgs, targets = collate([ds[i] for i in range(4)])
    m = build("n", img_size=96)
    m.train()
    loss_fn = CslYoloLoss(m.detect.anchors, m.detect.strides, 96, radius=6)
    opt = torch.optim.Adam(_param_groups(m, 5e-4), lr=2e-3, betas=(0.937, 0.999))
    history = []
    for _ in range(30):
        loss, parts = loss_fn(m(imgs), targets)
        opt.zero_grad()
        loss.backward()
        opt.step()
        history.append((loss.item(), parts))
    first, last = history[0], history[-1]
    assert last[0] < 0.6 * first[0], [round(h[0], 3) for h in history]
    assert last[1]["angle"] < 0.6 * first[1]["angle"]
    assert last[1]["box"] < first[1]["box"]
