"""`executive bench dataset`: scenes per second of the dataset generator at 640×480."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from executive.commands.options import parse_range, positive


def register(subparsers) -> None:
    p = subparsers.add_parser("dataset", help="dataset generation speed")
    p.add_argument("--scenes", type=int, default=40)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=9_000_000)
    p.add_argument("--objects", default="2:5")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from twin.dataset import generate
    from twin.scene import PileConfig

    positive(args.scenes, "--scenes")
    positive(args.workers, "--workers")
    config = PileConfig(objects=parse_range(args.objects, "--objects"))
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        generate(Path(tmp), args.scenes, args.seed, config, workers=args.workers, progress=not args.json)
        elapsed = time.perf_counter() - start
    result = {"scenes_per_s": args.scenes / elapsed, "scenes": args.scenes, "workers": args.workers, "seconds": elapsed}
    print(
        json.dumps(result)
        if args.json
        else f"{result['scenes_per_s']:.2f} scenes/s ({args.scenes} scenes, {args.workers} workers)"
    )
    return 0
