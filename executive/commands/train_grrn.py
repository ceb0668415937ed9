"""`executive train grrn`: train GrRN (detector + adjacency head) on a twin dataset.

    executive train grrn --data DIR --config twin-small --out FILE.safetensors [--resume]
                         [--epochs N] [--batch-size B] [--workers W] [--checkpoint-dir DIR]
                         [--threads T] [--set KEY=VALUE …]

Checkpoints go to --checkpoint-dir (default FILE-checkpoints/ beside --out) after every epoch;
--resume continues from the last one. Under `torchrun --nproc-per-node K` the same code trains
with DDP over gloo; use `torchrun -m perception.grrn.train …`, which takes the same options.
Also runnable alone: `python -m executive.commands.train_grrn --data …`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from executive.errors import UsageError


def register(subparsers) -> None:
    from perception.grrn.train import add_arguments

    parser = subparsers.add_parser("grrn", help="train GrRN (objects + stacking relations)")
    add_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from perception.grrn.train import options_from_args, train

    try:
        opts = options_from_args(args)
    except ValueError as e:
        raise UsageError(str(e)) from None
    try:
        opts.out.resolve().parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out: cannot create the folder of {opts.out} ({e.strerror})") from None
    try:
        card = train(opts)
    except FloatingPointError as e:  # the run diverged: a failed task, not bad input
        print(f"executive train grrn: {e}", file=sys.stderr)
        return 1
    except ValueError as e:  # unreadable scene files, weights or a checkpoint that does not fit, …
        raise UsageError(str(e)) from None
    if int(os.environ.get("RANK", "0")) == 0:
        print(
            json.dumps(
                {"weights": str(opts.out), "training": {k: v for k, v in card["training"].items() if k != "history"}}
            )
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="executive train")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["grrn", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except UsageError as e:
        print(f"executive train grrn: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
