"""BehaviorTree.CPP v4 control nodes as py_trees composites, with BT.CPP's semantics.

py_trees' own composites differ in details that matter to a tree written for BT.CPP (when a
RUNNING child is re-ticked, what a failure restarts, Parallel thresholds), so each control here
re-implements BT.CPP's `tick()` in py_trees' generator style:

| control            | child FAILURE (SUCCESS for Fallbacks)   | child RUNNING                          |
|--------------------|-----------------------------------------|----------------------------------------|
| Sequence           | restart from the first child            | tick the same child again next time    |
| SequenceWithMemory | tick the failed child again next time   | tick the same child again next time    |
| ReactiveSequence   | restart                                 | restart: earlier children re-ticked;   |
|                    |                                         | an earlier failure halts the later one |
| Fallback           | (on SUCCESS) restart                    | tick the same child again next time    |
| ReactiveFallback   | (on SUCCESS) restart                    | restart                                |

Halting means py_trees' `stop(INVALID)` on a RUNNING child (its `terminate(INVALID)` runs).
A child that ends its tick INVALID was SKIPPED (see node.py); controls pass over it as BT.CPP does.

Within one tick a Sequence moves on to the next child as soon as one succeeds (BT.CPP's tickOnce
does the same through its wake-up re-tick). `AsyncSequence` / `AsyncFallback` instead end the tick
with RUNNING after every child that finished at once, so a long chain of instant children spreads
over several ticks.
"""

from __future__ import annotations

import time
from collections.abc import Generator, Iterable, Iterator
from typing import Any, ClassVar

import py_trees
from py_trees.common import Status

from executive.bt.errors import TreeRuntimeError
from executive.bt.node import SKIPPED, NodeConfig, TreeNodeMixin
from executive.bt.ports import InputPort

Step = Generator[py_trees.behaviour.Behaviour, None, Status]


class ControlNode(TreeNodeMixin, py_trees.composites.Composite):
    """Base of the controls: subclasses implement `step()`, a generator that ticks children with
    `yield from self.tick_child(child)` and returns the control's new status."""

    KIND: ClassVar[str] = "Control"
    MIN_CHILDREN: ClassVar[int] = 1
    MAX_CHILDREN: ClassVar[int | None] = None

    def __init__(self, config: NodeConfig, children: Iterable[py_trees.behaviour.Behaviour]):
        py_trees.composites.Composite.__init__(self, config.name, list(children))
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

    def stop(self, new_status: Status = Status.INVALID) -> None:
        was_running = self.status == Status.RUNNING
        if new_status == Status.INVALID:
            self.halt_children()
            self.on_halt()
            self.current_child = None
        self.terminate(new_status)
        self.status = new_status
        if new_status == Status.INVALID:
            self._note_halt(was_running)

    def update(self) -> Status:  # unused: controls decide in step()
        return self.status

    # -- helpers for step() ------------------------------------------------------------------------
    def step(self) -> Step:  # pragma: no cover - abstract
        raise NotImplementedError
        yield

    def tick_child(self, child: py_trees.behaviour.Behaviour) -> Step:
        """Tick one child; returns its status (SKIPPED when it ended INVALID)."""
        self.current_child = child
        yield from child.tick()
        return child.status

    def halt_child(self, index: int) -> None:
        child = self.children[index]
        if child.status == Status.RUNNING:
            child.stop(Status.INVALID)

    def halt_children(self, start: int = 0) -> None:
        """BT.CPP's resetChildren/haltChildren: halt every RUNNING child from `start` on."""
        for i in range(start, len(self.children)):
            self.halt_child(i)

    def on_halt(self) -> None:  # noqa: B027 - a hook
        """What BT.CPP's halt() resets in this control (its position, counters)."""

    def reset_state(self) -> None:
        self.on_halt()


# --------------------------------------------------------------------------------------------- sequences


class Sequence(ControlNode):
    ID = "Sequence"
    DESCRIPTION = ("Ticks its children in order while they succeed. A RUNNING child is ticked again next "
                   "time (earlier children are not); a failure restarts from the first child.")
    ASYNC = False

    def on_halt(self) -> None:
        self.index = 0
        self.skipped = 0

    def step(self) -> Step:
        n = len(self.children)
        if self.status != Status.RUNNING:
            self.skipped = 0
        while self.index < n:
            prev = self.children[self.index].status
            status = yield from self.tick_child(self.children[self.index])
            if status == Status.RUNNING:
                return Status.RUNNING
            if status == Status.FAILURE:
                self.halt_children()
                self.index = 0
                return Status.FAILURE
            self.index += 1
            if status == SKIPPED:
                self.skipped += 1
            elif self.ASYNC and prev != Status.RUNNING and self.index < n:
                return Status.RUNNING
        all_skipped = self.skipped == n
        self.halt_children()
        self.on_halt()
        return SKIPPED if all_skipped else Status.SUCCESS


