"""Small statistics helpers shared by the benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def summary_ms(values: list[float]) -> dict[str, float] | None:
    """{"median", "p95", "p99", "n"} of a list of milliseconds, or None when there is nothing to report."""
    if not values:
        return None
    a = np.asarray(values, dtype=float)
    return {
        "median": round(float(np.median(a)), 3),
        "p95": round(float(np.percentile(a, 95)), 3),
        "p99": round(float(np.percentile(a, 99)), 3),
        "n": int(a.size),
    }


def time_ms(fn: Callable[[], object], n: int) -> list[float]:
    """Wall milliseconds of n calls of fn, one value per call."""
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t) * 1e3)
    return out
