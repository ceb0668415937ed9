"""DetectStack: objects and the adjacency matrix, from GrRN (learned) or the twin's ground truth."""

from __future__ import annotations

from pathlib import Path

from py_trees.common import Status

from executive.bt import InputPort, Node, OutputPort
from executive.context import DEFAULT_GRRN_WEIGHTS, SetupError
from executive.nodes.select_target import object_heights
from perception.duplicates import merge_duplicates
from perception.faint_on_top import faint_on_top, subgraph
from perception.types import StackGraph
from robot.types import RGBDFrame

SOURCES = ("grrn", "ground_truth")


class DetectStack(Node):
    ID = "DetectStack"
    DESCRIPTION = (
        "Detect the objects and predict who rests on whom. source=grrn runs the GrRN network on the colour "
        "image; source=ground_truth reads the twin's exact scene (oracle baseline, twin only). With faint_threshold, "
        "fainter detections are kept too where they stand on a kept one (perception.faint_on_top): what the "
        "network barely sees on top of an object is what makes picking that object insecure."
    )
    PORTS = (
        InputPort("frame", RGBDFrame, description="the frame to reason about"),
        InputPort("source", str, default="grrn", description="grrn | ground_truth"),
        InputPort("weights", str, default=str(DEFAULT_GRRN_WEIGHTS.name), description="GrRN weights file"),
        InputPort("score_threshold", float, default=0.5, description="keep detections scoring at least this"),
        InputPort(
            "duplicate_iou",
            float,
            default=1.0,
            description="merge detections whose boxes overlap by more than this IoU into one object (1: never)",
        ),
        InputPort(
            "faint_threshold",
            float,
            default=0.0,
            description="also keep detections scoring at least this (below score_threshold) whose box overlaps a "
            "kept one's and stands more than faint_rise higher in the depth image: what may rest on it (0: off)",
        ),
        InputPort("faint_rise", float, default=0.02, description="metres a faint detection's top must stand higher"),
        InputPort(
            "own_top",
            bool,
            default=False,
            description="for faint_threshold, measure each object's top without the pixels inside smaller "
            "detections' boxes (SelectTarget's own_top)",
        ),
        OutputPort("graph", StackGraph, description="detections and adjacency probabilities"),
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        problems = []
        source = values.get("source", "grrn")
        if isinstance(source, str) and source not in SOURCES:
            problems.append(f"port 'source': expected one of {', '.join(SOURCES)}, got '{source}'")
        iou = values.get("duplicate_iou", 1.0)
        if isinstance(iou, float) and not 0.0 < iou <= 1.0:
            problems.append(f"port 'duplicate_iou': expected a value in (0, 1], got {iou}")
        faint, score = values.get("faint_threshold", 0.0), values.get("score_threshold", 0.5)
        if isinstance(faint, float) and isinstance(score, float) and not 0.0 <= faint < score:
            problems.append(f"port 'faint_threshold': expected 0 (off) or a score below score_threshold {score}, "
                            f"got {faint}")
        if values.get("own_top") is True and not (isinstance(faint, float) and faint > 0):
            problems.append("port 'own_top': only measures the tops for faint_threshold, which is off")
        rise = values.get("faint_rise", 0.02)
        if isinstance(rise, float) and not 0.0 <= rise <= 0.5:
            problems.append(f"port 'faint_rise': expected metres in [0, 0.5], got {rise}")
        return problems

    def setup(self, **kwargs) -> None:
        if self.context.recorded is not None:
            return  # replaying a log: the logged detections stand in for the detector
        if self.get_input("source") == "ground_truth":
            if self.context.ground_truth is None:
                raise SetupError(f"{self.where()}: source=ground_truth needs the twin's ground truth (not on hardware)")
        else:
            self.context.models.grrn(weights_path(self.get_input("weights")))

    def update(self) -> Status:
        frame = self.get_input("frame")
        if self.context.recorded is not None:
            graph = self.context.recorded.graph
        elif self.get_input("source") == "ground_truth":
            graph, _ = self.context.ground_truth.ground_truth_stack(self.context.segmentation())
        else:
            model = self.context.models.grrn(weights_path(self.get_input("weights")))
            # The port's threshold goes to the network: filtering its output afterwards could only
            # raise the detector's own threshold (0.5), never lower it.
            score, faint = self.get_input("score_threshold"), self.get_input("faint_threshold")
            graph = model.predict(frame.color, score_threshold=faint if faint > 0 else score)
            if faint > 0:
                heights = object_heights(frame, graph, self.get_input("own_top"))
                graph = subgraph(graph, faint_on_top(graph, heights, score, self.get_input("faint_rise")))
        if self.context.recorded is None:
            graph = merge_duplicates(graph, self.get_input("duplicate_iou"))
        graph = renumbered(graph)
        self.set_output("graph", graph)
        self.context.events.emit("stack", graph=graph, node=self.name)
        self.feedback_message = f"{len(graph.detections)} objects, {int((graph.adjacency > 0.5).sum())} relations"
        return Status.SUCCESS


def renumbered(graph: StackGraph) -> StackGraph:
    """Detections whose object_id is their position in the list."""
    from dataclasses import replace

    return StackGraph([replace(d, object_id=k) for k, d in enumerate(graph.detections)], graph.adjacency)


def weights_path(name: str) -> Path:
    """A weights file given by name (looked up in perception/weights/) or by path."""
    p = Path(name)
    if p.is_absolute() or p.parent != Path("."):
        return p
    return DEFAULT_GRRN_WEIGHTS.parent / p
