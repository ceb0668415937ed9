"""`executive trees validate FILE…` and `executive trees models [--write FILE…]`.

validate: every problem of each tree file as `file:line: message`, exit 2 if there is any, else 0.
models: print the `<TreeNodesModel>` of every node of ours (what Groot2 needs to open our files);
with --write, insert or refresh that block in the given tree files instead.
"""

from __future__ import annotations

import argparse
import sys

from executive.bt.models import palette_xml, refresh_model
from executive.bt.registry import NodeRegistry, default_registry
from executive.bt.validate import validate_file
from executive.errors import UsageError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("trees", help="check behaviour-tree files and export the node palette",
                                   description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="trees_command", required=True)
    validate = sub.add_parser("validate", help="check tree files; print file:line: message per problem (exit 2)")
    validate.add_argument("files", nargs="+", metavar="FILE", help="BehaviorTree.CPP v4 XML tree files")
    validate.set_defaults(func=validate_command)
    models = sub.add_parser("models", help="print the <TreeNodesModel> of our nodes (Groot2's palette)")
    models.add_argument("--write", nargs="+", metavar="FILE", default=None,
                        help="insert or refresh the model block in these tree files instead of printing it")
    models.set_defaults(func=models_command)


def validate_command(args: argparse.Namespace, registry: NodeRegistry | None = None) -> int:
    """Exit 0 when every file loads, 2 when any has a problem (each printed as file:line: message)."""
    registry = registry or default_registry()
    failed = False
    for path in args.files:
        problems = validate_file(path, registry)
        for problem in problems:
            print(problem)
        if problems:
            failed = True
        else:
            print(f"{path}: ok")
    return 2 if failed else 0


def models_command(args: argparse.Namespace, registry: NodeRegistry | None = None) -> int:
    registry = registry or default_registry()
    if not args.write:
        sys.stdout.write(palette_xml(registry))
        return 0
    for path in args.write:
        try:
            changed = refresh_model(path, registry)
        except OSError as e:
            raise UsageError(f"{path}: cannot update the file: {e.strerror or e}") from None
        except ValueError as e:
            raise UsageError(str(e)) from None
        print(f"{path}: {'model refreshed' if changed else 'model already current'}")
    return 0
