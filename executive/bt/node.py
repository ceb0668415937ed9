"""The base class of our own behaviour-tree nodes, and the port access every node kind shares.

Write a node by subclassing `Node` (a `py_trees.behaviour.Behaviour`) and declaring what it is:

    from executive.bt import InputPort, Node, OutputPort, Status

    class IsPileCleared(Node):
        ID = "IsPileCleared"                        # the element name in tree files
        KIND = "Condition"                          # "Action" (default) or "Condition"
        DESCRIPTION = "SUCCESS when no object is left on the table."
        PORTS = (
            InputPort("graph", "StackGraph", description="the latest reasoned scene"),
            InputPort("min_objects", int, default=1, description="fewer than this counts as cleared"),
            OutputPort("remaining", int, description="objects still on the table"),
        )

        def update(self) -> Status:
            n = len(self.get_input("graph").detections)
            self.set_output("remaining", n)
            self.feedback_message = f"{n} objects left"
            return Status.SUCCESS if n < self.get_input("min_objects") else Status.FAILURE

and register the class (`NodeRegistry.register`, or list it in `executive.nodes.NODES`).

What a node gets (all set before `setup()`; the loader builds nodes, you never call `__init__`):

- `self.get_input(name)` / `self.has_input(name)` / `self.set_output(name, value)`: typed port
  access (see ports.py). Every blackboard read and write is recorded for the per-tick log.
- `self.context`: the run's shared context (backend, models, configuration) handed to `load_tree`;
  opaque to the framework.
- `self.clock`: the run loop's clock (`now()` in seconds: simulated in the twin). Use it for every
  time-based decision; never read wall time.
- `self.name` (instance name: the `name=` attribute, else the ID), `self.uid` (stable int: the
  node's pre-order index in the loaded tree), `self.source` ((file, line) of its element).
- `self.feedback_message`: a short human-readable note, logged with the node's status each tick.

The py_trees lifecycle applies: `setup()` once before the first tick (load weights, check
hardware; raise with a clear message), `initialise()` whenever the node is ticked while not
RUNNING, `update() -> Status` every tick (fast, non-blocking: start long work and return RUNNING,
poll it on later ticks), `terminate(new_status)` when it finishes or is halted (INVALID: stop what
you started, e.g. the arm). Do not override `tick()` or `stop()`; they record the per-tick snapshot.
Override `reset_state()` only if the node keeps state that must not survive `RuntimeTree.reset()`
(better: keep none; put decisions on the blackboard). If a node must override `__init__`, take
`(self, config)` and call `super().__init__(config)` first.

Status.INVALID returned from `update()` means SKIPPED (BT.CPP's fourth status): controls go past a
skipped child as if it were not there. Only builtins such as RunOnce should need it.

Port misuse while ticking (reading an entry nothing wrote, a value of the wrong type) raises
`TreeRuntimeError` whose message starts with `self.where()` (`file:line: ID 'name'`). To reject
bad literal values when the file is validated, override the classmethod
`check_ports(values, children) -> list[str]` (values: port → converted literal/default, or the
`KeyRef` of a `{key}` binding). For unit tests, build a single node with
`executive.bt.instantiate_node(cls, {"port": "{key}", ...}, context=..., clock=..., blackboard=...)`
and tick it with `node.tick_once()`.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, ClassVar

import py_trees
from py_trees.common import Status

from executive.bt.blackboard import Scope
from executive.bt.errors import TreeRuntimeError
from executive.bt.ports import Port, coerce_value

KINDS = ("Action", "Condition", "Control", "Decorator", "SubTree")

SKIPPED = Status.INVALID
"""BT.CPP's SKIPPED: a node that ends a tick INVALID was skipped; controls pass over it."""


@dataclass(frozen=True)
class Literal:
    """A port given a literal in the tree file (or by its default), already converted."""

    value: Any


@dataclass(frozen=True)
class BoundKey:
    """A port bound to a blackboard entry: the owning scope and the entry's name there."""

    scope: Scope
    key: str
    written: str  # as in the file, e.g. "{target}", for messages


Binding = Literal | BoundKey | None  # None: an optional port that nothing gives


class TickRecord:
    """Which nodes were ticked (and halted) during the current tick, with their time, for snapshots."""

    def __init__(self) -> None:
        self.entries: dict[int, dict[str, Any]] = {}

    def clear(self) -> None:
        self.entries = {}

    def _entry(self, node: TreeNodeMixin) -> dict[str, Any]:
        entry = self.entries.get(node.uid)
        if entry is None:
            entry = self.entries[node.uid] = {"node": node, "time_ns": 0, "status": None, "ticks": 0}
        return entry

    def started(self, node: TreeNodeMixin) -> None:
        self._entry(node)  # registers the visit order (pre-order of first entry)

    def finished(self, node: TreeNodeMixin, elapsed_ns: int) -> None:
        entry = self._entry(node)
        entry["time_ns"] += elapsed_ns
        entry["ticks"] += 1
        entry["status"] = "SKIPPED" if node.status == Status.INVALID else node.status.value

    def halted(self, node: TreeNodeMixin) -> None:
        entry = self._entry(node)
        entry["status"] = "IDLE"


@dataclass
class NodeConfig:
    """What the loader hands a node: identity, port bindings, the run's context and clock."""

    name: str
    node_id: str
    uid: int
    bindings: dict[str, Binding]
    context: Any = None
    clock: Any = None
    source: tuple[str, int] = ("<python>", 0)
    scope: Scope | None = None
    record: TickRecord = field(default_factory=TickRecord)


