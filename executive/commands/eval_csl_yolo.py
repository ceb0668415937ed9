"""`executive eval csl-yolo`: the rectangle metric (image-wise and object-wise top-1) on a dataset.

    executive eval csl-yolo --data DIR [--weights FILE [--flip-average] | --ground-truth all|one-per-object] [--json]

prints {"image_top1": …, "object_top1": …, "images": n, "objects": m} with --json, a table otherwise.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from executive.errors import UsageError


def register(subparsers) -> None:
    parser = subparsers.add_parser("csl-yolo", help="evaluate CSL-YOLO grasp detection")
    parser.add_argument("--data", required=True, help="twin dataset directory (e.g. iw-test, ow-test)")
    parser.add_argument("--weights", default="", help="FILE.safetensors (default: the shipped csl-yolo-twin weights)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--conf", type=float, default=0.05, help="objectness threshold before NMS (default 0.05)")
    parser.add_argument("--nms-iou", type=float, default=0.4, help="rotated NMS IoU threshold (default 0.4)")
    parser.add_argument("--flip-average", action="store_true",
                        help="average the network's outputs over the image and its three flips (as DetectGrasps "
                        "flip_average=\"true\")")
    parser.add_argument("--limit", type=int, default=0, help="evaluate only the first N scenes (0: all)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    parser.add_argument("--record", action="store_true",
                        help="also store the result in the weights' JSON card under the dataset's split name")
    parser.add_argument("--ground-truth", default="", choices=("", "all", "one-per-object"), metavar="MODE",
                        help="score the labelled rectangles instead of a network (all: every one, equal scores; "
                        "one-per-object: one per object, in as few other boxes as possible): the metric's ceiling")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import torch

    from perception.csl_yolo.detector import GraspDetector
    from perception.csl_yolo.evaluate import evaluate
    from perception.csl_yolo.weights import DEFAULT_WEIGHTS, record_metrics
    from perception.dataset.layout import DatasetIndex

    if args.limit < 0:
        raise UsageError(f"--limit: must not be negative, got {args.limit}")
    if args.threads < 1:
        raise UsageError(f"--threads: must be at least 1, got {args.threads}")
    try:
        index = DatasetIndex.load(args.data)
    except ValueError as e:
        raise UsageError(f"--data: {e}") from None
    if args.ground_truth and (args.weights or args.record or args.flip_average):
        raise UsageError("--ground-truth scores the labels, not a network: leave out --weights, --record and "
                         "--flip-average")
    weights = Path(args.weights) if args.weights else DEFAULT_WEIGHTS
    torch.set_num_threads(args.threads)
    detector = None
    if not args.ground_truth:
        try:
            detector = GraspDetector.load(weights, conf_threshold=args.conf, iou_threshold=args.nms_iou)
        except ValueError as e:
            raise UsageError(f"--weights: {e}") from None
    try:
        result = evaluate(detector, args.data, limit=args.limit, progress=not args.quiet,
                          ground_truth=args.ground_truth, flip_average=args.flip_average)
    except ValueError as e:
        raise UsageError(f"--data: {e}") from None
    if args.record:
        split = f"{index.split}-flip-average" if args.flip_average else index.split
        record_metrics(weights, split, {**result, "data": str(Path(args.data).resolve()), "conf": args.conf,
                                        "nms_iou": args.nms_iou, "flip_average": args.flip_average})
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{'dataset':<40} {'images':>7} {'objects':>8} {'image_top1':>11} {'object_top1':>12}")
        print(f"{str(args.data):<40} {result['images']:>7} {result['objects']:>8} "
              f"{result['image_top1']:>11.4f} {result['object_top1']:>12.4f}")
        for name, part in result["by_category"].items():
            print(f"  {name:<38} {'':>7} {part['objects']:>8} {'':>11} {part['object_top1']:>12.4f}")
    return 0
