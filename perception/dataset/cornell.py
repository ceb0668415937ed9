"""Cornell-style grasp files (`pcdXXXXcpos.txt` / `cneg.txt`): 4 lines "x y" per rectangle.

Edge 0→1 of each rectangle is the gripper-closing axis (Cornell's convention, the same corner
order as perception.grasp_convert); rectangles containing NaN rows are skipped on reading, as
the original dataset has a few.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from perception.grasp_convert import format_cornell_cpos, parse_cornell_cpos
from perception.types import GraspRect

__all__ = ["read_cornell_cpos", "write_cornell_cpos"]


def write_cornell_cpos(path: str | Path, rects: Iterable[GraspRect]) -> None:
    """Write rectangles as Cornell `cpos` text (4 corner lines each)."""
    Path(path).write_text(format_cornell_cpos(rects))


def read_cornell_cpos(path: str | Path) -> list[GraspRect]:
    """Read a Cornell `cpos`/`cneg` file; malformed lines raise ValueError naming file:line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"{path}: cannot read ({e.strerror})") from e
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a text file ({e.reason})") from e
    return parse_cornell_cpos(text, where=str(path))
