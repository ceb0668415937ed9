"""Running a network on a fixed number of torch threads.

torch splits a convolution's or a matrix product's sums across its intra-op threads, so the same image
gives scores that differ in the last bits with the thread count (about 1e-7 for GrRN's between 1 and 2
threads). A score or a probability that lands just the other side of a threshold changes a decision, and
from there the whole run: pile 3,300,006 of the benchmark ran 4,012 ticks with one insecure pick on one
thread and 5,000 ticks with none on two. A detector given `threads` runs every forward pass on exactly
that many, whatever the caller's setting (OMP_NUM_THREADS, the machine's core count), and puts the
caller's back afterwards.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch


def check_threads(threads: int | None) -> int | None:
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads {threads!r}: expected a whole number ≥ 1, or None for torch's own setting")
    return threads


@contextmanager
def torch_threads(threads: int | None) -> Iterator[None]:
    """The block runs on `threads` intra-op threads (None: as the caller has it)."""
    previous = torch.get_num_threads()
    if threads is not None and threads != previous:
        torch.set_num_threads(threads)
    try:
        yield
    finally:
        if torch.get_num_threads() != previous:
            torch.set_num_threads(previous)
