"""DetectGrasps: oriented grasp rectangles, from CSL-YOLO (learned) or the twin's ground truth."""

from __future__ import annotations

import math

from py_trees.common import Status

from executive.bt import InputPort, Node, OutputPort
from executive.context import DEFAULT_CSL_YOLO_WEIGHTS, SetupError
from executive.nodes.detect_stack import weights_path
from robot.types import RGBDFrame

SOURCES = ("csl_yolo", "ground_truth")


class DetectGrasps(Node):
    ID = "DetectGrasps"
    DESCRIPTION = (
        "Detect grasp rectangles (x, y, h, w, θ). source=csl_yolo runs CSL-YOLO on the colour image; "
        "source=ground_truth uses the twin's geometric grasps (oracle baseline, twin only)."
    )
    PORTS = (
        InputPort("frame", RGBDFrame, description="the frame to detect grasps in"),
        InputPort("source", str, default="csl_yolo", description="csl_yolo | ground_truth"),
        InputPort("weights", str, default=str(DEFAULT_CSL_YOLO_WEIGHTS.name), description="CSL-YOLO weights file"),
        InputPort(
            "conf_threshold",
            float,
            default=0.25,
            description="csl_yolo only: keep rectangles whose objectness is above this",
        ),
        InputPort(
            "flip_average",
            bool,
            default=False,
            description="csl_yolo only: average the network's outputs over the image and its three flips before "
            "the threshold and the NMS (four images in one forward pass)",
        ),
        InputPort(
            "uncovered_only",
            bool,
            default=False,
            description="ground_truth only: just the grasps on objects nothing rests on (a perfect secure-grasp "
            "detector: the oracle's upper bound)",
        ),
        InputPort(
            "leaning",
            float,
            default=0.0,
            description="ground_truth only: also rectangles across the faces of boxes leaning up to this many "
            "degrees (for ComputeGraspPose lean); 0: none",
        ),
        InputPort(
            "seeds",
            bool,
            default=False,
            description="ground_truth only: an object the label generator gives no grasp gets one seed rectangle on "
            "its mask, across its narrow direction, for ComputeGraspPose's search to make fit (twin.grasp_seeds)",
        ),
        OutputPort("grasps", "GraspRects", description="list of GraspRect, best first"),
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        problems = []
        source = values.get("source", "csl_yolo")
        if isinstance(source, str) and source not in SOURCES:
            problems.append(f"port 'source': expected one of {', '.join(SOURCES)}, got '{source}'")
        conf = values.get("conf_threshold", 0.25)
        if isinstance(conf, float) and not 0.0 <= conf < 1.0:
            problems.append(f"port 'conf_threshold': expected a value in [0, 1), got {conf}")
        leaning = values.get("leaning", 0.0)
        if isinstance(leaning, float) and not 0.0 <= leaning < 90.0:
            problems.append(f"port 'leaning': expected degrees in [0, 90), got {leaning}")
        return problems

    def setup(self, **kwargs) -> None:
        if self.context.recorded is not None:
            return  # replaying a log: the logged rectangles stand in for the detector
        if self.get_input("source") == "ground_truth":
            if self.context.ground_truth is None:
                raise SetupError(f"{self.where()}: source=ground_truth needs the twin's ground truth (not on hardware)")
        else:
            self.context.models.csl_yolo(weights_path(self.get_input("weights")))

    def update(self) -> Status:
        frame = self.get_input("frame")
        if self.context.recorded is not None:
            grasps = list(self.context.recorded.grasps)
        elif self.get_input("source") == "ground_truth":
            grasps = self.context.ground_truth.ground_truth_grasps(
                uncovered_only=self.get_input("uncovered_only"),
                max_lean_rad=math.radians(self.get_input("leaning")),
                seeds=self.get_input("seeds"),
            )
        else:
            model = self.context.models.csl_yolo(weights_path(self.get_input("weights")))
            grasps = model.predict(frame.color, conf_threshold=self.get_input("conf_threshold"),
                                   flip_average=self.get_input("flip_average"))
        grasps = sorted(grasps, key=lambda g: -g.score)
        self.set_output("grasps", grasps)
        self.context.events.emit("grasps", grasps=grasps, node=self.name)
        self.feedback_message = f"{len(grasps)} grasp rectangles"
        return Status.SUCCESS
