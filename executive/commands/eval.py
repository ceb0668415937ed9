"""`executive eval grrn|csl-yolo`: measure a network with the paper's metrics."""

from executive.commands._dispatch import register_group


def register(subparsers) -> None:
    register_group(
        subparsers,
        "eval",
        "evaluate a perception network on a twin dataset",
        {"grrn": "executive.commands.eval_grrn", "csl-yolo": "executive.commands.eval_csl_yolo"},
    )
