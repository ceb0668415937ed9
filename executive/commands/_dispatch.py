"""Commands made of sub-commands (`train grrn`, `bench latency`, …), one module each."""

from __future__ import annotations

import argparse
import importlib


def register_group(subparsers: argparse._SubParsersAction, name: str, help_text: str, modules: dict[str, str]) -> None:
    """Add `name` with one sub-command per entry of modules (sub-command → module with `register`)."""
    parser = subparsers.add_parser(name, help=help_text)
    sub = parser.add_subparsers(dest=f"{name}_command", required=True)
    for module in modules.values():
        importlib.import_module(module).register(sub)
