"""Network layout: three scales, 5 + 180 outputs per anchor, sizes, BN fusion, config checks."""

import pytest
import torch

from perception.csl_yolo.model import SIZES, CslYoloConfig, build


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    torch.set_num_threads(1)


def test_outputs_per_scale_and_decoding():
    torch.manual_seed(0)
    m = build("n", img_size=128).eval()
    with torch.no_grad():
        out = m(torch.rand(2, 3, 128, 128))
    assert [tuple(o.shape) for o in out] == [(2, 3, 16, 16, 185), (2, 3, 8, 8, 185), (2, 3, 4, 4, 185)]
    boxes, obj, ang = m.decode(out)
    n = 3 * (16 * 16 + 8 * 8 + 4 * 4)
    assert boxes.shape == (2, n, 4) and obj.shape == (2, n) and ang.shape == (2, n, 180)
    assert bool((boxes[..., 2:] > 0).all())
    # centres lie near their cells: within [-0.5, 1.5] cells of the grid (YOLOv5's parametrisation)
    assert float(boxes[..., :2].min()) > -0.5 * 32 and float(boxes[..., :2].max()) < 128 + 0.5 * 32


def test_sizes_scale_width_and_depth():
    counts = {s: sum(p.numel() for p in build(s, img_size=64).parameters()) for s in ("n", "s")}
    assert 1.5e6 < counts["n"] < 2.5e6  # YOLOv5n is 1.9 M; the 180-way angle head adds a little
    assert counts["s"] > 3 * counts["n"]
    assert set(SIZES) >= {"n", "s"}


def test_fuse_keeps_outputs():
    torch.manual_seed(1)
    m = build("n", img_size=64)
    m.train()
    with torch.no_grad():
        m(torch.rand(4, 3, 64, 64))  # give the BNs non-trivial running statistics
    m.eval()
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        before = m(x)
        after = m.fuse()(x)
    for a, b in zip(before, after, strict=True):
        torch.testing.assert_close(a, b, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"size": "xl"}, "size"),
        ({"img_size": 100}, "multiple of 32"),
        ({"radius": 0}, "radius"),
        ({"window": "cos"}, "window"),
        ({"anchors": [[1, 2]]}, "anchors"),
        ({"num_angles": 90}, "180"),
    ],
)
def test_config_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CslYoloConfig(**kwargs)


def test_config_round_trip():
    c = CslYoloConfig(size="s", img_size=256, radius=4, window="triangle")
    assert CslYoloConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match="unknown"):
        CslYoloConfig.from_dict({**c.to_dict(), "depth": 3})
