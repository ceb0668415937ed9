"""The run loop: tick a tree at a fixed rate in lockstep with the backend's clock, log every tick,
and score the run (in the twin: objects removed, insecure picks, failed grasps).

Order of one iteration: tick the tree → log the tick (snapshot, blackboard activity, decisions,
perception, robot state) → let 1/tick_hz seconds pass on the backend's clock (the twin steps its
physics; hardware sleeps). On Ctrl-C or any exception the arm is stopped first, then the final
status is written and the log finished.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from py_trees.common import Status

from executive.bt.loader import load_tree
from executive.bt.registry import default_registry
from executive.bt.runtime import RuntimeTree
from executive.context import RunContext
from executive.runlog import RunLogger
from executive.runlog.disturbances import insecure_message

OUTCOMES = {Status.SUCCESS: "SUCCESS", Status.FAILURE: "FAILURE"}


@dataclass
class RunSummary:
    cleared: bool
    removed: int
    objects: int
    insecure_picks: int
    failed_grasps: int
    ticks: int
    sim_s: float
    wall_s: float
    status: str = "UNKNOWN"
    picks: int = 0
    retries: int = 0
    log: str = ""
    pick_records: list[dict] = field(default_factory=list)
    left: dict[str, int] = field(default_factory=dict)  # twin: where the objects not in the tray ended

    def public(self) -> dict:
        """The summary `executive run --json` prints."""
        keys = ("cleared", "removed", "objects", "insecure_picks", "failed_grasps", "ticks", "sim_s", "wall_s")
        d = asdict(self)
        return {k: d[k] for k in keys}


class RunRecorder:
    """Listens to the nodes' events: feeds the log and counts what the summary reports."""

    def __init__(self, ctx: RunContext, logger: RunLogger | None, monitor: Any = None, object_states: Any = None):
        self.ctx, self.logger, self.monitor, self.object_states = ctx, logger, monitor, object_states
        self.failed_grasps = 0
        self.picks = 0
        self.plan_failures = 0
        self.pick_records: list[dict] = []
        # Wall-clock cost per tick (ms): the tree's tick, and writing the tick to the log; the ticks
        # that perceived are marked, so benchmarks can separate perception from the rest.
        self.timings: dict[str, list] = {"tick_ms": [], "log_ms": [], "perceived": []}
        self._perceived_this_tick = False
        self.current_tick = 0  # the tick being run (events during a tick belong to it)
        self._pending: dict[str, Any] = {}
        self._grasp: dict[str, Any] = {}  # the target and grasp last chosen: what the next approach picks
        self._pick: dict[str, Any] = {}  # the same, frozen when the approach starts
        self._phase = ""  # the tree's running leaf at the last tick: what a disturbance happened during
        ctx.events.subscribe(self.on_event)

    def now_ns(self) -> int:
        return int(round(self.ctx.backend.clock.now() * 1e9))

    def on_event(self, event: str, data: dict) -> None:
        if event == "perceived":
            self._perceived_this_tick = True
            if data.get("mid_pick"):
                return  # the test lift's frames: the pick, and the round's perception, go on
            self._flush_perception()
            self._end_pick()
            self._pending = {"frame": data["frame"], "tick": self.current_tick}
        elif event == "stack":
            self._pending["graph"] = data["graph"]
        elif event == "grasps":
            self._pending["grasps"] = data["grasps"]
        elif event == "decision":
            if data.get("kind") == "target":
                self._pending["target"] = data.get("chosen")
                chosen, labels = data.get("chosen"), data.get("objects") or []
                self._grasp = {"target_label": labels[chosen] if chosen is not None and chosen < len(labels) else None}
            elif data.get("kind") == "grasp":
                self._pending["chosen_grasp"] = data.get("chosen")
            if self.logger:
                self.logger.decision(
                    self.now_ns(),
                    data.get("kind", "?"),
                    data.get("chosen"),
                    data.get("candidates", []),
                    [data.get("scores", {})],
                    data.get("reasons", {}),
                )
        elif event == "grasp_pose":
            self._grasp.update(
                shallow=bool(data["shallow"]),
                widened=bool(data["widened"]),
                turned=bool(data.get("turned", False)),
                turned_deg=data.get("turned_deg"),
                lean_deg=data.get("lean_deg"),
                shifted_m=float(data.get("shifted_m", 0.0)),
                squared_deg=float(data.get("squared_deg", 0.0)),
                recentred_m=float(data.get("recentred_m", 0.0)),
                opening_m=float(data["opening_m"]),
            )
        elif event == "segment_started":
            # A pick starts when the arm sets off for the pre-grasp: the way in can knock a neighbour too.
            if data["segment"] == "to_pregrasp":
                self.picks += 1
                self._pick = dict(self._grasp)
                if self.monitor is not None:
                    self.monitor.begin(None)
            if self.logger:
                traj = data["trajectory"]
                pts = np.array(
                    [self.ctx.kinematics.fk(q)[:3, 3] for q in traj.positions[:: max(1, len(traj.positions) // 60)]]
                )
                self.logger.trajectory(self.now_ns(), pts)
        elif event == "verify" and data.get("check") == "lifted_alone":
            self._pick["set_back"] = not data.get("ok")  # the test lift put the object back down
        elif event == "verify" and data.get("check") == "held":
            # The pick's record says whether its grasp held, so failed grasps can be told apart by kind.
            self._pick["held"] = bool(data.get("ok"))
            self.failed_grasps += not data.get("ok")
        elif event == "plan_failed":
            self.plan_failures += 1
        if self.logger and event in ("plan_failed", "rejected"):
            self.logger.log(self.now_ns(), "warning", f"{event}: {data.get('reason') or data.get('reasons')}")

    def _end_pick(self) -> None:
        if self.monitor is not None and self.monitor.active:
            record = self.monitor.end(self._phase)
            if record is not None:
                self.pick_records.append(
                    {
                        "insecure": record.insecure,
                        "disturbed": {str(k): v for k, v in record.disturbed.items()},
                        "crossed_during": {str(k): v for k, v in record.crossed_during.items()},
                        "picked_label": record.picked_label,
                        "resting_on_picked": record.resting_on_picked,
                        **self._pick,
                    }
                )
                if record.insecure and self.logger:
                    self.logger.log(self.now_ns(), "warning", insecure_message(record.disturbed))

    def _flush_perception(self) -> None:
        p, self._pending = self._pending, {}
        if not p or self.logger is None:
            return
        graph = p.get("graph")
        dets = graph.detections if graph is not None else []
        self.logger.perception(
            int(round(p["frame"].stamp * 1e9)),
            p["frame"],
            dets,
            p.get("grasps", []),
            graph.adjacency if graph is not None else None,
            None,
            p.get("target"),
            chosen_grasp=p.get("chosen_grasp"),
            tick=p.get("tick"),
        )

    def after_tick(self, tree: RuntimeTree, tick: int, status: Status, tick_s: float = 0.0) -> None:
        self.timings["tick_ms"].append(tick_s * 1e3)
        self.timings["perceived"].append(self._perceived_this_tick)
        self._perceived_this_tick = False
        if self.monitor is not None:
            tip = tree.tip()
            self._phase = tip.name if tip is not None else ""
            self.monitor.observe(self._phase)
        start = time.perf_counter()
        self._log_tick(tree, tick, status)
        self.timings["log_ms"].append((time.perf_counter() - start) * 1e3)
        self.current_tick = tick + 1

    def _log_tick(self, tree: RuntimeTree, tick: int, status: Status) -> None:
        if self.logger is None:
            return
        stamp = self.now_ns()
        activity = [
            {"key": a["key"], "access": a["op"], "value": a["value"], "client": f"{a['node']}.{a['port']}"}
            for a in tree.blackboard_activity()
        ]
        self.logger.tick(tick, stamp, tree.snapshot(), activity, status.value)
        backend = self.ctx.backend
        js = backend.arm.joint_state()
        self.logger.joint_state(stamp, list(js.names), js.position, js.velocity)
        self.logger.gripper(stamp, backend.gripper.finger_positions(), backend.gripper.is_holding())
        self.logger.transforms(
            stamp,
            getattr(backend.camera, "model", None) and backend.camera.model.T_base_camera(),
            self.ctx.kinematics.fk(js.position),
        )
        if self.object_states is not None and tick % 10 == 0:
            self.logger.scene_objects(stamp, self.object_states())

    def finish(self) -> None:
        self._flush_perception()
        self._end_pick()


def tick_loop(
    tree: RuntimeTree,
    ctx: RunContext,
    recorder: RunRecorder,
    max_ticks: int,
    realtime: bool = False,
) -> tuple[Status, int]:
    """Tick until SUCCESS/FAILURE or max_ticks; returns the final status and the ticks done."""
    dt = 1.0 / ctx.settings.tick_hz
    status = Status.INVALID
    ticks = 0
    wall_start = time.perf_counter()
    sim_start = ctx.backend.clock.now()
    while ticks < max_ticks:
        t0 = time.perf_counter()
        status = tree.tick()
        recorder.after_tick(tree, ticks, status, time.perf_counter() - t0)
        ticks += 1
        if status in OUTCOMES:
            break
        ctx.backend.clock.advance(dt)
        if realtime:
            ahead = (ctx.backend.clock.now() - sim_start) - (time.perf_counter() - wall_start)
            if ahead > 0:
                time.sleep(ahead)
    return status, ticks


def load_and_setup(tree_path: Path, ctx: RunContext) -> RuntimeTree:
    tree = load_tree(str(tree_path), default_registry(), ctx, ctx.backend.clock)
    tree.setup()
    return tree
