"""Statistics for comparing trees on the same seeded piles (`executive bench compare`).

Picks are not independent: one pile's picks share its objects, its perception and its mistakes (a
set-back is followed by more picks of the same pile). So every interval here resamples whole piles
(a cluster bootstrap), and two trees are compared pile by pile on the piles both ran (paired).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.stats import binomtest

DEFAULT_RESAMPLES = 10_000


def _resampled_piles(n: int, seed: int, resamples: int) -> np.ndarray:
    """(resamples, n) pile indices drawn with replacement: the same seed draws the same piles."""
    return np.random.default_rng(seed).integers(0, n, size=(resamples, n))


def bootstrap_ratio_ci(numerators: Sequence[float], denominators: Sequence[float], seed: int = 0,
                       resamples: int = DEFAULT_RESAMPLES) -> tuple[float, float]:
    """95 % interval of sum(numerators) / sum(denominators) with the piles resampled with replacement
    (pile k contributes numerators[k] / denominators[k]). A resample with no denominator counts as 0."""
    num = np.asarray(numerators, dtype=float)
    den = np.asarray(denominators, dtype=float)
    if num.size == 0:
        return (0.0, 0.0)
    idx = _resampled_piles(num.size, seed, resamples)
    n, d = num[idx].sum(axis=1), den[idx].sum(axis=1)
    ratios = np.divide(n, d, out=np.zeros_like(n), where=d > 0)
    lo, hi = np.percentile(ratios, [2.5, 97.5])
    return (float(lo), float(hi))


def bootstrap_sum_ci(values: Sequence[float], seed: int = 0,
                     resamples: int = DEFAULT_RESAMPLES) -> tuple[float, float]:
    """95 % interval of sum(values) with the piles resampled with replacement: for per-pile
    differences between two trees, how far the total difference could move on another 100 piles."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return (0.0, 0.0)
    lo, hi = np.percentile(v[_resampled_piles(v.size, seed, resamples)].sum(axis=1), [2.5, 97.5])
    return (float(lo), float(hi))


def sign_test_p(a_worse: int, b_worse: int) -> float:
    """Two-sided exact sign test: the chance of a split at least this uneven between piles where A did
    worse and piles where B did, if neither tree were better (ties left out). 1.0 when no pile differs."""
    n = a_worse + b_worse
    return 1.0 if n == 0 else float(binomtest(a_worse, n, 0.5).pvalue)
