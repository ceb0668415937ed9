"""The `executive` command line: one sub-command per module in `executive/commands/`.

Each command module exposes `register(subparsers)`, which adds its parser and sets `func`
(taking the parsed args and returning the exit status). Exit codes: 0 done, 1 task failed,
2 bad input or usage.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from executive.errors import UsageError

COMMANDS = ["run", "replay", "trees", "dataset", "train", "eval", "bench", "doctor"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="executive", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"executive.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UsageError as e:
        print(f"executive {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
