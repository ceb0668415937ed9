"""Small nodes for the BT tests: scripted statuses, counters of ticks/halts, typed ports, a fake clock."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from py_trees.common import Status

from executive.bt import InputPort, Node, NodeRegistry, OutputPort, load_tree
from executive.bt.node import SKIPPED

_CODES = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING, "K": SKIPPED}


class FakeClock:
    """A clock the test moves by hand (seconds)."""

    def __init__(self, t: float = 0.0):
        self.t = t

    def now(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt


class Scripted(Node):
    """Returns the statuses of `script` in turn (S, F, R, K = skipped), repeating the last one."""

    ID = "Scripted"
    DESCRIPTION = "Returns scripted statuses, for tests."
    PORTS = (InputPort("script", str, description="comma-separated S/F/R/K"),)

    def setup(self, **kwargs: Any) -> None:
        self.script = [_CODES[c.strip()] for c in self.get_input("script").split(",")]
        self.ticks = 0
        self.inits = 0
        self.halts = 0
        self.terminations: list[Status] = []

    def initialise(self) -> None:
        self.inits += 1

    def update(self) -> Status:
        status = self.script[min(self.ticks, len(self.script) - 1)]
        self.ticks += 1
        return status

    def terminate(self, new_status: Status) -> None:
        self.terminations.append(new_status)
        if new_status == Status.INVALID:
            self.halts += 1


class IsSet(Node):
    """A condition on a bool port: SUCCESS when true."""

    ID = "IsSet"
    KIND = "Condition"
    DESCRIPTION = "SUCCESS when flag is true."
    PORTS = (InputPort("flag", bool, description="the flag to test"),)

    def setup(self, **kwargs: Any) -> None:
        self.ticks = 0

    def update(self) -> Status:
        self.ticks += 1
        return Status.SUCCESS if self.get_input("flag") else Status.FAILURE


class Thing:
    """A named, non-scalar type for port tests."""

    def __init__(self, n: int):
        self.n = n


class MakeThing(Node):
    ID = "MakeThing"
    DESCRIPTION = "Writes a Thing and an int."
    PORTS = (
        InputPort("n", int, default=7, description="the number inside"),
        OutputPort("thing", Thing, description="the new Thing"),
        OutputPort("count", int, default="{count}", description="n again"),
    )

    def update(self) -> Status:
        n = self.get_input("n")
        self.set_output("thing", Thing(n))
        self.set_output("count", n)
        return Status.SUCCESS


class UseThing(Node):
    ID = "UseThing"
    DESCRIPTION = "Reads a Thing and a float."
    PORTS = (
        InputPort("thing", Thing, description="a Thing"),
        InputPort("scale", float, default=1.0, description="a factor"),
        OutputPort("result", float, required=False, description="n * scale"),
    )

    def update(self) -> Status:
        self.seen = self.get_input("thing").n * self.get_input("scale")
        self.set_output("result", self.seen)
        return Status.SUCCESS


TEST_NODES = (Scripted, IsSet, MakeThing, UseThing)


def test_registry() -> NodeRegistry:
    registry = NodeRegistry()
    registry.register_all(TEST_NODES)
    return registry


test_registry.__test__ = False  # type: ignore[attr-defined]  # not a pytest test


def write(tmp_path: Path, body: str, name: str = "tree.xml", main: str | None = "Main") -> Path:
    """Write a tree file: `body` holds <BehaviorTree> elements (or a bare node, wrapped in Main)."""
    if "<BehaviorTree" not in body:
        body = f'<BehaviorTree ID="Main">\n{body}\n</BehaviorTree>'
    attr = f' main_tree_to_execute="{main}"' if main else ""
    path = tmp_path / name
    path.write_text(f'<root BTCPP_format="4"{attr}>\n{body}\n</root>\n')
    return path


def load(tmp_path: Path, body: str, clock: FakeClock | None = None, context: Any = None, **kw: Any):
    """Write and load a tree with the test nodes; returns the RuntimeTree (set up)."""
    tree = load_tree(str(write(tmp_path, body, **kw)), test_registry(), context, clock or FakeClock())
    tree.setup()
    return tree


def node(tree, name: str):
    (found,) = tree.find(name)
    return found
