"""BehaviorTree.CPP v4 decorators as py_trees decorators, with BT.CPP's semantics.

Time-based decorators (Timeout, Delay) read the clock handed to `load_tree` (`now()` in seconds:
the twin's simulated clock, or monotonic time on hardware), never wall time, and act when ticked:
a Timeout whose time ran out fails at the first tick after the deadline, halting its child.

Repeat and RetryUntilSuccessful start the next cycle within the same tick when the child finished
(BT.CPP's tickOnce does the same through its wake-up re-tick). With -1 (forever) they end the tick
with RUNNING after a cycle that finished at once, so an instant child cannot hang the tick — the
one deliberate difference from BT.CPP, where such a tree spins.
"""

from __future__ import annotations

import time
from collections.abc import Generator, Iterator
from typing import Any, ClassVar

import py_trees
from py_trees.common import Status

from executive.bt.errors import TreeRuntimeError
from executive.bt.node import SKIPPED, NodeConfig, TreeNodeMixin
from executive.bt.ports import InputPort

Step = Generator[py_trees.behaviour.Behaviour, None, Status]
_COMPLETED = (Status.SUCCESS, Status.FAILURE)
_EPS_MS = 1e-6  # clock steps of 0.1 s add up to 0.30000000000000004: compare with a little slack


class DecoratorNode(TreeNodeMixin, py_trees.decorators.Decorator):
    """Base of the decorators: subclasses implement `step()`, a generator that ticks the child with
    `yield from self.tick_child()` and returns the decorator's new status."""

    KIND: ClassVar[str] = "Decorator"
    MIN_CHILDREN: ClassVar[int] = 1
    MAX_CHILDREN: ClassVar[int | None] = 1

    def __init__(self, config: NodeConfig, child: py_trees.behaviour.Behaviour):
        py_trees.decorators.Decorator.__init__(self, config.name, child)
        self._configure(config)
        self.reset_state()

    # -- py_trees plumbing -------------------------------------------------------------------------
    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        self._record.started(self)
        t0 = time.perf_counter_ns()  # measures the snapshot's time_ns only; no decision uses wall time
        if self.status != Status.RUNNING:
            self.initialise()
        new_status = yield from self.step()
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        self._record.finished(self, time.perf_counter_ns() - t0)
        yield self

    def stop(self, new_status: Status) -> None:
        was_running = self.status == Status.RUNNING
        if new_status == Status.INVALID:
            self.halt_child()
            self.on_halt()
        self.terminate(new_status)
        self.status = new_status
        if new_status == Status.INVALID:
            self._note_halt(was_running)

    def update(self) -> Status:  # unused: decorators decide in step()
        return self.status

    # -- helpers for step() ------------------------------------------------------------------------
    def step(self) -> Step:  # pragma: no cover - abstract
        raise NotImplementedError
        yield

    def tick_child(self) -> Step:
        yield from self.decorated.tick()
        return self.decorated.status

    def halt_child(self) -> None:
        if self.decorated.status == Status.RUNNING:
            self.decorated.stop(Status.INVALID)

    def on_halt(self) -> None:  # noqa: B027 - a hook
        """What BT.CPP's halt() resets in this decorator (counters, timers)."""

    def reset_state(self) -> None:
        self.on_halt()

    def now(self) -> float:
        if self.clock is None:
            raise TreeRuntimeError(f"{self.where()}: needs a clock, but the tree was loaded without one")
        return float(self.clock.now())


# --------------------------------------------------------------------------------------------- status


class Inverter(DecoratorNode):
    ID = "Inverter"
    DESCRIPTION = "SUCCESS becomes FAILURE and FAILURE becomes SUCCESS; RUNNING passes through."

    def step(self) -> Step:
        status = yield from self.tick_child()
        if status == Status.SUCCESS:
            return Status.FAILURE
        if status == Status.FAILURE:
            return Status.SUCCESS
        return status


class ForceSuccess(DecoratorNode):
    ID = "ForceSuccess"
    DESCRIPTION = "SUCCESS whenever the child finishes; RUNNING passes through."

    def step(self) -> Step:
        status = yield from self.tick_child()
        return Status.SUCCESS if status in _COMPLETED else status


class ForceFailure(DecoratorNode):
    ID = "ForceFailure"
    DESCRIPTION = "FAILURE whenever the child finishes; RUNNING passes through."

    def step(self) -> Step:
        status = yield from self.tick_child()
        return Status.FAILURE if status in _COMPLETED else status


# --------------------------------------------------------------------------------------------- loops


class _CountPort:
    @classmethod
    def check_ports(cls, values: dict[str, Any], children: int) -> list[str]:
        name = cls.PORTS[0].name  # type: ignore[attr-defined]
        value = values.get(name)
        if isinstance(value, int) and value < -1:
            return [f"{name}={value}: expected a count >= 0, or -1 for forever"]
        return []


class RetryUntilSuccessful(_CountPort, DecoratorNode):
    ID = "RetryUntilSuccessful"
    DESCRIPTION = ("Ticks the child again after each failure, up to num_attempts times in all; SUCCESS as "
                   "soon as it succeeds, FAILURE when every attempt failed.")
    PORTS = (InputPort("num_attempts", int, description="attempts in all (-1: retry forever)"),)

    def on_halt(self) -> None:
        self.attempts = 0

    def step(self) -> Step:
        limit = self.get_input("num_attempts")
        again = self.attempts < limit or limit == -1
        while again:
            prev = self.decorated.status
            status = yield from self.tick_child()
            if status == Status.SUCCESS:
                self.attempts = 0
                return Status.SUCCESS
            if status == Status.RUNNING or status == SKIPPED:
                return status
            self.attempts += 1
            self.feedback_message = f"attempt {self.attempts} failed" + (f" of {limit}" if limit >= 0 else "")
            again = self.attempts < limit or limit == -1
            if limit == -1 and prev != Status.RUNNING:
                return Status.RUNNING
        self.attempts = 0
        return Status.FAILURE


