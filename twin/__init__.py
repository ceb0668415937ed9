"""The PyBullet digital twin: world, Kinova model, camera, stacked piles with ground truth, datasets,
and twin implementations of the robot protocols."""

import os
import sys


def _import_pybullet_quietly() -> None:
    """PyBullet prints its build time on stdout at import; keep stdout clean for JSON output."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        import pybullet  # noqa: F401

        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            import pybullet  # noqa: F401
    finally:
        os.dup2(saved, fd)
        os.close(saved)


_import_pybullet_quietly()
