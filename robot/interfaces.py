"""The hardware abstraction: what every backend (twin or real) offers the executive.

A backend is built once at start-up (`Backend`) and handed to the nodes; nothing else asks which
one it is. Motion is non-blocking: `Arm.execute` starts a validated trajectory and returns, the
caller polls `progress()`, and `stop()` halts the arm at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from robot.types import JointState, RGBDFrame, Trajectory


@runtime_checkable
class Arm(Protocol):
    def joint_state(self) -> JointState: ...

    def execute(self, trajectory: Trajectory) -> None:
        """Start following a trajectory that already passed `robot.validation`; returns at once."""

    def progress(self) -> float:
        """Fraction of the current trajectory done, in [0, 1]; 1.0 when idle."""

    def is_moving(self) -> bool: ...

    def stop(self) -> None:
        """Halt now: drop the rest of the trajectory and hold the current position."""


@runtime_checkable
class Gripper(Protocol):
    # True when open(width_m) leaves the pads no wider apart than width_m (the twin's prismatic fingers), so
    # a trajectory may be checked against the table with the pads at that gap; False leaves every check at
    # the full opening (an uncalibrated map from gap to finger units).
    pre_shape_exact: bool

    def open(self, width_m: float | None = None) -> None:
        """Open fully, or to a gap of width_m between the pads (pre-shaping for a grasp in clutter)."""

    def close(self, force_limit_n: float) -> None:
        """Close until the fingers stall against an object or reach the end; force limited."""

    def finger_positions(self) -> np.ndarray:
        """Finger joint positions (rad), 0 = open."""

    def is_holding(self) -> bool:
        """True when the fingers stalled short of closed (something is between them)."""

    def is_moving(self) -> bool: ...


@runtime_checkable
class Camera(Protocol):
    def capture(self) -> RGBDFrame: ...


@runtime_checkable
class Clock(Protocol):
    def now(self) -> float:
        """Seconds; simulated in the twin, monotonic wall time on hardware."""

    def advance(self, dt: float) -> None:
        """Let dt seconds pass: steps the twin's physics; sleeps on hardware."""


@dataclass
class Backend:
    """Everything the executive drives, built once from configuration."""

    name: str
    arm: Arm
    gripper: Gripper
    camera: Camera
    clock: Clock

    def stop(self) -> None:
        """Stop every actuator: the first thing done on Ctrl-C or an exception."""
        self.arm.stop()

    def close(self) -> None:  # pragma: no cover - overridden by backends owning resources
        pass