class Repeat(_CountPort, DecoratorNode):
    ID = "Repeat"
    DESCRIPTION = ("Ticks the child again after each success, num_cycles times in all; FAILURE as soon as it "
                   "fails, SUCCESS after the last cycle.")
    PORTS = (InputPort("num_cycles", int, description="cycles in all (-1: repeat forever)"),)

    def on_halt(self) -> None:
        self.cycles = 0

    def step(self) -> Step:
        limit = self.get_input("num_cycles")
        again = self.cycles < limit or limit == -1
        while again:
            prev = self.decorated.status
            status = yield from self.tick_child()
            if status == Status.FAILURE:
                self.cycles = 0
                return Status.FAILURE
            if status == Status.RUNNING or status == SKIPPED:
                return status
            self.cycles += 1
            self.feedback_message = f"cycle {self.cycles} done" + (f" of {limit}" if limit >= 0 else "")
            again = self.cycles < limit or limit == -1
            if limit == -1 and prev != Status.RUNNING:
                return Status.RUNNING
        self.cycles = 0
        return Status.SUCCESS


class KeepRunningUntilFailure(DecoratorNode):
    ID = "KeepRunningUntilFailure"
    DESCRIPTION = "RUNNING while the child succeeds (restarting it next tick); FAILURE when it fails."

    def step(self) -> Step:
        status = yield from self.tick_child()
        return Status.FAILURE if status == Status.FAILURE else Status.RUNNING


class RunOnce(DecoratorNode):
    ID = "RunOnce"
    DESCRIPTION = ("Ticks the child until it finishes once; afterwards it is skipped (then_skip) or returns "
                   "the child's first result again, without ticking it.")
    PORTS = (InputPort("then_skip", bool, default=True,
                       description="after the first run: true = SKIPPED, false = repeat the first result"),)

    def reset_state(self) -> None:
        self.done = False
        self.result = Status.INVALID

    # BT.CPP keeps the latch across halts: RunOnce means once per tree instance (until reset).

    def step(self) -> Step:
        if self.done:
            return SKIPPED if self.get_input("then_skip") else self.result
        status = yield from self.tick_child()
        if status in _COMPLETED:
            self.done, self.result = True, status
        return status


# --------------------------------------------------------------------------------------------- time


class Timeout(DecoratorNode):
    ID = "Timeout"
    DESCRIPTION = ("Halts the child and fails when it is still RUNNING msec milliseconds (clock time) after it "
                   "started; otherwise returns the child's status.")
    PORTS = (InputPort("msec", int, description="time limit in milliseconds (0 or less: no limit)"),)

    def on_halt(self) -> None:
        self.started_at: float | None = None

    def step(self) -> Step:
        msec = self.get_input("msec")
        if self.started_at is None:
            self.started_at = self.now()
        elapsed_ms = (self.now() - self.started_at) * 1000.0
        if msec > 0 and self.decorated.status == Status.RUNNING and elapsed_ms + _EPS_MS >= msec:
            self.halt_child()
            self.started_at = None
            self.feedback_message = f"timed out after {elapsed_ms:.0f} ms (limit {msec} ms)"
            return Status.FAILURE
        status = yield from self.tick_child()
        if status != Status.RUNNING:
            self.started_at = None
        return status


class Delay(DecoratorNode):
    ID = "Delay"
    DESCRIPTION = ("RUNNING for delay_msec milliseconds (clock time) from its first tick, then ticks the child "
                   "and returns its status.")
    PORTS = (InputPort("delay_msec", int, description="delay in milliseconds before the child is ticked"),)

    def on_halt(self) -> None:
        self.started_at: float | None = None

    def step(self) -> Step:
        delay = self.get_input("delay_msec")
        if self.started_at is None:
            self.started_at = self.now()
        elapsed_ms = (self.now() - self.started_at) * 1000.0
        if elapsed_ms + _EPS_MS < delay:
            self.feedback_message = f"waiting {delay - elapsed_ms:.0f} ms more"
            return Status.RUNNING
        status = yield from self.tick_child()
        if status != Status.RUNNING:
            self.started_at = None
        return status


# --------------------------------------------------------------------------------------------- subtree


class SubTree(DecoratorNode):
    """The instance of a `<BehaviorTree>` placed by a `<SubTree ID=...>` element (its own scope)."""

    ID = "SubTree"
    KIND = "SubTree"
    DESCRIPTION = "Runs another BehaviorTree of the file with its own blackboard scope."

    def __init__(self, config: NodeConfig, child: py_trees.behaviour.Behaviour, tree_id: str):
        self.tree_id = tree_id
        super().__init__(config, child)

    def step(self) -> Step:
        status = yield from self.tick_child()
        return status


DECORATORS: tuple[type[DecoratorNode], ...] = (
    Inverter, ForceSuccess, ForceFailure, RetryUntilSuccessful, Repeat, KeepRunningUntilFailure, RunOnce,
    Timeout, Delay,
)
