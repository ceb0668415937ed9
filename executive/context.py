"""What every node of a run shares: the backend, kinematics and limits, the models, the ground truth
(twin only), the run's settings, and an event sink the run loop listens to (logging, safety scoring).

Nodes never ask which backend they have. Ground truth is a separate, optional capability: the
oracle's nodes ask for it and refuse to start without it; the learned policy's nodes never touch it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from perception.types import GraspRect, StackGraph
from robot.gripper_geometry import KG2
from robot.interfaces import Backend
from robot.kinematics import OBSERVE_Q, Kinematics
from robot.limits import Limits

WEIGHTS_DIR = Path(__file__).resolve().parent.parent / "perception" / "weights"
DEFAULT_GRRN_WEIGHTS = WEIGHTS_DIR / "grrn-twin-small.safetensors"
DEFAULT_CSL_YOLO_WEIGHTS = WEIGHTS_DIR / "csl-yolo-twin.safetensors"
# The networks of a run always run on this many torch threads (perception.threads): their scores then do
# not depend on the machine's cores or on OMP_NUM_THREADS, so a pile's seed gives the same run, and the
# benchmark records (all made on one thread) replay decision for decision.
INFERENCE_THREADS = 1


class GroundTruth(Protocol):
    """Exact scene knowledge (the twin's): for the oracle policy and for scoring only."""

    def ground_truth_stack(self, segmentation: np.ndarray) -> tuple[StackGraph, list[int]]: ...

    def ground_truth_grasps(
        self, uncovered_only: bool = False, max_lean_rad: float = 0.0, seeds: bool = False
    ) -> list[GraspRect]: ...


class SetupError(Exception):
    """A node cannot start with what this run has (no ground truth on hardware, no weights, …)."""


class MissingWeights(SetupError):
    """A tree asks for a network whose weights file does not exist."""


@dataclass
class ModelCache:
    """Loads each network once per run, from .safetensors (never unpickled); each runs on `threads` torch
    threads (None: torch's own setting, which makes the scores depend on the machine)."""

    threads: int | None = INFERENCE_THREADS
    _models: dict[tuple[str, str], Any] = field(default_factory=dict)

    def _get(self, kind: str, path: Path, loader: Callable[[Path], Any], how_to_train: str) -> Any:
        key = (kind, str(path))
        if key not in self._models:
            if not path.is_file():
                raise MissingWeights(f"{kind} weights file {path} does not exist ({how_to_train})")
            self._models[key] = loader(path)
        return self._models[key]

    def grrn(self, path: Path = DEFAULT_GRRN_WEIGHTS) -> Any:
        from perception.grrn.detector import GrrnDetector

        load = partial(GrrnDetector.load, threads=self.threads)
        return self._get("GrRN", Path(path), load, "train it with `executive train grrn`")

    def csl_yolo(self, path: Path = DEFAULT_CSL_YOLO_WEIGHTS) -> Any:
        from perception.csl_yolo.detector import GraspDetector

        load = partial(GraspDetector.load, threads=self.threads)
        return self._get("CSL-YOLO", Path(path), load, "train it with `executive train csl-yolo`")

    def hashes(self) -> dict[str, str]:
        return {f"{kind}:{path}": sha256_file(Path(path)) for kind, path in self._models}


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass
class RunSettings:
    """Numbers of the task that are not the policy's (the policy's live in the tree file)."""

    drop_position: tuple[float, float, float] = (0.30, 0.25, 0.13)
    observe_q: tuple[float, ...] = tuple(OBSERVE_Q)
    tick_hz: float = 20.0
    seed: int = 0


class EventSink:
    """Named events from nodes (`pick_started`, `decision`, `perceived`, …) to whoever listens."""

    def __init__(self) -> None:
        self._listeners: list[Callable[[str, dict], None]] = []

    def subscribe(self, listener: Callable[[str, dict], None]) -> None:
        self._listeners.append(listener)

    def emit(self, event: str, **data: Any) -> None:
        for listener in self._listeners:
            listener(event, data)


@dataclass
class RunContext:
    backend: Backend
    kinematics: Kinematics
    limits: Limits
    settings: RunSettings = field(default_factory=RunSettings)
    models: ModelCache = field(default_factory=ModelCache)
    ground_truth: GroundTruth | None = None
    events: EventSink = field(default_factory=EventSink)
    segmentation: Callable[[], np.ndarray | None] | None = None  # the twin camera's last segmentation
    # The widest the pads can be apart now: the last Release's opening (closing only narrows it; unknown at
    # the start, so the full opening). ExecuteTrajectory checks the fingertips against it.
    hand_gap_m: float = KG2.max_opening_m
    # The gap the last Release commanded (the pre-shape of an approach, or the full opening): what Release
    # no_wider lets go to inside a pile. Commanded, not measured: a KG-2 reaches it only roughly.
    commanded_gap_m: float = KG2.max_opening_m
    # Replay only: the logged perception that stands in for the detectors (executive.runlog.counterfactual).
    recorded: Any = None
