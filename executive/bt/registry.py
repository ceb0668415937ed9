"""The node registry: which node IDs a tree file may use, and the classes that implement them.

`default_registry()` is what the CLI and the run loop use: BT.CPP's builtins plus our own nodes,
taken from `executive.nodes.NODES` (a sequence of node classes) when that package exists.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable

from executive.bt.controls import CONTROLS, ControlNode
from executive.bt.decorators import DECORATORS, DecoratorNode
from executive.bt.leaves import LEAVES
from executive.bt.node import Node, TreeNodeMixin

NODES_MODULE = "executive.nodes"

# BT.CPP names that mean something here other than a registrable node.
_RESERVED_IDS = {"root", "BehaviorTree", "include", "TreeNodesModel", "SubTree", "Action", "Condition",
                 "Control", "Decorator"}
_BASE_FOR_KIND = {"Action": Node, "Condition": Node, "Control": ControlNode, "Decorator": DecoratorNode}


class NodeRegistry:
    """Node ID → class, remembering which entries are builtins (not exported to the TreeNodesModel)."""

    def __init__(self, builtins: bool = True):
        self._classes: dict[str, type[TreeNodeMixin]] = {}
        self._builtin: set[str] = set()
        if builtins:
            for cls in (*CONTROLS, *DECORATORS, *LEAVES):
                self.register(cls, builtin=True)

    def register(self, cls: type[TreeNodeMixin], builtin: bool = False) -> type[TreeNodeMixin]:
        """Add a node class (usable as a class decorator). Raises TypeError/ValueError for a class that
        does not declare itself properly or an ID already taken."""
        node_id = getattr(cls, "ID", "")
        if not isinstance(cls, type) or not issubclass(cls, TreeNodeMixin):
            raise TypeError(f"{cls!r} is not a node class (subclass executive.bt.Node)")
        if not isinstance(node_id, str) or not node_id.isidentifier():
            raise ValueError(f"{cls.__name__}.ID must be an identifier, not {node_id!r}")
        if node_id in _RESERVED_IDS:
            raise ValueError(f"{cls.__name__}.ID {node_id!r} is reserved by the tree-file format")
        base = _BASE_FOR_KIND.get(cls.KIND)
        if base is None:
            raise ValueError(f"{cls.__name__}.KIND must be one of {sorted(_BASE_FOR_KIND)}, not {cls.KIND!r}")
        if not issubclass(cls, base):
            raise TypeError(f"{cls.__name__} has KIND {cls.KIND!r} and must subclass {base.__name__}")
        names = [p.name for p in cls.PORTS]
        if len(set(names)) != len(names):
            raise ValueError(f"{cls.__name__}.PORTS names a port twice: {names}")
        if node_id in self._classes and self._classes[node_id] is not cls:
            raise ValueError(f"node ID {node_id!r} is already registered by {self._classes[node_id].__name__}")
        self._classes[node_id] = cls
        if builtin:
            self._builtin.add(node_id)
        return cls

    def register_all(self, classes: Iterable[type[TreeNodeMixin]]) -> None:
        for cls in classes:
            self.register(cls)

    def get(self, node_id: str) -> type[TreeNodeMixin] | None:
        return self._classes.get(node_id)

    def __contains__(self, node_id: object) -> bool:
        return node_id in self._classes

    def ids(self) -> list[str]:
        return sorted(self._classes)

    def is_builtin(self, node_id: str) -> bool:
        return node_id in self._builtin

    def custom(self) -> list[type[TreeNodeMixin]]:
        """Our own (non-builtin) node classes, sorted by ID."""
        return [self._classes[i] for i in sorted(self._classes) if i not in self._builtin]


def default_registry() -> NodeRegistry:
    """Builtins plus `executive.nodes.NODES` when `executive.nodes` exists.

    Only the absence of `executive.nodes` itself is tolerated; an error inside it propagates."""
    registry = NodeRegistry()
    try:
        module = importlib.import_module(NODES_MODULE)
    except ModuleNotFoundError as e:
        if e.name != NODES_MODULE:
            raise
        return registry
    nodes = getattr(module, "NODES", None)
    if nodes is None:
        raise ImportError(f"{NODES_MODULE} must define NODES, the sequence of its node classes")
    registry.register_all(nodes)
    return registry
