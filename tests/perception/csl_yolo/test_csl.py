"""Circular smooth labels: encode/decode round trip, windows, and wrap-around at ±90°."""

import pytest
import torch

from perception.csl_yolo import csl


def test_round_trip_every_integer_angle():
    thetas = torch.arange(-90, 90, dtype=torch.float32)
    for window in ("gaussian", "triangle"):  # peaked windows decode exactly
        for r in (1, 2, 4, 6, 8):
            labels = csl.encode(thetas, r, window)
            assert labels.shape == (180, 180)
            torch.testing.assert_close(csl.decode(labels), thetas)
    # a rectangular window is flat: arg-max lands somewhere inside it (circularly)
    decoded = csl.decode(csl.encode(thetas, 6, "rectangular"))
    d = torch.remainder(decoded - thetas + 90, 180) - 90
    assert bool((d.abs() < 6).all())


def test_gaussian_values_by_hand():
    v = csl.encode(0.0, 6, "gaussian")
    assert v[90] == pytest.approx(1.0)  # bin 90 is θ = 0°
    assert v[95] == pytest.approx(torch.exp(torch.tensor(-25 / 72)).item())
    assert v[84] == 0 and v[96] == 0  # |d| = 6 is outside: the window is strict, θ − r < x < θ + r
    assert int((v > 0).sum()) == 11  # d ∈ {−5, …, 5}


def test_triangle_and_rectangular_windows():
    t = csl.encode(10.0, 4, "triangle")
    assert t[100] == pytest.approx(1.0) and t[101] == pytest.approx(0.75) and t[103] == pytest.approx(0.25)
    assert t[104] == 0
    rect = csl.encode(10.0, 4, "rectangular")
    assert rect[97:104].tolist() == [1.0] * 7 and rect[96] == 0 and rect[104] == 0


def test_wrap_around_minus_90_and_89_are_neighbours():
    lo, hi = csl.encode(-90.0, 6), csl.encode(89.0, 6)
    assert lo[179] == pytest.approx(hi[178])  # 89° is 1° from −90°, as 88° is 1° from 89°
    assert lo[179] > 0.98 and hi[0] > 0.98
    assert lo[175] > 0 and hi[4] > 0  # the window continues across the boundary
    # the labels of −90° and 89° overlap strongly: neighbours, not opposite ends
    assert float((lo * hi).sum()) > 0.8 * float((lo * lo).sum())
    torch.testing.assert_close(csl.circular_distance(torch.tensor(-90.0))[179], torch.tensor(-1.0, dtype=torch.float64))


def test_angles_outside_the_range_wrap():
    torch.testing.assert_close(csl.encode(90.0), csl.encode(-90.0))
    torch.testing.assert_close(csl.encode(-100.0), csl.encode(80.0))


def test_fractional_angle_peaks_at_the_nearest_bin():
    assert csl.decode(csl.encode(12.4)) == 12 and csl.decode(csl.encode(12.6)) == 13


def test_bad_arguments():
    with pytest.raises(ValueError, match="window"):
        csl.encode(0.0, 6, "cosine")
    with pytest.raises(ValueError, match="radius"):
        csl.encode(0.0, 0)
    with pytest.raises(ValueError, match="180"):
        csl.decode(torch.zeros(3, 90))
