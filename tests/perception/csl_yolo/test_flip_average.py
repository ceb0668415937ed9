"""Flip test-time averaging: the averaged outputs follow a flip of the input exactly (the mapping back is right)."""

import pytest
import torch

from perception.csl_yolo.flip_average import flip_averaged
from perception.csl_yolo.model import build

SIZE = 64


@pytest.fixture(scope="module")
def model():
    torch.set_num_threads(1)
    torch.manual_seed(3)
    return build("n", img_size=SIZE).eval()


def _mirrored_angles(logits: torch.Tensor) -> torch.Tensor:
    """Angle logits of θ → −θ: bin k (θ = k − 90°) goes to bin (180 − k) mod 180."""
    k = torch.arange(180)
    out = torch.empty_like(logits)
    out[..., (180 - k) % 180] = logits
    return out


@pytest.mark.parametrize("flip", ["horizontal", "vertical", "both"])
def test_averaged_outputs_of_a_flipped_image_are_the_flipped_outputs_of_the_image(model, flip):
    x = torch.rand(1, 3, SIZE, SIZE, generator=torch.Generator().manual_seed(0))
    dims = {"horizontal": [3], "vertical": [2], "both": [2, 3]}[flip]
    boxes, obj, ang = flip_averaged(model, x)
    fboxes, fobj, fang = flip_averaged(model, x.flip(dims))
    # Where the image's averaged outputs say a rectangle is, the flipped image's say its mirror image is.
    expected = boxes[0].clone()
    if flip in ("horizontal", "both"):
        expected[:, 0] = SIZE - expected[:, 0]
    if flip in ("vertical", "both"):
        expected[:, 1] = SIZE - expected[:, 1]
    expected_ang = _mirrored_angles(ang[0]) if flip != "both" else ang[0]
    for n in obj[0].topk(30).indices:
        # the flipped image's anchor nearest to the mirrored centre, among the anchors of the same shape
        d = (fboxes[0] - expected[n]).abs().sum(-1)
        m = int(d.argmin())
        assert float(d[m]) < 1e-3
        torch.testing.assert_close(fobj[0, m], obj[0, n], atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(fang[0, m], expected_ang[n], atol=1e-5, rtol=1e-5)


def test_averaging_gives_one_output_per_anchor_like_a_plain_pass(model):
    x = torch.rand(1, 3, SIZE, SIZE, generator=torch.Generator().manual_seed(1))
    with torch.inference_mode():
        plain = model.decode(model(x))
    averaged = flip_averaged(model, x)
    assert [t.shape for t in averaged] == [t.shape for t in plain]


def test_averaging_refuses_a_batch_and_a_non_square_input(model):
    with pytest.raises(ValueError, match="one image, got a batch of 2"):
        flip_averaged(model, torch.rand(2, 3, SIZE, SIZE))
    with pytest.raises(ValueError, match="square input, got 64×32"):
        flip_averaged(model, torch.rand(1, 3, 32, SIZE))
