"""Checking tree files before anything runs: every problem, each with its file and line.

    for problem in validate_file("trees/unstack.xml", default_registry()):
        print(problem)        # trees/unstack.xml:42: RetryUntilSuccessful: port 'num_attempts' (int): ...

What is checked: malformed XML; <root> without BTCPP_format="4"; includes that are missing or
circular; <BehaviorTree> definitions (ID, exactly one child, duplicates); a missing or unknown main
tree; unknown node IDs (with a "did you mean"); children counts; unknown ports and attributes;
missing required ports; literals that do not convert to the port's type; outputs not bound to a
{key}; SubTrees naming no tree, remapping a port their tree never uses, or forming a cycle; one
blackboard entry used with incompatible types; node-specific checks (Parallel thresholds…).
"""

from __future__ import annotations

from collections.abc import Iterable

from executive.bt.errors import Problem
from executive.bt.loader import check_file
from executive.bt.registry import NodeRegistry

__all__ = ["Problem", "validate_file", "validate_files"]


def validate_file(path: str, registry: NodeRegistry) -> list[Problem]:
    """Every problem in the tree file at `path` (and the files it includes); empty when it loads."""
    return check_file(path, registry)


def validate_files(paths: Iterable[str], registry: NodeRegistry) -> list[Problem]:
    """The problems of several files, file after file."""
    return [problem for path in paths for problem in validate_file(path, registry)]
