"""What goes wrong with a tree file, and where: problems found before a run, errors during one.

A `Problem` names a file and a line; `TreeFileError` carries every problem found in a tree file
(the CLI prints one `file:line: message` line each and exits 2). `TreeRuntimeError` is raised while
ticking when a node misuses its ports (reads a blackboard entry nobody wrote, writes a value of the
wrong type); its message names the node and the line of the tree file that created it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True, order=True)
class Problem:
    """One problem in a tree file. line 0 means the file as a whole (missing, unreadable)."""

    file: str
    line: int
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.message}"


class TreeFileError(Exception):
    """A tree file that cannot be loaded; `problems` lists every reason, in file order."""

    def __init__(self, problems: Sequence[Problem]):
        self.problems = list(problems)
        first = str(self.problems[0]) if self.problems else "invalid tree file"
        more = len(self.problems) - 1
        super().__init__(first + (f" (and {more} more problem{'s' if more > 1 else ''})" if more > 0 else ""))


class TreeRuntimeError(Exception):
    """A node misused its ports while ticking (a fault of the tree file or of the node's code)."""
