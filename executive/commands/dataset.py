"""`executive dataset generate`: seeded twin piles written as a training/evaluation dataset."""

from __future__ import annotations

import argparse
import json

from executive.commands.options import parse_range, positive, writable_dir
from executive.errors import UsageError


def register(subparsers) -> None:
    parser = subparsers.add_parser("dataset", help="generate twin datasets")
    sub = parser.add_subparsers(dest="dataset_command", required=True)
    gen = sub.add_parser("generate", help="write seeded stacked piles with exact labels")
    gen.add_argument("--out", required=True, help="output directory")
    gen.add_argument("--scenes", type=int, required=True, help="number of piles")
    gen.add_argument("--seed", type=int, default=0, help="scene k uses seed SEED + k")
    gen.add_argument("--objects", default="2:5", help="objects per pile, MIN:MAX (default 2:5, at most 10)")
    gen.add_argument("--workers", type=int, default=1, help="worker processes")
    gen.add_argument("--split", default="train", help="train | iw-test | ow-test (ow-test uses unseen shapes)")
    gen.add_argument("--categories", default="", help="comma-separated subset of the object categories")
    gen.add_argument("--no-randomize", action="store_true", help="turn domain randomisation off")
    gen.add_argument("--quiet", action="store_true", help="no progress bar")
    gen.set_defaults(func=run_generate)


def pile_config_from_args(args: argparse.Namespace):
    from twin.objects import CATEGORIES
    from twin.scene import MAX_OBJECTS, SPLITS, PileConfig

    objects = parse_range(args.objects, "--objects")
    if objects[1] > MAX_OBJECTS:
        raise UsageError(f"--objects: MAX must be at most {MAX_OBJECTS}, got {objects[1]}")
    if args.split not in SPLITS:
        raise UsageError(f"--split: expected one of {', '.join(SPLITS)}, got {args.split!r}")
    categories = tuple(c.strip() for c in args.categories.split(",") if c.strip()) or tuple(CATEGORIES)
    for c in categories:
        if c not in CATEGORIES:
            raise UsageError(f"--categories: unknown category {c!r}; expected some of {', '.join(CATEGORIES)}")
    return PileConfig(objects=objects, split=args.split, categories=categories, randomize=not args.no_randomize)


def run_generate(args: argparse.Namespace) -> int:
    from twin.dataset import generate

    positive(args.scenes, "--scenes")
    positive(args.workers, "--workers")
    config = pile_config_from_args(args)
    out = writable_dir(args.out, "--out")
    summary = generate(out, args.scenes, args.seed, config, workers=args.workers, progress=not args.quiet)
    print(json.dumps(summary))
    return 0
