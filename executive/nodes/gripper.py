"""Grip and Release: the hand closes with a force limit / opens; RUNNING until the fingers stop."""

from __future__ import annotations

from py_trees.common import Status

from executive.bt import InputPort, Node
from robot.gripper_geometry import KG2

SETTLE_S = 0.15  # the fingers must have been still this long before the motion counts as done
TIMEOUT_S = 3.0


class _HandMotion(Node):
    def initialise(self) -> None:
        self._started = self.clock.now()
        self._still_since: float | None = None
        self.command()

    def command(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def update(self) -> Status:
        now = self.clock.now()
        gripper = self.context.backend.gripper
        if gripper.is_moving():
            self._still_since = None
        elif self._still_since is None:
            self._still_since = now
        if self._still_since is not None and now - self._still_since >= SETTLE_S and now - self._started > SETTLE_S:
            self.feedback_message = f"fingers at {', '.join(f'{x * 1000:.1f}' for x in gripper.finger_positions())} mm"
            return Status.SUCCESS
        if now - self._started > TIMEOUT_S:
            self.feedback_message = "the fingers did not stop in time"
            return Status.FAILURE
        self.feedback_message = "fingers moving"
        return Status.RUNNING


class Grip(_HandMotion):
    ID = "Grip"
    DESCRIPTION = "Close the hand with a force limit; SUCCESS once the fingers have stopped (on an object or closed)."
    PORTS = (InputPort("force", float, default=20.0, description="force limit per finger (N)"),)

    def command(self) -> None:
        self.context.backend.gripper.close(self.get_input("force"))


class Release(_HandMotion):
    ID = "Release"
    DESCRIPTION = (
        "Open the hand, fully or to a given gap between the pads (the pre-shape before an approach, so the open "
        "fingers fit where the grasp was checked to fit); with no_wider, never wider than the last Release "
        "opened it (letting go inside a pile); SUCCESS once the fingers have stopped."
    )
    PORTS = (
        InputPort(
            "opening",
            float,
            default=KG2.max_opening_m,
            description="gap between the pads to open to (m); the full 0.085 by default",
        ),
        InputPort(
            "no_wider",
            bool,
            default=False,
            description="open no wider than the last Release opened it (an approach's pre-shape, the gap the grasp "
            "was checked to fit at): fingers opening wider down in the pile push the neighbours aside",
        ),
    )

    def command(self) -> None:
        opening = self.get_input("opening")
        if self.get_input("no_wider"):
            opening = min(opening, self.context.commanded_gap_m)
        full = opening >= KG2.max_opening_m
        self.context.commanded_gap_m = KG2.max_opening_m if full else max(0.0, opening)
        self.context.backend.gripper.open(None if full else opening)
        exact = getattr(self.context.backend.gripper, "pre_shape_exact", False)
        self.context.hand_gap_m = max(0.0, opening) if exact and not full else KG2.max_opening_m
