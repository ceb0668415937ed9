"""`executive bench logging`: the cost of the MCAP log on a twin run (same seed with and without it)."""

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
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from executive.commands.options import positive
    from executive.twin_run import run_twin_episode

    positive(args.seeds, "--seeds")
    tree = TREES / "unstack_oracle.xml"
    with_log = without = 0.0
    size = removed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.seeds):
            seed = args.seed + k
            a = run_twin_episode(tree, seed, (args.objects, args.objects), write_log=False)
            path = Path(tmp) / f"{seed}.mcap"
            b = run_twin_episode(tree, seed, (args.objects, args.objects), log_path=path)
            without += a.wall_s
            with_log += b.wall_s
            size += path.stat().st_size
            removed += b.removed
    result = {
        "overhead_pct": round(100.0 * (with_log - without) / without, 2),
        "mb_per_object": round(size / 1e6 / max(1, removed), 3),
        "wall_s_with_log": round(with_log, 2),
        "wall_s_without_log": round(without, 2),
        "episodes": args.seeds,
    }
    print(json.dumps(result) if args.json else result)
    return 0
