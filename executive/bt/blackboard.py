"""BehaviorTree.CPP-style scoped blackboards, one set per loaded tree.

Every SubTree instance gets its own `Scope`, as in BT.CPP v4: a key written inside a subtree is
private to that instance unless the `<SubTree>` element remaps it (`inner="{outer}"` makes the
subtree's `inner` the parent's `outer`) or sets `_autoremap="1"` (every key not remapped and not
starting with `_` is the parent's key of the same name). A literal remap (`inner="0.5"`) stores the
string in the subtree's own scope, never autoremapped. `{@key}` always means the root scope.

Key resolution is static — it depends only on the tree file — so the loader resolves every port
binding once, to the scope that owns the entry (`Scope.resolve`).

We keep our own small storage instead of py_trees' class-level global `Blackboard`: each loaded
tree owns its `Blackboard`, so two trees (or two runs) never share state, and `reset()` returns it
to what the tree file alone defines. Every read and write a node makes through its ports is
recorded (`activity()`), for the per-tick log; the run loop clears the record at each tick.
"""

from __future__ import annotations

from typing import Any

_MISSING: Any = object()


class Scope:
    """The blackboard of one tree instance (the main tree, or one SubTree element)."""

    def __init__(self, board: Blackboard, path: str, parent: Scope | None, autoremap: bool):
        self.board = board
        self.path = path
        self.parent = parent
        self.autoremap = autoremap and parent is not None
        self._remaps: dict[str, tuple[str, bool]] = {}  # inner key -> (outer key, outer is the root's)
        self._pinned: set[str] = set()  # keys given a literal by the SubTree element: always local
        self.entries: dict[str, Any] = {}

    def __repr__(self) -> str:
        return f"Scope({self.path!r})"

    # -- structure (set up by the loader) -----------------------------------------------------------
    def remap(self, key: str, outer_key: str, outer_is_root: bool = False) -> None:
        """Make this scope's `key` the parent's `outer_key` (or the root's, for `{@outer_key}`)."""
        if self.parent is None:
            raise ValueError("the root scope has no parent to remap to")
        self._remaps[key] = (outer_key, outer_is_root)

    def pin(self, key: str, value: Any) -> None:
        """Give `key` a value that lives in this scope for good (a SubTree literal); kept on reset."""
        self._pinned.add(key)
        self.entries[key] = value
        self.board._initial.append((self, key, value))

    def resolve(self, key: str, root: bool = False) -> tuple[Scope, str]:
        """The scope that owns the entry this scope calls `key`, and the entry's name there."""
        if root:
            return self.board.root.resolve(key)
        if key in self._remaps:
            outer, outer_root = self._remaps[key]
            assert self.parent is not None
            return self.parent.resolve(outer, outer_root)
        if self.autoremap and key not in self._pinned and not key.startswith("_"):
            assert self.parent is not None
            return self.parent.resolve(key)
        return self, key

    def is_remapped(self, key: str) -> bool:
        return key in self._remaps

    # -- values (resolving keys like a node would) ------------------------------------------------
    def get(self, key: str, default: Any = _MISSING) -> Any:
        """The value of `key` as seen from this scope; KeyError (or `default`) when never written."""
        scope, name = self.resolve(key.lstrip("@"), key.startswith("@"))
        if name in scope.entries:
            return scope.entries[name]
        if default is _MISSING:
            raise KeyError(f"blackboard entry {name!r} of scope {scope.path} was never written")
        return default

    def set(self, key: str, value: Any) -> None:
        """Write `key` as seen from this scope (for the run loop or tests; not recorded)."""
        scope, name = self.resolve(key.lstrip("@"), key.startswith("@"))
        scope.entries[name] = value

    def contains(self, key: str) -> bool:
        scope, name = self.resolve(key.lstrip("@"), key.startswith("@"))
        return name in scope.entries


class Blackboard:
    """Every scope of one loaded tree, plus the record of this tick's reads and writes."""

    def __init__(self) -> None:
        self._initial: list[tuple[Scope, str, Any]] = []
        self._scopes: list[Scope] = []
        self._paths: set[str] = set()
        self.root = self._add(Scope(self, "/", None, autoremap=False))
        self._activity: list[dict[str, Any]] = []

    def _add(self, scope: Scope) -> Scope:
        self._scopes.append(scope)
        self._paths.add(scope.path)
        return scope

    def child_scope(self, parent: Scope, name: str, autoremap: bool, unique_suffix: str = "") -> Scope:
        """A new scope below `parent`; `unique_suffix` is appended when the path is already taken."""
        path = parent.path.rstrip("/") + "/" + name
        if path in self._paths:
            path += unique_suffix or f"::{len(self._scopes)}"
        return self._add(Scope(self, path, parent, autoremap))

    @property
    def scopes(self) -> list[Scope]:
        return list(self._scopes)

    # -- activity -------------------------------------------------------------------------------------
    def record(self, op: str, scope: Scope, key: str, value: Any, uid: int | None = None,
               node: str | None = None, port: str | None = None) -> None:
        """Note one read or write (op "read" / "write") of `key` in `scope` by node `uid` through `port`."""
        self._activity.append({"key": key, "scope": scope.path, "op": op, "value": value,
                               "uid": uid, "node": node, "port": port})

    def activity(self) -> list[dict[str, Any]]:
        """Reads and writes since the last `clear_activity()`, in the order they happened."""
        return list(self._activity)

    def clear_activity(self) -> None:
        self._activity.clear()

    # -- whole-board views -------------------------------------------------------------------------
    def values(self) -> dict[str, dict[str, Any]]:
        """scope path → {key: value} of every entry written so far (scopes without entries omitted)."""
        return {s.path: dict(s.entries) for s in self._scopes if s.entries}

    def reset(self) -> None:
        """Forget every value and the activity; keep only what the tree file sets (SubTree literals)."""
        for scope in self._scopes:
            scope.entries.clear()
        for scope, key, value in self._initial:
            scope.entries[key] = value
        self._activity.clear()
