"""Parsing helpers for command-line options shared by several commands (errors → UsageError)."""

from __future__ import annotations

import os
from pathlib import Path

from executive.errors import UsageError

# An episode stops after this many ticks (20 Hz: 400 s of sim time); `executive run` and `bench unstack` default
# to it. A 6-object benchmark pile with retries and the release's shake-off took up to 6,080.
DEFAULT_MAX_TICKS = 8000


def parse_range(text: str, option: str) -> tuple[int, int]:
    """'3:6' → (3, 6); a single number N → (N, N)."""
    try:
        lo, _, hi = text.partition(":")
        lo_i, hi_i = int(lo), int(hi) if hi else int(lo)
    except ValueError:
        raise UsageError(f"{option}: expected MIN:MAX with whole numbers, got {text!r}") from None
    if lo_i < 1:
        raise UsageError(f"{option}: MIN must be at least 1, got {lo_i}")
    if lo_i > hi_i:
        raise UsageError(f"{option}: MIN ({lo_i}) is greater than MAX ({hi_i})")
    return lo_i, hi_i


def positive(value: int, option: str) -> int:
    if value < 1:
        raise UsageError(f"{option}: must be at least 1, got {value}")
    return value


def writable_dir(path: str, option: str) -> Path:
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"{option}: cannot create directory {path!r} ({e.strerror})") from None
    if not os.access(p, os.W_OK):
        raise UsageError(f"{option}: directory {path!r} is not writable")
    return p


def parse_seeds(text: str, option: str) -> list[int]:
    """'5,7,9' or a file with one seed per line ('#' comments and blank lines skipped) → [5, 7, 9]; each seed
    a whole number ≥ 0, none twice."""
    path = Path(text)
    if path.is_file():
        items = []
        for number, line in enumerate(path.read_text().splitlines(), 1):
            line = line.split("#", 1)[0].strip()
            if line:
                items.append((f"{path}:{number}", line))
    else:
        items = [(f"item {k}", item.strip()) for k, item in enumerate(text.split(","), 1)]
    seeds: list[int] = []
    for where, item in items:
        try:
            seed = int(item)
        except ValueError:
            raise UsageError(f"{option}: {where}: expected a whole-number seed, got {item!r}") from None
        if seed < 0:
            raise UsageError(f"{option}: {where}: a seed must be at least 0, got {seed}")
        if seed in seeds:
            raise UsageError(f"{option}: {where}: seed {seed} is given twice")
        seeds.append(seed)
    if not seeds:
        raise UsageError(f"{option}: no seeds in {text!r}")
    return seeds

