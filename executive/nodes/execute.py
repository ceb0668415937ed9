"""ExecuteTrajectory: send one validated segment of a plan to the arm; RUNNING while it moves."""

from __future__ import annotations

from py_trees.common import Status

from executive.bt import InputPort, Node
from robot.planning import PickPlan
from robot.validation import validate

TRACKING_TIMEOUT_S = 3.0  # extra time allowed beyond the trajectory's duration


class ExecuteTrajectory(Node):
    ID = "ExecuteTrajectory"
    DESCRIPTION = (
        "Execute one segment of a plan. It is validated again against the arm's state right now (nothing moves "
        "on an unvalidated trajectory); RUNNING while the arm moves, SUCCESS at the end, FAILURE if rejected "
        "or late. Halting it stops the arm."
    )
    PORTS = (
        InputPort("plan", PickPlan, description="the validated plan"),
        InputPort(
            "segment", str, description="segment name: to_pregrasp, approach, lift, transfer, retreat, to_observe"
        ),
        InputPort("pick_target", int, default=-1, description="the object being picked (for the safety log), -1 none"),
    )

    def initialise(self) -> None:
        self._started: float | None = None
        self._deadline = 0.0

    def update(self) -> Status:
        ctx = self.context
        arm = ctx.backend.arm
        if self._started is None:
            name = self.get_input("segment")
            try:
                seg = self.get_input("plan")[name]
            except KeyError as e:
                self.feedback_message = str(e)
                return Status.FAILURE
            state = arm.joint_state()
            report = validate(seg.trajectory, state.position, ctx.limits, ctx.kinematics, state.velocity,
                              pad_gap_m=ctx.hand_gap_m)
            if not report.ok:
                self.feedback_message = f"rejected: {report}"
                ctx.events.emit("rejected", segment=name, reasons=report.reasons)
                return Status.FAILURE
            ctx.events.emit(
                "segment_started", segment=name, trajectory=seg.trajectory, target=self.get_input("pick_target")
            )
            arm.execute(seg.trajectory)
            self._started = self.clock.now()
            self._deadline = self._started + seg.trajectory.duration + TRACKING_TIMEOUT_S
        if arm.is_moving():
            if self.clock.now() > self._deadline:
                arm.stop()
                self.feedback_message = "the arm did not finish in time"
                return Status.FAILURE
            self.feedback_message = f"{self.get_input('segment')} {100 * arm.progress():.0f}%"
            return Status.RUNNING
        self.feedback_message = f"{self.get_input('segment')} done"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and getattr(self, "_started", None) is not None:
            self.context.backend.arm.stop()  # halted while moving: stop at once
