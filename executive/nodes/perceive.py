"""Perceive: one RGB-D frame from the camera, with the arm at rest (out of the view, except for the
frames a test lift takes in the middle of a pick)."""

from __future__ import annotations

from py_trees.common import Status

from executive.bt import InputPort, Node, OutputPort
from robot.types import RGBDFrame


class Perceive(Node):
    ID = "Perceive"
    DESCRIPTION = "Capture an RGB-D frame (colour, depth in metres, intrinsics, camera pose in the base frame)."
    PORTS = (
        OutputPort("frame", RGBDFrame, description="the new frame"),
        InputPort("mid_pick", bool, default=False,
                  description="a frame during a pick (the test lift's): the pick goes on, and the frame is not the "
                              "round's perception"),
    )

    def update(self) -> Status:
        if self.context.backend.arm.is_moving():
            self.feedback_message = "waiting for the arm to stop"
            return Status.RUNNING
        frame = self.context.backend.camera.capture()
        self.set_output("frame", frame)
        self.context.events.emit("perceived", frame=frame, node=self.name, mid_pick=self.get_input("mid_pick"))
        self.feedback_message = f"frame at t={frame.stamp:.2f}s"
        return Status.SUCCESS
