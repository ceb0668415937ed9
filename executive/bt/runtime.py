"""A loaded tree, ready to tick: the py_trees tree, its blackboard, and what each tick did.

    tree = load_tree(path, registry, context, clock)
    while tree.tick() == Status.RUNNING:
        log(tree.count, tree.snapshot(), tree.blackboard_activity())
        clock.advance(dt)

`snapshot()` lists the nodes the last tick visited, in visit order (a pre-order walk), each

    {"uid": 3, "parent_uid": 1, "name": "look", "node_id": "Perceive", "kind": "action",
     "status": "SUCCESS", "message": "<feedback_message>", "time_ns": 81234, "duration_s": 8.1234e-05}

status is SUCCESS / FAILURE / RUNNING, SKIPPED (ticked, skipped), or IDLE (halted during the
tick while it was RUNNING, not ticked); kind is action / condition / control / decorator / subtree;
time_ns is the wall time spent inside the node's tick (children included), summed when a node was
ticked more than once in the tick. `blackboard_activity()` lists that tick's port reads and writes,
in order: {"key", "scope" (the path of the owning scope, "/" = main tree), "op": "read" | "write",
"value" (the Python object itself), "uid", "node" (instance name), "port"}.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import py_trees
from py_trees.common import Status

from executive.bt.blackboard import Blackboard
from executive.bt.node import TickRecord

_MARKS = {"SUCCESS": "SUCCESS", "FAILURE": "FAILURE", "RUNNING": "RUNNING", "SKIPPED": "SKIPPED",
          "IDLE": "  -    ", "INVALID": "  -    "}


class RuntimeTree:
    """One loaded main tree. Built by `load_tree`; tick it with `tick()`."""

    def __init__(self, root: py_trees.behaviour.Behaviour, blackboard: Blackboard, record: TickRecord,
                 nodes: Sequence[py_trees.behaviour.Behaviour], parents: Mapping[int, int | None],
                 main_tree: str, path: str):
        self.root = root
        self.blackboard = blackboard
        self.main_tree = main_tree
        self.path = path
        self._record = record
        self._nodes = list(nodes)  # by uid
        self._parents = dict(parents)
        self._tree = py_trees.trees.BehaviourTree(root)
        self._set_up = False

    # -- running ------------------------------------------------------------------------------------
    @property
    def count(self) -> int:
        """Ticks done so far (since load or the last reset)."""
        return self._tree.count

    def setup(self) -> None:
        """Call every node's `setup()` (children first, as py_trees does); done by the first tick if
        not called before. Errors a node raises (a missing weights file…) propagate."""
        if not self._set_up:
            for node in self.root.iterate():
                node.setup()
            self._set_up = True

    def tick(self) -> Status:
        """Tick the tree once (py_trees' BehaviourTree.tick); returns the root's status (INVALID if
        the whole tree was skipped)."""
        self.setup()
        self._record.clear()
        self.blackboard.clear_activity()
        self._tree.tick()
        return self.root.status

    def halt(self) -> None:
        """Halt every RUNNING node (their terminate(INVALID) runs); snapshot() then lists those halted."""
        self._record.clear()
        if self.root.status == Status.RUNNING:
            self.root.stop(Status.INVALID)

    def reset(self) -> None:
        """Back to the state right after loading: halt, forget node state, statuses, blackboard, count.
        A new run after reset() behaves exactly like a run of a freshly loaded tree."""
        self.halt()
        for node in self._nodes:
            node.reset_state()
            node.status = Status.INVALID
            node.feedback_message = ""
            if isinstance(node, py_trees.composites.Composite):
                node.current_child = None
        self.blackboard.reset()
        self._record.clear()
        self._tree.count = 0

    def shutdown(self) -> None:
        """Call every node's shutdown() (after halting)."""
        self.halt()
        self._tree.shutdown()

    # -- introspection -----------------------------------------------------------------------------
    def snapshot(self) -> list[dict[str, Any]]:
        """The nodes visited (or halted) by the last tick, in visit order; see the module doc."""
        out = []
        for uid, entry in self._record.entries.items():
            node = entry["node"]
            status = entry["status"] or "RUNNING"
            out.append({"uid": uid, "parent_uid": self._parents.get(uid), "name": node.name,
                        "node_id": node.node_id, "kind": node.KIND.lower(), "status": status,
                        "message": node.feedback_message, "time_ns": entry["time_ns"],
                        "duration_s": entry["time_ns"] / 1e9})
        return out

    def blackboard_activity(self) -> list[dict[str, Any]]:
        """The port reads and writes of the last tick, in order; see the module doc."""
        return self.blackboard.activity()

    def blackboard_values(self) -> dict[str, dict[str, Any]]:
        """scope path → {key: value} for every entry written so far."""
        return self.blackboard.values()

    def tip(self) -> py_trees.behaviour.Behaviour | None:
        """py_trees' tip: the deepest node the last tick ended on (the running leaf, while running)."""
        return self.root.tip()

    def node(self, uid: int) -> py_trees.behaviour.Behaviour:
        return self._nodes[uid]

    def find(self, name: str) -> list[py_trees.behaviour.Behaviour]:
        """Nodes whose instance name is `name`, in uid order."""
        return [n for n in self._nodes if n.name == name]

    def nodes(self) -> list[dict[str, Any]]:
        """The tree's structure, once per node in uid order: uid, parent_uid, name, node_id, kind,
        file, line, and tree_id for SubTree nodes (what a log header needs to draw the tree)."""
        out = []
        for node in self._nodes:
            entry = {"uid": node.uid, "parent_uid": self._parents.get(node.uid), "name": node.name,
                     "node_id": node.node_id, "kind": node.KIND.lower(), "file": node.source[0],
                     "line": node.source[1]}
            if hasattr(node, "tree_id"):
                entry["tree_id"] = node.tree_id
            out.append(entry)
        return out

    def statuses(self) -> dict[int, str]:
        """uid → current status of every node (INVALID for nodes idle since they were last halted)."""
        return {node.uid: node.status.value for node in self._nodes}

    def ascii_tree(self, statuses: Mapping[int, str] | None = None) -> str:
        """The whole tree, indented, each node with a status (default: the current statuses)."""
        statuses = self.statuses() if statuses is None else statuses
        lines = []

        def draw(node: py_trees.behaviour.Behaviour, depth: int) -> None:
            status = statuses.get(node.uid, "INVALID")
            label = node.node_id
            if getattr(node, "tree_id", None):
                label += f" {node.tree_id}"
            if node.name not in (node.node_id, getattr(node, "tree_id", None)):
                label += f' "{node.name}"'
            line = f"{'    ' * depth}[{_MARKS.get(status, status)}] {label}"
            if node.feedback_message:
                line += f"  -- {node.feedback_message}"
            lines.append(line)
            for child in node.children:
                draw(child, depth + 1)

        draw(self.root, 0)
        return "\n".join(lines)
