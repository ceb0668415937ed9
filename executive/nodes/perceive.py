"""Perceive: one RGB-D frame from the camera, with the arm at rest out of the view."""

from __future__ import annotations

from py_trees.common import Status

from executive.bt import Node, OutputPort
from robot.types import RGBDFrame


class Perceive(Node):
    ID = "Perceive"
    DESCRIPTION = "Capture an RGB-D frame (colour, depth in metres, intrinsics, camera pose in the base frame)."
    PORTS = (OutputPort("frame", RGBDFrame, description="the new frame"),)

    def update(self) -> Status:
        if self.context.backend.arm.is_moving():
            self.feedback_message = "waiting for the arm to stop"
            return Status.RUNNING
        frame = self.context.backend.camera.capture()
        self.set_output("frame", frame)
        self.context.events.emit("perceived", frame=frame, node=self.name)
        self.feedback_message = f"frame at t={frame.stamp:.2f}s"
        return Status.SUCCESS
