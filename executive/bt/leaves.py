"""BehaviorTree.CPP v4 builtin leaves: AlwaysSuccess, AlwaysFailure, Sleep, SetBlackboard, UnsetBlackboard.

`Script` (BT.CPP's small expression language, also behind the `_skipIf`/`_onSuccess`… attributes)
is not implemented: SetBlackboard covers writing constants and copying entries, which is what our
trees need. The validator says so when a file uses it.
"""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from executive.bt.errors import TreeRuntimeError
from executive.bt.node import Node
from executive.bt.ports import InputPort, KeyRef

_EPS_MS = 1e-6


class AlwaysSuccess(Node):
    ID = "AlwaysSuccess"
    DESCRIPTION = "Returns SUCCESS."

    def update(self) -> Status:
        return Status.SUCCESS


class AlwaysFailure(Node):
    ID = "AlwaysFailure"
    DESCRIPTION = "Returns FAILURE."

    def update(self) -> Status:
        return Status.FAILURE


class Sleep(Node):
    ID = "Sleep"
    DESCRIPTION = "RUNNING until msec milliseconds of clock time have passed since its first tick, then SUCCESS."
    PORTS = (InputPort("msec", int, description="how long to wait, in milliseconds"),)

    def initialise(self) -> None:
        self.started_at = self._now()

    def update(self) -> Status:
        msec = self.get_input("msec")
        elapsed_ms = (self._now() - self.started_at) * 1000.0
        if msec <= 0 or elapsed_ms + _EPS_MS >= msec:
            return Status.SUCCESS
        self.feedback_message = f"{msec - elapsed_ms:.0f} ms left"
        return Status.RUNNING

    def _now(self) -> float:
        if self.clock is None:
            raise TreeRuntimeError(f"{self.where()}: needs a clock, but the tree was loaded without one")
        return float(self.clock.now())


class _KeyNamePort:
    """Nodes whose port holds the *name* of an entry (BT.CPP's SetBlackboard convention)."""

    KEY_PORT = "output_key"

    @classmethod
    def check_ports(cls, values: dict[str, Any], children: int) -> list[str]:
        value = values.get(cls.KEY_PORT)
        if isinstance(value, KeyRef):
            return [f"{cls.KEY_PORT} names the entry itself: write {cls.KEY_PORT}=\"{value.key}\", not \"{value}\""]
        if isinstance(value, str) and not value.lstrip("@"):
            return [f"{cls.KEY_PORT} must name a blackboard entry"]
        return []

    def _target(self) -> tuple[Any, str]:
        key = self.get_input(self.KEY_PORT)  # type: ignore[attr-defined]
        return self._scope.resolve(key.lstrip("@"), key.startswith("@"))  # type: ignore[attr-defined]


class SetBlackboard(_KeyNamePort, Node):
    ID = "SetBlackboard"
    DESCRIPTION = ("Writes value into the entry named output_key: a literal is stored as a string (typed ports "
                   "convert it when they read it), a {key} copies that entry.")
    PORTS = (
        InputPort("value", "any", description="the literal to store, or {key} of an entry to copy"),
        InputPort("output_key", str, description="name of the entry to write (without braces)"),
    )
    KEY_NAME_PORTS = ("output_key",)

    def update(self) -> Status:
        value = self.get_input("value")
        scope, key = self._target()
        scope.entries[key] = value
        scope.board.record("write", scope, key, value, self.uid, self.name, "output_key")
        return Status.SUCCESS


class UnsetBlackboard(_KeyNamePort, Node):
    ID = "UnsetBlackboard"
    DESCRIPTION = "Removes the entry named key, so ports bound to it read as never written."
    KEY_PORT = "key"
    PORTS = (InputPort("key", str, description="name of the entry to remove (without braces)"),)
    KEY_NAME_PORTS = ("key",)

    def update(self) -> Status:
        scope, key = self._target()
        scope.entries.pop(key, None)
        scope.board.record("write", scope, key, None, self.uid, self.name, "key")
        return Status.SUCCESS


LEAVES: tuple[type[Node], ...] = (AlwaysSuccess, AlwaysFailure, Sleep, SetBlackboard, UnsetBlackboard)
