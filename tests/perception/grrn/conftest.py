"""Fixtures for the GrRN tests: a synthetic twin-layout dataset and a small, fast config."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from perception.grrn.config import GrrnConfig, get_config
from tests.perception.grrn.synthetic import CATEGORIES, make_dataset


@pytest.fixture(autouse=True)
def _one_thread():
    # The machine's cores are shared; one thread keeps the tests from starving other work.
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.fixture(scope="session")
def piles(tmp_path_factory):
    """8 synthetic scenes of 2–4 stacked rectangles, 640×480, in the twin's folder layout."""
    return make_dataset(tmp_path_factory.mktemp("piles"), scenes=8, seed=7)


def small_config(**changes) -> GrrnConfig:
    """twin-small at a 128×96 input with 10 queries: the real modules, a fraction of the cost."""
    cfg = replace(get_config("twin-small"), input_width=128, input_height=96, queries=10, dropout=0.0)
    return replace(cfg, **changes).with_categories(CATEGORIES)


@pytest.fixture
def small_cfg() -> GrrnConfig:
    return small_config()
