"""`executive train grrn-decoder`: fine-tune GrRN's decoder and heads on cached encoder features.

    executive train grrn-decoder --init WEIGHTS --data DIR --out FILE.safetensors [--cache DIR]
                                 [--variants 4] [--epochs 10] [--batch-size 8] [--lr 1e-4] [--seed 0]

The backbone and encoder of --init stay as they are; their outputs for every training image, under
--variants draws of the augmentation, are computed once into --cache (default FILE-cache/ beside --out)
and reused by a later run with the same weights, data, variants and seed (perception.grrn.decoder_tuning).
Checkpoints go to FILE-checkpoints/ after every epoch; a rerun of the same command resumes from them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from executive.errors import UsageError


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "grrn-decoder", help="fine-tune GrRN's decoder and heads on cached encoder features (encoder frozen)"
    )
    parser.add_argument("--init", required=True, type=Path, help="GrRN weights to tune (e.g. the shipped ones)")
    parser.add_argument("--data", required=True, type=Path, help="twin dataset folder (with index.json)")
    parser.add_argument("--out", required=True, type=Path, help="weights file to write (.safetensors)")
    parser.add_argument("--cache", type=Path, help="feature cache folder (default: FILE-cache/ beside --out)")
    parser.add_argument("--variants", type=int, default=4, help="augmented copies of each image cached (default 4)")
    parser.add_argument("--epochs", type=int, default=10, help="passes over the cache (default 10)")
    parser.add_argument("--batch-size", type=int, default=8, help="cached images per step (default 8)")
    parser.add_argument("--lr", type=float, default=1e-4, help="AdamW learning rate, cosine to 1 %% (default 1e-4)")
    parser.add_argument("--seed", type=int, default=0, help="augmentation and shuffle seed (default 0)")
    parser.add_argument("--threads", type=int, help="torch CPU threads")
    parser.add_argument("--max-steps", type=int, help="stop every epoch after this many steps (smoke tests)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def options(args: argparse.Namespace):
    """Checked options; a bad value raises UsageError naming the option."""
    from perception.grrn.decoder_tuning import TuneOptions

    if not Path(args.init).is_file():
        raise UsageError(f"--init {args.init}: weights file is missing")
    if not (Path(args.data) / "index.json").is_file():
        raise UsageError(f"--data {args.data}: no index.json there (expected a twin dataset folder)")
    if Path(args.out).suffix != ".safetensors":
        raise UsageError(f"--out {args.out}: expected a file name ending in .safetensors")
    for name in ("variants", "epochs", "batch_size", "threads", "max_steps"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise UsageError(f"--{name.replace('_', '-')} {v}: expected a positive integer")
    if not 0 < args.lr < 1:
        raise UsageError(f"--lr {args.lr}: expected a learning rate in (0, 1)")
    out = Path(args.out)
    return TuneOptions(
        init=Path(args.init),
        data=Path(args.data),
        out=out,
        cache=args.cache or out.with_name(out.stem + "-cache"),
        variants=args.variants,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=args.seed,
        threads=args.threads,
        max_steps=args.max_steps,
        progress=not args.no_progress,
    )


def run(args: argparse.Namespace) -> int:
    from executive.commands.options import writable_dir
    from perception.grrn.decoder_tuning import tune

    opts = options(args)
    writable_dir(str(opts.out.resolve().parent), "--out")
    try:
        card = tune(opts)
    except FloatingPointError as e:  # the run diverged: a failed task, not bad input
        print(f"executive train grrn-decoder: {e}", file=sys.stderr)
        return 1
    except ValueError as e:  # unreadable weights, scenes, a cache or checkpoint that does not fit
        raise UsageError(str(e)) from None
    tuning = card["training"]["decoder_tuning"]
    print(json.dumps({"weights": str(opts.out), "decoder_tuning": {k: v for k, v in tuning.items() if k != "history"}}))
    return 0
