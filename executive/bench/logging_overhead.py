"""`executive bench logging`: the cost of the MCAP log on a twin run (same seed with and without it).

Two measures: the wall-time overhead against the twin, which ticks far faster than real time, and the log's own cost
per tick, which is what the log adds to a real tick (50 ms at the runs' 20 Hz)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

TREES = Path(__file__).resolve().parents[2] / "trees"


def register(subparsers) -> None:
    p = subparsers.add_parser("logging", help="wall-time overhead and size of the MCAP log")
    p.add_argument("--seeds", type=int, default=2, help="episodes (seeds from --seed)")
    p.add_argument("--seed", type=int, default=3_200_000)
    p.add_argument("--objects", type=int, default=3)
    p.add_argument(
        "--repeats", type=int, default=3,
        help="runs of each episode with and without the log, taken in turns; the fastest of each counts",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from executive.bench.stats import summary_ms
    from executive.commands.options import positive
    from executive.twin_run import run_twin_episode

    positive(args.seeds, "--seeds")
    positive(args.repeats, "--repeats")
    tree = TREES / "unstack_oracle.xml"
    objects = (args.objects, args.objects)
    with_log = without = 0.0
    size = removed = 0
    log_ms: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.seeds):
            seed = args.seed + k
            path = Path(tmp) / f"{seed}.mcap"
            # The same episode, with and without its log in turns: this machine's speed drifts by tens of
            # per cent over seconds, and the fastest of a few runs is the one least disturbed by that drift.
            fastest_without = fastest_with = float("inf")
            for _ in range(args.repeats):
                a = run_twin_episode(tree, seed, objects, write_log=False)
                b, timings = run_twin_episode(tree, seed, objects, log_path=path, return_timings=True)
                log_ms.extend(timings["log_ms"])
                fastest_without = min(fastest_without, a.wall_s)
                fastest_with = min(fastest_with, b.wall_s)
            without += fastest_without
            with_log += fastest_with
            size += path.stat().st_size
            removed += b.removed
    result = {
        "overhead_pct": round(100.0 * (with_log - without) / without, 2),
        "mb_per_object": round(size / 1e6 / max(1, removed), 3),
        "wall_s_with_log": round(with_log, 2),
        "wall_s_without_log": round(without, 2),
        "log_ms_per_tick": summary_ms(log_ms),
        "episodes": args.seeds,
        "repeats": args.repeats,
    }
    print(json.dumps(result) if args.json else result)
    return 0
