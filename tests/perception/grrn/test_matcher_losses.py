"""Hungarian matching and the losses of eq. 4–8, on hand-made predictions whose answers are known."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from perception.grrn.box_ops import box_cxcywh_to_xyxy, box_xyxy_to_cxcywh, generalized_box_iou
from perception.grrn.losses import GrrnLoss, adjacency_bce, sigmoid_focal_loss
from perception.grrn.matcher import HungarianMatcher
from tests.perception.grrn.conftest import small_config

BOXES = torch.tensor([[0.2, 0.2, 0.1, 0.1], [0.7, 0.3, 0.2, 0.2], [0.5, 0.8, 0.3, 0.1]])


def _outputs(queries: int, classes: int, where: dict[int, tuple[int, int]]):
    """Logits very negative except query q → class c at +8; boxes of q = BOXES[gt] for where[q] = (gt, c)."""
    logits = torch.full((1, queries, classes), -8.0)
    boxes = torch.tensor([[0.5, 0.5, 0.05, 0.05]]).repeat(queries, 1)
    for q, (g, c) in where.items():
        logits[0, q, c] = 8.0
        boxes[q] = BOXES[g]
    return {"pred_logits": logits, "pred_boxes": boxes[None]}


def test_matcher_recovers_the_permutation():
    targets = [{"labels": torch.tensor([0, 1, 2]), "boxes": BOXES}]
    out = _outputs(6, 3, {4: (0, 0), 1: (1, 1), 5: (2, 2)})
    for cls_loss in ("focal", "ce"):
        logits = (
            out["pred_logits"] if cls_loss == "focal" else torch.cat([out["pred_logits"], torch.zeros(1, 6, 1)], -1)
        )
        ((q, t),) = HungarianMatcher(cls_loss=cls_loss)(
            {"pred_logits": logits, "pred_boxes": out["pred_boxes"]}, targets
        )
        assert t.tolist() == [0, 1, 2]
        assert q.tolist() == [4, 1, 5]


def test_matcher_uses_the_class_when_boxes_tie():
    # Two queries on the same box; only the class cost tells which one is object 0 (class 2).
    targets = [{"labels": torch.tensor([2]), "boxes": BOXES[:1]}]
    out = _outputs(2, 3, {0: (0, 1), 1: (0, 2)})
    ((q, _),) = HungarianMatcher()(out, targets)
    assert q.tolist() == [1]


def test_matcher_with_no_objects_and_too_many_objects():
    out = _outputs(2, 3, {})
    ((q, t),) = HungarianMatcher()(out, [{"labels": torch.zeros(0, dtype=torch.int64), "boxes": torch.zeros(0, 4)}])
    assert len(q) == len(t) == 0
    with pytest.raises(ValueError, match="only 2 queries"):
        HungarianMatcher()(out, [{"labels": torch.tensor([0, 1, 2]), "boxes": BOXES}])


def test_giou_and_box_conversions():
    a = torch.tensor([[0.0, 0.0, 2.0, 2.0]])
    b = torch.tensor([[1.0, 1.0, 3.0, 3.0], [4.0, 0.0, 5.0, 1.0]])
    g = generalized_box_iou(a, b)
    assert g[0, 0] == pytest.approx(1 / 7 - (9 - 7) / 9)  # IoU 1/7, enclosing 9, union 7
    assert g[0, 1] == pytest.approx(0 - (10 - 5) / 10)
    assert torch.allclose(box_cxcywh_to_xyxy(box_xyxy_to_cxcywh(b)), b)


def test_adjacency_loss_excludes_the_diagonal_and_unmatched_queries():
    adjacency = torch.tensor([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])  # 0 on 1, 1 on 2
    targets = [{"adjacency": adjacency}]
    indices = [(torch.tensor([3, 0, 2]), torch.tensor([0, 1, 2]))]  # gt k ↔ query indices[k]
    logits = torch.zeros(1, 5, 5)
    base = adjacency_bce(logits, indices, targets)
    assert base == pytest.approx(torch.log(torch.tensor(2.0)).item())  # all 6 off-diagonal at p = 0.5
    changed = logits.clone()
    for q in (3, 0, 2):
        changed[0, q, q] = 50.0  # diagonal: must not count
    changed[0, 1, :] = -30.0  # unmatched query 1: must not count
    changed[0, 4, 4] = 7.0
    assert adjacency_bce(changed, indices, targets) == pytest.approx(base.item())
    # Perfect off-diagonal logits at the matched rows/cols give (almost) zero loss.
    perfect = torch.full((1, 5, 5), -20.0)
    perfect[0, 3, 0] = 20.0  # query of gt 0 rests on the query of gt 1
    perfect[0, 0, 2] = 20.0  # gt 1 on gt 2
    assert adjacency_bce(perfect, indices, targets) < 1e-6
    # The transpose is wrong: a large loss.
    assert adjacency_bce(perfect.transpose(1, 2), indices, targets) > 5


def test_adjacency_loss_with_single_objects_keeps_the_graph():
    logits = torch.zeros(1, 3, 3, requires_grad=True)
    loss = adjacency_bce(logits, [(torch.tensor([1]), torch.tensor([0]))], [{"adjacency": torch.zeros(1, 1)}])
    assert loss.item() == 0.0
    loss.backward()  # no error: the zero is still connected to the logits
    assert logits.grad is not None


def test_focal_loss_is_small_when_right_and_large_when_wrong():
    target = torch.tensor([[[1.0, 0.0]]])
    right = sigmoid_focal_loss(torch.tensor([[[6.0, -6.0]]]), target, 1.0, 0.25, 2.0)
    wrong = sigmoid_focal_loss(torch.tensor([[[-6.0, 6.0]]]), target, 1.0, 0.25, 2.0)
    assert right < 1e-4 < 1.0 < wrong


@pytest.mark.parametrize("cls_loss", ["focal", "ce"])
def test_total_loss_parts_and_auxiliary_layers(cls_loss):
    cfg = replace(small_config(), cls_loss=cls_loss).with_categories(["a", "b", "c"])
    criterion = GrrnLoss(cfg)
    targets = [{"labels": torch.tensor([0, 1, 2]), "boxes": BOXES, "adjacency": torch.zeros(3, 3)}]
    good = _outputs(6, 3, {4: (0, 0), 1: (1, 1), 5: (2, 2)})
    if cls_loss == "ce":  # no-object logit high for the unmatched queries, low for the matched ones
        extra = torch.full((1, 6, 1), 8.0)
        extra[0, [4, 1, 5]] = -8.0
        good["pred_logits"] = torch.cat([good["pred_logits"], extra], -1)
    good["adj_logits"] = torch.full((1, 6, 6), -20.0)
    bad = {k: (v + 0.3 if k == "pred_boxes" else v) for k, v in good.items()}
    bad["pred_boxes"] = bad["pred_boxes"].clamp(0, 1)
    parts = criterion({**good, "aux_outputs": []}, targets)
    assert set(parts) >= {"loss", "cls", "l1", "giou", "adj", "indices"}
    assert parts["l1"] < 1e-6 and parts["giou"] < 1e-6 and parts["adj"] < 1e-6 and parts["cls"] < 0.01
    with_aux = criterion(
        {**good, "aux_outputs": [{"pred_logits": bad["pred_logits"], "pred_boxes": bad["pred_boxes"]}]}, targets
    )
    assert with_aux["loss"] > parts["loss"] + 1.0  # the wrong auxiliary layer is penalised too
    no_adj = criterion(
        {**good, "adj_logits": torch.full((1, 6, 6), 20.0), "aux_outputs": []}, targets, with_adjacency=False
    )
    assert "adj" not in no_adj and no_adj["loss"] == pytest.approx(parts["loss"].item(), abs=1e-5)


def test_ce_loss_weights_no_object_at_one_percent():
    cfg = replace(small_config(), cls_loss="ce").with_categories(["a"])
    criterion = GrrnLoss(cfg)
    assert criterion.empty_weight.tolist() == pytest.approx([1.0, 0.01])