class AsyncSequence(Sequence):
    ID = "AsyncSequence"
    DESCRIPTION = "A Sequence that ends the tick (RUNNING) after every child that succeeded at once."
    ASYNC = True


class SequenceWithMemory(ControlNode):
    ID = "SequenceWithMemory"
    DESCRIPTION = ("Ticks its children in order while they succeed; after a failure, the next tick resumes "
                   "at the child that failed instead of restarting.")

    def reset_state(self) -> None:
        self.index = 0
        self.skipped = 0

    # BT.CPP's halt() keeps the position too ("should we reset it or not?"), so on_halt does nothing.

    def step(self) -> Step:
        n = len(self.children)
        if self.status != Status.RUNNING:
            self.skipped = 0
        while self.index < n:
            status = yield from self.tick_child(self.children[self.index])
            if status == Status.RUNNING:
                return Status.RUNNING
            if status == Status.FAILURE:
                self.halt_children(self.index)
                return Status.FAILURE
            self.index += 1
            if status == SKIPPED:
                self.skipped += 1
        all_skipped = self.skipped == n
        self.halt_children()
        self.reset_state()
        return SKIPPED if all_skipped else Status.SUCCESS


class ReactiveSequence(ControlNode):
    ID = "ReactiveSequence"
    DESCRIPTION = ("Ticks every child from the first on every tick; when an earlier child fails, a RUNNING "
                   "later child is halted. Use it to guard a long action with conditions.")

    def step(self) -> Step:
        all_skipped = True
        for i, child in enumerate(self.children):
            status = yield from self.tick_child(child)
            all_skipped &= status == SKIPPED
            if status == Status.RUNNING:
                for j in range(len(self.children)):
                    if j != i:
                        self.halt_child(j)
                return Status.RUNNING
            if status == Status.FAILURE:
                self.halt_children()
                return Status.FAILURE
        self.halt_children()
        return SKIPPED if all_skipped else Status.SUCCESS


# --------------------------------------------------------------------------------------------- fallbacks


class Fallback(ControlNode):
    ID = "Fallback"
    DESCRIPTION = ("Tries its children in order until one succeeds. A RUNNING child is ticked again next "
                   "time; a success restarts from the first child; FAILURE when all failed.")
    ASYNC = False

    def on_halt(self) -> None:
        self.index = 0
        self.skipped = 0

    def step(self) -> Step:
        n = len(self.children)
        if self.status != Status.RUNNING:
            self.skipped = 0
        while self.index < n:
            prev = self.children[self.index].status
            status = yield from self.tick_child(self.children[self.index])
            if status == Status.RUNNING:
                return Status.RUNNING
            if status == Status.SUCCESS:
                self.halt_children()
                self.index = 0
                return Status.SUCCESS
            self.index += 1
            if status == SKIPPED:
                self.skipped += 1
            elif self.ASYNC and prev != Status.RUNNING and self.index < n:
                return Status.RUNNING
        all_skipped = self.skipped == n
        self.halt_children()
        self.on_halt()
        return SKIPPED if all_skipped else Status.FAILURE


class AsyncFallback(Fallback):
    ID = "AsyncFallback"
    DESCRIPTION = "A Fallback that ends the tick (RUNNING) after every child that failed at once."
    ASYNC = True


class ReactiveFallback(ControlNode):
    ID = "ReactiveFallback"
    DESCRIPTION = ("Ticks its children from the first on every tick until one succeeds; a child that starts "
                   "RUNNING halts the others.")

    def step(self) -> Step:
        all_skipped = True
        for i, child in enumerate(self.children):
            status = yield from self.tick_child(child)
            all_skipped &= status == SKIPPED
            if status == Status.RUNNING:
                for j in range(len(self.children)):
                    if j != i:
                        self.halt_child(j)
                return Status.RUNNING
            if status == Status.SUCCESS:
                self.halt_children()
                return Status.SUCCESS
        self.halt_children()
        return SKIPPED if all_skipped else Status.FAILURE


# --------------------------------------------------------------------------------------------- parallel


def _threshold(value: int, children: int) -> int:
    """BT.CPP: a negative threshold counts from the number of children (-1 = all)."""
    return max(children + value + 1, 0) if value < 0 else value


