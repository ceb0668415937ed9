"""`executive train grrn|grrn-decoder|csl-yolo`: train a perception network on twin data."""

from executive.commands._dispatch import register_group


def register(subparsers) -> None:
    register_group(
        subparsers,
        "train",
        "train a perception network on a twin dataset",
        {
            "grrn": "executive.commands.train_grrn",
            "grrn-decoder": "executive.commands.train_grrn_decoder",
            "csl-yolo": "executive.commands.train_csl_yolo",
        },
    )
