"""`executive eval grrn`: the paper's relationship metrics (OR, OP, RR, RP, IA, IA-x) on a dataset.

    executive eval grrn --data DIR [--weights FILE] [--json] [--limit N] [--update-card]

prints {"OR": …, "OP": …, "RR": …, "RP": …, "IA": …, "IA_by_count": {"2": [correct, total], …},
"images": n, "objects_by_outcome": {"found": n, "low_score": n, "wrong_class": n, "loose_box": n,
"missed": n}} with --json (why objects are missed: perception.metrics.object_outcomes), a table
otherwise; --update-card stores the numbers in the weights' card under metrics[<dataset split>].
Also runnable alone: `python -m executive.commands.eval_grrn …`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from executive.errors import UsageError


def register(subparsers) -> None:
    parser = subparsers.add_parser("grrn", help="evaluate GrRN stacking-relationship detection")
    parser.add_argument("--data", required=True, help="twin dataset folder (e.g. iw-test)")
    parser.add_argument("--weights", default="", help="FILE.safetensors (default: perception/weights/grrn-twin-small)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--score-threshold", type=float, default=0.5, help="keep detections scoring ≥ this (0.5)")
    parser.add_argument("--limit", type=int, default=0, help="evaluate only the first N scenes (0: all)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    parser.add_argument("--update-card", action="store_true", help="write the metrics into the weights' card")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import torch

    from perception.grrn import weights as weights_io
    from perception.grrn.data import load_index
    from perception.grrn.detector import GrrnDetector
    from perception.grrn.evaluate import evaluate

    if args.limit < 0:
        raise UsageError(f"--limit: must not be negative, got {args.limit}")
    if args.threads < 1:
        raise UsageError(f"--threads: must be at least 1, got {args.threads}")
    if not 0.0 <= args.score_threshold <= 1.0:
        raise UsageError(f"--score-threshold: expected a value in [0, 1], got {args.score_threshold}")
    try:
        index = load_index(Path(args.data))
    except ValueError as e:
        raise UsageError(f"--data: {e}") from None
    weights = Path(args.weights) if args.weights else weights_io.DEFAULT_WEIGHTS
    torch.set_num_threads(args.threads)
    try:
        detector = GrrnDetector.load(weights, score_threshold=args.score_threshold)
    except ValueError as e:
        raise UsageError(f"--weights: {e}") from None
    try:
        result = evaluate(detector, args.data, limit=args.limit, progress=not args.json)
    except ValueError as e:
        raise UsageError(f"--data: {e}") from None
    if args.update_card:
        metrics = dict(detector.card.get("metrics", {}))
        metrics[index.split] = {**result, "data": str(Path(args.data).resolve()), "seed": index.seed}
        weights_io.update_card(weights, metrics=metrics)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{'dataset':<32} {'images':>6} {'OR':>6} {'OP':>6} {'RR':>6} {'RP':>6} {'IA':>6}  IA-x")
        ia_x = " ".join(f"{k}:{c}/{t}" for k, (c, t) in result["IA_by_count"].items())
        print(
            f"{str(args.data):<32} {result['images']:>6} "
            + " ".join(f"{result[k]:>6.3f}" for k in ("OR", "OP", "RR", "RP", "IA"))
            + f"  {ia_x}"
        )
        print("objects: " + ", ".join(f"{k.replace('_', ' ')} {n}" for k, n in result["objects_by_outcome"].items()))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="executive eval")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["grrn", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except UsageError as e:
        print(f"executive eval grrn: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
