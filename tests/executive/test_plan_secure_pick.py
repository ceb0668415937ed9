"""The shipped learned trees' `PlanSecurePick`: closing axes turned about the rectangle's centre (`turns`) only when no
candidate's rectangle fits as detected, and centres moved along the pads (`shifts`) only when no turned axis fits
either. The tree file is loaded as shipped; the four planning nodes are stand-ins
with the real ports, so what is checked is the order the tree asks for grasps in."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from py_trees.common import Status

from executive.bt import NodeRegistry, load_tree
from executive.nodes import NODES, ComputeGraspPose, PlanPick, SelectGrasp, SelectTarget, SelectTopmost
from executive.nodes.attempts import remember, tried_on
from perception.types import Detection, GraspRect, StackGraph
from robot.grasp_pose import top_down_grasp
from tests.executive.bt.scripted import FakeClock
from tests.executive.nodes.fake_world import context, frame_with_boxes

TREES = Path(__file__).resolve().parents[2] / "trees"
CANDIDATES = (0, 1)  # the order the target selection offers the two objects in


class _Candidates:
    def update(self) -> Status:
        frame = self.get_input("frame")
        left = [i for i in CANDIDATES if i not in self._tried(frame)]
        return self._finish(frame, self.get_input("graph"), left[0] if left else None, {"candidates": left})


class FirstUncovered(_Candidates, SelectTarget):
    pass


class Highest(_Candidates, SelectTopmost):
    pass


class OneRectangleEach(SelectGrasp):
    def update(self) -> Status:
        frame, target = self.get_input("frame"), self.get_input("target")
        tried = self.get_input("tried") if self.has_input("tried") else None
        if target in tried_on(tried, frame.stamp):
            return Status.FAILURE
        self.set_output("tried", remember(tried, frame.stamp, target))
        self.set_output("grasp", GraspRect(100.0 + target, 100.0, 20.0, 40.0, 0.0))
        return Status.SUCCESS


class FitsWhereTold(ComputeGraspPose):
    """A grasp fits on the objects in `fits[kind]`, kind "as_detected", "turned" or "shifted": the least search that
    finds it (a search with shifts also turns, as the trees' does); every call is recorded as (target, search)."""

    fits: dict[str, set[int]] = {}
    calls: list[tuple[int, str]] = []

    def update(self) -> Status:
        target = self.get_input("target")
        search = "shifted" if self.get_input("shifts") else "turned" if self.get_input("turns") else "as_detected"
        self.calls.append((target, search))
        allowed = {"as_detected": ("as_detected",), "turned": ("as_detected", "turned"),
                   "shifted": ("as_detected", "turned", "shifted")}[search]
        if any(target in self.fits.get(kind, set()) for kind in allowed):
            self.set_output("grasp_pose", top_down_grasp((0.0, -0.5, 0.05), 0.0))
            self.set_output("opening", 0.085)
            return Status.SUCCESS
        return Status.FAILURE


class AlwaysPlans(PlanPick):
    def update(self) -> Status:
        return Status.SUCCESS


def _plan(tree_file: str, tmp_path: Path, **fits: set[int]):
    registry = NodeRegistry()
    stand_ins = {SelectTarget: FirstUncovered, SelectTopmost: Highest, SelectGrasp: OneRectangleEach,
                 ComputeGraspPose: FitsWhereTold, PlanPick: AlwaysPlans}
    registry.register_all(stand_ins.get(cls, cls) for cls in NODES)
    FitsWhereTold.fits, FitsWhereTold.calls = fits, []
    test_file = tmp_path / "plan.xml"
    test_file.write_text(
        '<root BTCPP_format="4" main_tree_to_execute="Test">\n'
        f'  <include path="{TREES / tree_file}"/>\n'
        '  <BehaviorTree ID="Test"><SubTree ID="PlanSecurePick" _autoremap="true"/></BehaviorTree>\n'
        "</root>\n"
    )
    tree = load_tree(str(test_file), registry, context(), FakeClock())
    graph = StackGraph([Detection((50, 50, 150, 150), "box"), Detection((200, 50, 300, 150), "book")],
                       np.zeros((2, 2)))
    for key, value in (("graph", graph), ("frame", frame_with_boxes([])), ("grasps", [])):
        tree.blackboard.root.set(key, value)
    status = tree.tick()
    return status, tree.blackboard.root.get("target") if status == Status.SUCCESS else None, FitsWhereTold.calls


@pytest.mark.parametrize("tree_file", ["unstack.xml", "unstack_topmost_learned.xml"])
def test_a_grasp_as_detected_on_the_next_candidate_beats_a_turned_or_moved_one_on_the_first(tree_file, tmp_path):
    status, target, calls = _plan(tree_file, tmp_path, as_detected={1}, turned={0}, shifted={0})
    assert status == Status.SUCCESS and target == 1
    assert calls == [(0, "as_detected"), (1, "as_detected")]
    # Nothing as detected: a turned axis on the second candidate beats a moved centre on the first.
    status, target, calls = _plan(tree_file, tmp_path, turned={1}, shifted={0})
    assert status == Status.SUCCESS and target == 1
    assert calls == [(0, "as_detected"), (1, "as_detected"), (0, "turned"), (1, "turned")]


@pytest.mark.parametrize("tree_file", ["unstack.xml", "unstack_topmost_learned.xml"])
def test_centres_move_only_once_no_candidate_fits_turned(tree_file, tmp_path):
    status, target, calls = _plan(tree_file, tmp_path, shifted={0})
    assert status == Status.SUCCESS and target == 0
    # Each pass sees both candidates again, the first one first.
    assert calls == [(0, "as_detected"), (1, "as_detected"), (0, "turned"), (1, "turned"), (0, "shifted")]
    status, _, calls = _plan(tree_file, tmp_path)
    assert status == Status.FAILURE and calls[-2:] == [(0, "shifted"), (1, "shifted")]
