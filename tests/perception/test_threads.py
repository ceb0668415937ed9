"""The networks of a run run on a fixed number of torch threads, whatever the caller's setting, and give the
caller's setting back."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from executive.context import INFERENCE_THREADS, ModelCache
from perception.csl_yolo.detector import GraspDetector
from perception.csl_yolo.model import build as build_csl_yolo
from perception.grrn.detector import GrrnDetector
from perception.grrn.grrn import build as build_grrn
from perception.threads import check_threads, torch_threads
from tests.perception.grrn.conftest import small_config


@pytest.fixture
def two_threads():
    previous = torch.get_num_threads()
    torch.set_num_threads(2)
    yield
    torch.set_num_threads(previous)


def _recording_forward(model: torch.nn.Module, seen: list[int]) -> None:
    """Make the model note the torch thread count each forward pass runs on."""
    model.register_forward_pre_hook(lambda _module, _inputs: seen.append(torch.get_num_threads()))


def test_torch_threads_sets_the_count_for_the_block_and_puts_the_callers_back(two_threads):
    with torch_threads(1):
        assert torch.get_num_threads() == 1
    assert torch.get_num_threads() == 2
    with pytest.raises(RuntimeError), torch_threads(1):
        raise RuntimeError("a failing forward pass")
    assert torch.get_num_threads() == 2
    with torch_threads(None):
        assert torch.get_num_threads() == 2


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_a_thread_count_that_is_not_a_whole_number_of_at_least_one_is_refused(bad):
    with pytest.raises(ValueError, match="threads"):
        check_threads(bad)


def _grrn(threads):
    return GrrnDetector(build_grrn(small_config()), threads=threads), (96, 128, 3)


def _csl_yolo(threads):
    return GraspDetector(build_csl_yolo("n", img_size=64).eval(), threads=threads, conf_threshold=0.0), (64, 64, 3)


@pytest.mark.parametrize("make", [_grrn, _csl_yolo], ids=["grrn", "csl_yolo"])
def test_a_detector_runs_its_forward_pass_on_its_own_thread_count(two_threads, make):
    torch.manual_seed(0)
    detector, shape = make(1)
    seen: list[int] = []
    _recording_forward(detector.model, seen)
    detector.predict(np.random.default_rng(0).integers(0, 255, shape, dtype=np.uint8))
    assert seen == [1] and torch.get_num_threads() == 2


def test_without_a_thread_count_a_detector_runs_as_the_caller_has_it(two_threads):
    torch.manual_seed(0)
    detector, shape = _grrn(None)
    seen: list[int] = []
    _recording_forward(detector.model, seen)
    detector.predict(np.zeros(shape, np.uint8))
    assert seen == [2]


def test_a_runs_networks_are_loaded_with_the_fixed_thread_count():
    models = ModelCache()
    assert INFERENCE_THREADS == 1
    assert models.grrn().threads == INFERENCE_THREADS and models.csl_yolo().threads == INFERENCE_THREADS
