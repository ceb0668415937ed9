"""`executive train csl-yolo`: train the grasp detector on a twin dataset (see perception.csl_yolo.train).

    executive train csl-yolo --data DIR --size n|s --radius 6 --out FILE.safetensors [--resume]
                             [--epochs N] [--img 320] [--checkpoint-dir DIR] [--threads 1]

Under `torchrun --nproc_per_node K` the same code trains with DDP (gloo); prefer
`torchrun -m perception.csl_yolo.train …`, which takes the same options.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from executive.errors import UsageError


def register(subparsers) -> None:
    from perception.csl_yolo.options import add_arguments

    parser = subparsers.add_parser("csl-yolo", help="train CSL-YOLO (oriented grasp rectangles)")
    add_arguments(parser)
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import torch

    from perception.csl_yolo.options import args_from_namespace
    from perception.csl_yolo.train import train
    from perception.dataset.layout import DatasetIndex

    try:
        targs = args_from_namespace(args)
    except ValueError as e:
        raise UsageError(str(e)) from None
    if args.threads < 1:
        raise UsageError(f"--threads: must be at least 1, got {args.threads}")
    try:
        DatasetIndex.load(targs.data)
    except ValueError as e:
        raise UsageError(f"--data: {e}") from None
    out_dir = Path(targs.out).resolve().parent
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out: cannot create directory {str(out_dir)!r} ({e.strerror})") from None
    if not os.access(out_dir, os.W_OK):
        raise UsageError(f"--out: directory {str(out_dir)!r} is not writable")
    torch.set_num_threads(args.threads)
    try:
        summary = train(targs)
    except ValueError as e:  # unreadable scene files, a checkpoint that does not fit, …
        raise UsageError(str(e)) from None
    if int(os.environ.get("RANK", "0")) == 0:
        print(json.dumps(summary))
    return 0