class Parallel(ControlNode):
    ID = "Parallel"
    DESCRIPTION = ("Ticks all children (one after another) every tick, skipping those that finished; SUCCESS "
                   "once success_count succeeded, FAILURE once failure_count failed or success became "
                   "impossible. Running children are halted when it finishes.")
    PORTS = (
        InputPort("success_count", int, default=-1,
                  description="children that must succeed (negative: counted from the number of children, -1 = all)"),
        InputPort("failure_count", int, default=1,
                  description="children whose failure makes the Parallel fail (negative as for success_count)"),
    )

    @classmethod
    def check_ports(cls, values: dict[str, Any], children: int) -> list[str]:
        problems = []
        for name in ("success_count", "failure_count"):
            value = values.get(name)
            if isinstance(value, int) and not isinstance(value, bool):
                problems += _threshold_problem(name, value, children)
        return problems

    def on_halt(self) -> None:
        self.completed: set[int] = set()
        self.successes = 0
        self.failures = 0

    def step(self) -> Step:
        n = len(self.children)
        raw_success, raw_failure = self.get_input("success_count"), self.get_input("failure_count")
        for name, value in (("success_count", raw_success), ("failure_count", raw_failure)):
            problems = _threshold_problem(name, value, n)
            if problems:
                raise TreeRuntimeError(f"{self.where()}: {problems[0]}")
        need_success, need_failure = _threshold(raw_success, n), _threshold(raw_failure, n)
        skipped = 0
        for i, child in enumerate(self.children):
            if i not in self.completed:
                status = yield from self.tick_child(child)
                if status == SKIPPED:
                    skipped += 1
                elif status == Status.SUCCESS:
                    self.completed.add(i)
                    self.successes += 1
                elif status == Status.FAILURE:
                    self.completed.add(i)
                    self.failures += 1
            if self.successes >= need_success or (raw_success < 0 and self.successes + skipped >= need_success):
                self.on_halt()
                self.halt_children()
                return Status.SUCCESS
            if n - self.failures < need_success or self.failures >= need_failure:
                self.on_halt()
                self.halt_children()
                return Status.FAILURE
        self.feedback_message = f"{self.successes} succeeded, {self.failures} failed of {n}"
        return SKIPPED if skipped == n else Status.RUNNING


def _threshold_problem(name: str, value: int, children: int) -> list[str]:
    resolved = _threshold(value, children)
    if resolved == 0:
        return [f"{name}={value} counts 0 children; use 1 or more (negative counts from the number of children)"]
    if resolved > children:
        return [f"{name}={value} needs {resolved} children but the Parallel has {children}"]
    return []


# --------------------------------------------------------------------------------------------- branches


class IfThenElse(ControlNode):
    ID = "IfThenElse"
    DESCRIPTION = ("2 or 3 children: if the first succeeds, tick the second; if it fails, tick the third "
                   "(or fail when there is none). The condition is not re-ticked while a branch runs.")
    MIN_CHILDREN = 2
    MAX_CHILDREN = 3

    def on_halt(self) -> None:
        self.branch = 0

    def step(self) -> Step:
        if self.branch == 0:
            status = yield from self.tick_child(self.children[0])
            if status == Status.RUNNING:
                return Status.RUNNING
            if status == SKIPPED:
                return SKIPPED
            if status == Status.SUCCESS:
                self.branch = 1
            elif len(self.children) == 3:
                self.branch = 2
            else:
                return Status.FAILURE
        status = yield from self.tick_child(self.children[self.branch])
        if status == Status.RUNNING:
            return Status.RUNNING
        self.halt_children()
        self.branch = 0
        return status


class WhileDoElse(ControlNode):
    ID = "WhileDoElse"
    DESCRIPTION = ("2 or 3 children, reactive: the first is ticked every tick; while it succeeds tick the "
                   "second, otherwise the third (halting the other branch), or fail when there is none.")
    MIN_CHILDREN = 2
    MAX_CHILDREN = 3

    def step(self) -> Step:
        condition = yield from self.tick_child(self.children[0])
        if condition == Status.RUNNING:
            return Status.RUNNING
        if condition == SKIPPED:
            return SKIPPED
        three = len(self.children) == 3
        if condition == Status.SUCCESS:
            if three:
                self.halt_child(2)
            status = yield from self.tick_child(self.children[1])
        elif three:
            self.halt_child(1)
            status = yield from self.tick_child(self.children[2])
        else:
            status = Status.FAILURE
        if status == Status.RUNNING:
            return Status.RUNNING
        self.halt_children()
        return status


CONTROLS: tuple[type[ControlNode], ...] = (
    Sequence, AsyncSequence, SequenceWithMemory, ReactiveSequence,
    Fallback, AsyncFallback, ReactiveFallback,
    Parallel, IfThenElse, WhileDoElse,
)
