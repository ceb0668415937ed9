"""The node library: every node our tree files may use (exported to Groot2 by `executive trees models`)."""

from executive.nodes.detect_grasps import DetectGrasps
from executive.nodes.detect_stack import DetectStack
from executive.nodes.execute import ExecuteTrajectory
from executive.nodes.gripper import Grip, Release
from executive.nodes.perceive import Perceive
from executive.nodes.plan import PlanPick, PlanToObserve
from executive.nodes.select_grasp import ComputeGraspPose, SelectGrasp
from executive.nodes.select_target import SelectRandom, SelectTarget, SelectTopmost
from executive.nodes.verify import AnyDetected, IsPileCleared, VerifyHeld, VerifyLiftedAlone, VerifyRemoved

NODES = [
    Perceive,
    DetectStack,
    SelectTarget,
    SelectTopmost,
    SelectRandom,
    DetectGrasps,
    SelectGrasp,
    ComputeGraspPose,
    PlanPick,
    PlanToObserve,
    ExecuteTrajectory,
    Grip,
    Release,
    VerifyHeld,
    VerifyLiftedAlone,
    VerifyRemoved,
    IsPileCleared,
    AnyDetected,
]

__all__ = [c.__name__ for c in NODES] + ["NODES"]