class TreeNodeMixin:
    """Port access, identity and tick recording shared by leaves, controls, decorators and subtrees."""

    ID: ClassVar[str] = ""
    KIND: ClassVar[str] = "Action"
    DESCRIPTION: ClassVar[str] = ""
    PORTS: ClassVar[tuple[Port, ...]] = ()
    MIN_CHILDREN: ClassVar[int] = 0
    MAX_CHILDREN: ClassVar[int | None] = 0
    KEY_NAME_PORTS: ClassVar[tuple[str, ...]] = ()  # ports whose literal names an entry (SetBlackboard)

    # set by _configure
    uid: int
    node_id: str
    context: Any
    clock: Any
    source: tuple[str, int]

    # -- class-level metadata (used by the loader, validator and model export) -----------------------
    @classmethod
    def port(cls, name: str) -> Port | None:
        for p in cls.PORTS:
            if p.name == name:
                return p
        return None

    @classmethod
    def check_ports(cls, values: dict[str, Any], children: int) -> list[str]:
        """Extra static checks at load time; return one message per problem. Override to add your own.

        `values`: port name -> the converted literal (or default) for ports given one, or the
        `KeyRef` for ports bound to the blackboard; `children`: the number of child elements."""
        return []

    # -- wiring ----------------------------------------------------------------------------------------
    def _configure(self, config: NodeConfig) -> None:
        self.uid = config.uid
        self.node_id = config.node_id
        self.context = config.context
        self.clock = config.clock
        self.source = config.source
        self._bindings = dict(config.bindings)
        self._scope = config.scope
        self._record = config.record

    def where(self) -> str:
        """`file:line: ID 'name'` of this node, to start error messages."""
        return f"{self.source[0]}:{self.source[1]}: {self.node_id} '{self.name}'"  # type: ignore[attr-defined]

    def reset_state(self) -> None:  # noqa: B027 - a hook, empty by default
        """Forget state kept across ticks (counters, latches); called by RuntimeTree.reset()."""

    # -- ports -------------------------------------------------------------------------------------------
    def _lookup(self, name: str) -> tuple[Port, Binding]:
        port = type(self).port(name)
        if port is None:
            known = ", ".join(p.name for p in self.PORTS) or "none"
            raise TreeRuntimeError(f"{self.where()}: no port named '{name}' (ports: {known})")
        return port, self._bindings.get(name)

    def has_input(self, name: str) -> bool:
        """True when `get_input(name)` has a value to return (a literal, or a written entry)."""
        port, binding = self._lookup(name)
        if isinstance(binding, Literal):
            return True
        if isinstance(binding, BoundKey):
            return binding.key in binding.scope.entries
        return False

    def get_input(self, name: str) -> Any:
        """The value of input (or inout) port `name`, as the port's type.

        Raises TreeRuntimeError when the port is bound to an entry nothing has written yet, or the
        entry holds a value of another type."""
        port, binding = self._lookup(name)
        if not port.reads:
            raise TreeRuntimeError(f"{self.where()}: '{name}' is an output port; it cannot be read")
        if isinstance(binding, Literal):
            return binding.value
        if binding is None:
            raise TreeRuntimeError(f"{self.where()}: optional input port '{name}' was given no value "
                                   "(check has_input() first)")
        entries = binding.scope.entries
        if binding.key not in entries:
            raise TreeRuntimeError(f"{self.where()}: input port '{name}' reads {binding.written} "
                                   f"(entry '{binding.key}' of scope {binding.scope.path}), which nothing has "
                                   "written yet")
        value = entries[binding.key]
        binding.scope.board.record("read", binding.scope, binding.key, value, self.uid, self.name, name)  # type: ignore[attr-defined]
        try:
            return coerce_value(port, value)
        except ValueError as e:
            raise TreeRuntimeError(f"{self.where()}: input port '{name}' reads {binding.written}: {e}") from None

    def set_output(self, name: str, value: Any) -> None:
        """Write `value` to output (or inout) port `name`: type-checked, recorded."""
        port, binding = self._lookup(name)
        if not port.writes:
            raise TreeRuntimeError(f"{self.where()}: '{name}' is an input port; it cannot be written")
        if port.ptype.name == "float" and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not port.ptype.check(value):
            raise TreeRuntimeError(f"{self.where()}: output port '{name}' ({port.type_name}) cannot take "
                                   f"{type(value).__name__} {value!r:.60}")
        if binding is None:
            return  # an optional output nobody listens to
        assert isinstance(binding, BoundKey)
        binding.scope.entries[binding.key] = value
        binding.scope.board.record("write", binding.scope, binding.key, value, self.uid, self.name, name)  # type: ignore[attr-defined]

    # -- recording helpers for tick()/stop() of the concrete bases -------------------------------
    def _note_halt(self, was_running: bool) -> None:
        if was_running:
            self._record.halted(self)


class Node(TreeNodeMixin, py_trees.behaviour.Behaviour):
    """Base class of leaves (KIND "Action" or "Condition"): implement `update()`; see the module doc."""

    KIND: ClassVar[str] = "Action"

    def __init__(self, config: NodeConfig):
        py_trees.behaviour.Behaviour.__init__(self, config.name)
        self._configure(config)

    def update(self) -> Status:  # pragma: no cover - subclasses implement it
        raise NotImplementedError(f"{type(self).__name__} must implement update()")

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """py_trees' tick, timed and recorded for the snapshot (do not override)."""
        self._record.started(self)
        t0 = time.perf_counter_ns()
        for node in py_trees.behaviour.Behaviour.tick(self):
            self._record.finished(self, time.perf_counter_ns() - t0)
            yield node

    def stop(self, new_status: Status) -> None:
        """py_trees' stop, with halts recorded for the snapshot (do not override)."""
        was_running = self.status == Status.RUNNING
        py_trees.behaviour.Behaviour.stop(self, new_status)
        if new_status == Status.INVALID:
            self._note_halt(was_running)
