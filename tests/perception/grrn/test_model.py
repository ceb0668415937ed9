"""GrRN's network: the paper config runs forward and backward; the parts do what they claim."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import torch
import torch.nn.functional as F

from perception.grrn.adjacency_head import AdjacencyHead
from perception.grrn.backbone import BasicBlock, Bottleneck, ResNet
from perception.grrn.config import CONFIGS, GrrnConfig, get_config
from perception.grrn.deformable_attention import MSDeformAttn, ms_deform_attn
from perception.grrn.grrn import build, feature_shapes, token_count
from tests.perception.grrn.conftest import small_config


def test_paper_config_is_the_papers():
    cfg = get_config("paper")
    assert (cfg.depth, cfg.hidden, cfg.heads, cfg.points, cfg.enc_layers, cfg.dec_layers, cfg.queries, cfg.levels) == (
        50,
        256,
        8,
        4,
        6,
        6,
        300,
        4,
    )
    assert cfg.cls_loss == "ce" and cfg.no_object_weight == 0.01
    assert cfg.adj_hidden_layers == 3


def test_paper_config_forward_and_backward_on_cpu():
    # The real paper network; only the input is shrunk so that CPU time stays small.
    cfg = replace(get_config("paper"), input_width=128, input_height=96).with_categories([f"c{i}" for i in range(31)])
    torch.manual_seed(0)
    model = build(cfg)
    assert isinstance(model.backbone.layer1[0], Bottleneck)
    assert len(model.transformer.encoder) == 6 and len(model.transformer.decoder) == 6
    out = model(torch.rand(1, 3, 96, 128))
    assert out["pred_logits"].shape == (1, 300, 32)  # 31 classes + "no object"
    assert out["pred_boxes"].shape == (1, 300, 4)
    assert out["adj_logits"].shape == (1, 300, 300)
    assert len(out["aux_outputs"]) == 5
    loss = out["pred_logits"].logsumexp(-1).mean() + out["pred_boxes"].mean() + out["adj_logits"].sigmoid().mean()
    loss.backward()
    for name in (
        "backbone.conv1.weight",
        "transformer.encoder.0.self_attn.value_proj.weight",
        "adjacency_head.token_conv.weight",
    ):
        grad = dict(model.named_parameters())[name].grad
        assert grad is not None and torch.isfinite(grad).all() and grad.abs().sum() > 0, name
    # The adjacency head's MLPs take h + 4 = 260 inputs, as §4.1 says.
    assert model.adjacency_head.mlp1.layers[0].in_features == 260
    assert len(model.adjacency_head.mlp1.layers) == 4  # 3 hidden layers + output


def test_twin_small_builds_and_runs():
    cfg = get_config("twin-small").with_categories(["a", "b"])
    model = build(cfg).eval()
    assert isinstance(model.backbone.layer1[0], BasicBlock)
    with torch.no_grad():
        out = model(torch.rand(1, 3, cfg.input_height, cfg.input_width))
    assert out["pred_logits"].shape == (1, cfg.queries, 2)
    assert out["adj_logits"].shape == (1, cfg.queries, cfg.queries)


def test_wrong_input_size_is_a_clear_error(small_cfg):
    model = build(small_cfg)
    with pytest.raises(ValueError, match=r"\(B, 3, 96, 128\)"):
        model(torch.rand(1, 3, 100, 128))


def test_resnet_depths_widths_and_strides():
    x = torch.rand(1, 3, 64, 96)
    for depth, width, block in ((18, 0.5, BasicBlock), (34, 0.25, BasicBlock), (50, 0.25, Bottleneck)):
        net = ResNet(depth, width, "group")
        assert isinstance(net.layer2[0], block)
        feats = net(x)
        assert [tuple(f.shape[2:]) for f in feats] == [(8, 12), (4, 6), (2, 3)]
        assert [f.shape[1] for f in feats] == net.num_channels
    assert ResNet(34).layer3.__len__() == 6
    with pytest.raises(ValueError, match="depth 101"):
        ResNet(101)


def test_feature_shapes_match_the_network(small_cfg):
    model = build(small_cfg)
    srcs = model.input_proj(model.backbone(torch.rand(1, 3, 96, 128)))
    assert [tuple(s.shape[2:]) for s in srcs] == feature_shapes(small_cfg)
    assert len(srcs) == 4 and srcs[3].shape[2:] == (2, 2)  # the 4th level: a stride-2 conv on the 3rd
    assert token_count(small_cfg) == sum(h * w for h, w in feature_shapes(small_cfg))


def _naive_bilinear(value: torch.Tensor, x: float, y: float) -> torch.Tensor:
    """value (D, H, W) sampled at normalised (x, y), zeros outside, pixel centres at (k + 0.5)/size."""
    d, h, w = value.shape
    px, py = x * w - 0.5, y * h - 0.5
    x0, y0 = math.floor(px), math.floor(py)
    out = torch.zeros(d)
    for yy in (y0, y0 + 1):
        for xx in (x0, x0 + 1):
            if 0 <= xx < w and 0 <= yy < h:
                out += value[:, yy, xx] * (1 - abs(px - xx)) * (1 - abs(py - yy))
    return out


@pytest.mark.parametrize("gradient", [True, False], ids=["training: grid_sample", "inference: embedding_bag"])
def test_deformable_attention_core_matches_a_naive_loop(gradient):
    torch.manual_seed(0)
    shapes = [(4, 5), (2, 3)]
    n, m, d, lq, p = 2, 2, 3, 3, 2
    value = torch.randn(n, sum(h * w for h, w in shapes), m, d, requires_grad=gradient)
    loc = torch.rand(n, lq, m, len(shapes), p, 2) * 1.2 - 0.1  # some samples fall outside the map
    weights = torch.rand(n, lq, m, len(shapes), p).flatten(-2).softmax(-1).view(n, lq, m, len(shapes), p)
    out = ms_deform_attn(value, shapes, loc, weights).detach()
    value = value.detach()
    starts = [0, shapes[0][0] * shapes[0][1]]
    for b in range(n):
        for q in range(lq):
            for head in range(m):
                acc = torch.zeros(d)
                for lvl, (h, w) in enumerate(shapes):
                    v = value[b, starts[lvl] : starts[lvl] + h * w, head].T.reshape(d, h, w)
                    for k in range(p):
                        x, y = loc[b, q, head, lvl, k].tolist()
                        acc += weights[b, q, head, lvl, k] * _naive_bilinear(v, x, y)
                assert torch.allclose(out[b, q, head * d : (head + 1) * d], acc, atol=1e-5)


def test_deformable_attention_core_gives_the_same_sums_with_and_without_gradients_and_ignores_nan_samples():
    torch.manual_seed(1)
    shapes = [(24, 32), (12, 16), (6, 8), (3, 4)]
    n, m, d, lq, p = 1, 4, 8, 50, 4
    value = torch.randn(n, sum(h * w for h, w in shapes), m, d)
    loc = torch.rand(n, lq, m, len(shapes), p, 2) * 1.2 - 0.1
    weights = torch.rand(n, lq, m, len(shapes), p).flatten(-2).softmax(-1).view(n, lq, m, len(shapes), p)
    trained = ms_deform_attn(value.requires_grad_(), shapes, loc, weights)
    assert trained.requires_grad  # the path that backpropagates
    with torch.inference_mode():
        inferred = ms_deform_attn(value, shapes, loc, weights)
        assert torch.allclose(trained.detach(), inferred, atol=1e-6)
        # A sample that lands nowhere counts zero, whatever its weight: as if its weight were zero.
        unweighted = weights.clone()
        unweighted[0, 0, 0, 0, 0] = 0.0
        expected = ms_deform_attn(value, shapes, loc, unweighted)
        assert not torch.allclose(expected, inferred, atol=1e-6)
        loc[0, 0, 0, 0, 0] = float("nan")
        assert torch.allclose(ms_deform_attn(value, shapes, loc, weights), expected, atol=1e-6)


def test_deformable_attention_initialisation():
    attn = MSDeformAttn(d_model=32, levels=2, heads=4, points=3)
    assert torch.count_nonzero(attn.attention_weights.weight) == 0
    assert torch.count_nonzero(attn.attention_weights.bias) == 0
    assert torch.count_nonzero(attn.sampling_offsets.weight) == 0
    offsets = attn.sampling_offsets.bias.view(4, 2, 3, 2)
    # Head k points along angle 2πk/4 (scaled to the unit square); point j lies j+1 steps out.
    expected = torch.tensor([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    for j in range(3):
        assert torch.allclose(offsets[:, 0, j], expected * (j + 1), atol=1e-6)
        assert torch.allclose(offsets[:, 1, j], expected * (j + 1), atol=1e-6)


def test_deformable_attention_with_box_references_samples_inside_the_box():
    # With zero-init weights every sample counts the same; a constant map gives back the constant
    # when every sampling location lies inside the map, which a centred box reference guarantees.
    attn = MSDeformAttn(d_model=8, levels=1, heads=2, points=2)
    with torch.no_grad():
        attn.value_proj.weight.zero_()
        attn.value_proj.bias.fill_(1.0)
        attn.output_proj.weight.copy_(torch.eye(8))
    query = torch.zeros(1, 1, 8)
    ref = torch.tensor([[[[0.5, 0.5, 0.5, 0.5]]]])
    out = attn(query, ref, torch.zeros(1, 6 * 6, 8), [(6, 6)])
    assert torch.allclose(out, torch.ones(1, 1, 8), atol=1e-5)
    with pytest.raises(ValueError, match="tokens"):
        attn(query, ref, torch.zeros(1, 35, 8), [(6, 6)])


def test_adjacency_head_is_the_papers_computation():
    torch.manual_seed(0)
    e, h, q = 12, 8, 5
    head = AdjacencyHead(tokens=e, hidden=h, queries=q)
    src, memory, boxes = torch.randn(2, e, h), torch.randn(2, e, h), torch.rand(2, q, 4)
    logits = head(src, memory, boxes)
    # By hand: residual sum, 1×1 conv over the token axis, concat boxes, two MLPs, product.
    w = head.token_conv.weight.view(q, e)
    i_a = torch.einsum("qe,beh->bqh", w, src + memory) + head.token_conv.bias.view(1, q, 1)
    i_a = torch.cat([i_a, boxes], -1)
    assert i_a.shape == (2, q, h + 4)

    def mlp(mod, x):
        for k, layer in enumerate(mod.layers):
            x = layer(x) if k == len(mod.layers) - 1 else F.relu(layer(x))
        return x

    expected = mlp(head.mlp1, i_a) @ mlp(head.mlp2, i_a).transpose(1, 2)
    assert torch.allclose(logits, expected, atol=1e-5)
    assert not torch.allclose(head.mlp1.layers[0].weight, head.mlp2.layers[0].weight)  # independent MLPs
    with pytest.raises(ValueError, match="built for 12 encoder tokens"):
        head(torch.randn(1, 13, h), torch.randn(1, 13, h), torch.rand(1, q, 4))


def test_box_refinement_changes_reference_points(small_cfg):
    plain = build(replace(small_cfg, box_refine=False))
    refined = build(small_cfg)
    assert len(plain.bbox_embed) == 1 and len(refined.bbox_embed) == small_cfg.dec_layers
    out = refined(torch.rand(1, 3, 96, 128))
    assert out["pred_boxes"].min() >= 0 and out["pred_boxes"].max() <= 1


def test_config_validation_and_round_trip():
    cfg = small_config()
    assert GrrnConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="unknown GrRN config field"):
        GrrnConfig.from_dict({**cfg.to_dict(), "colour": 1})
    with pytest.raises(ValueError, match="'depth'"):
        GrrnConfig.from_dict({**cfg.to_dict(), "depth": 101})
    with pytest.raises(ValueError, match="unknown GrRN config 'huge'"):
        get_config("huge")
    assert set(CONFIGS) == {"paper", "twin-small"}
    with pytest.raises(ValueError, match="no categories"):
        build(get_config("twin-small"))
