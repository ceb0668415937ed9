"""`executive train grrn|csl-yolo`: train a perception network on twin data."""

from executive.commands._dispatch import register_group


def register(subparsers) -> None:
    register_group(
        subparsers,
        "train",
        "train a perception network on a twin dataset",
        {"grrn": "executive.commands.train_grrn", "csl-yolo": "executive.commands.train_csl_yolo"},
    )
