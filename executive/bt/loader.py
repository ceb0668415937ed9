"""Tree files → py_trees trees: check every element against the registry, expand SubTrees into their
own blackboard scopes, and build the nodes.

    tree = load_tree("trees/unstack.xml", default_registry(), context, clock)   # RuntimeTree
    problems = check_file("trees/unstack.xml", default_registry())              # list[Problem]

Elements use BT.CPP v4's compact form (`<Perceive name="look" frame="{frame}"/>`: the element name
is the node ID, `name=` the instance name, every other attribute a port) or the explicit form
(`<Action ID="Perceive" .../>`). `<SubTree ID="Pick" target="{target}" _autoremap="1"/>` places the
BehaviorTree "Pick" with its own scope (see blackboard.py).

Checks (each a Problem with file and line): unknown node IDs, wrong numbers of children, unknown
ports and attributes, missing required ports, literals that do not convert to the port's type,
outputs not bound to `{key}`, a SubTree naming no tree or a port its tree never uses, SubTree
cycles, one blackboard entry used with two incompatible types, and node-specific checks
(`check_ports`, e.g. Parallel thresholds against its number of children).
"""

from __future__ import annotations

import difflib
import itertools
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import py_trees

from executive.bt.blackboard import Blackboard, Scope
from executive.bt.controls import ControlNode
from executive.bt.decorators import DecoratorNode, SubTree
from executive.bt.errors import Problem, TreeFileError
from executive.bt.node import Binding, BoundKey, Literal, NodeConfig, TickRecord, TreeNodeMixin
from executive.bt.ports import KeyRef, Port, convert_literal, is_valid_port_name, looks_like_key, parse_bool, parse_key
from executive.bt.registry import NodeRegistry
from executive.bt.runtime import RuntimeTree
from executive.bt.xmlfile import TreeLibrary, XmlElement, read_library

_EXPLICIT_TAGS = {"Action", "Condition", "Control", "Decorator"}
_SCRIPTED_ATTRIBUTES = ("_failureIf", "_successIf", "_skipIf", "_while", "_onSuccess", "_onFailure", "_onHalted",
                        "_post")
_UNSUPPORTED_NODES = {
    "Script": "Script (BT.CPP's expression language) is not supported by this executive; use SetBlackboard",
    "ScriptCondition": "ScriptCondition (BT.CPP's expression language) is not supported; write a Condition node",
    "Precondition": "Precondition (BT.CPP's expression language) is not supported; use IfThenElse",
}


@dataclass
class ElementSpec:
    """A checked element: what to build, with its port values (converted literals or KeyRefs)."""

    element: XmlElement
    node_id: str  # registry ID, or the BehaviorTree ID of a SubTree
    name: str
    cls: type[TreeNodeMixin] | None = None
    is_subtree: bool = False
    values: dict[str, Literal | KeyRef] = field(default_factory=dict)
    autoremap: bool = False
    remaps: dict[str, str] = field(default_factory=dict)  # SubTree attribute -> raw value
    children: list[ElementSpec] = field(default_factory=list)

    def walk(self) -> Iterator[ElementSpec]:
        yield self
        for child in self.children:
            yield from child.walk()


# --------------------------------------------------------------------------------------------- checking


class _Checker:
    """Static checks of every tree of a library; fills `specs` (tree ID → root ElementSpec)."""

    def __init__(self, lib: TreeLibrary, registry: NodeRegistry):
        self.lib = lib
        self.registry = registry
        self.problems: list[Problem] = []
        self.specs: dict[str, ElementSpec | None] = {}
        self._keys_memo: dict[str, set[str]] = {}

    def problem(self, el: XmlElement, message: str) -> None:
        self.problems.append(Problem(el.file, el.line, message))

    def run(self) -> None:
        for tree_id, tree in self.lib.trees.items():
            if tree_id in self.registry:
                self.problems.append(Problem(tree.file, tree.line, f"BehaviorTree ID \"{tree_id}\" is also the ID of "
                                                                   "a registered node; rename the tree"))
            self.specs[tree_id] = self.element(tree.root) if tree.root is not None else None
        for spec in self.specs.values():
            for s in spec.walk() if spec else ():
                if s.is_subtree and s.node_id in self.lib.trees:
                    self.check_subtree_ports(s)
        self.check_cycles()

    # -- one element -------------------------------------------------------------------------------------
    def element(self, el: XmlElement, check_children: bool = True) -> ElementSpec:
        if el.tag == "SubTree":
            return self.subtree(el)
        explicit = el.tag if el.tag in _EXPLICIT_TAGS else None
        if explicit:
            node_id = el.attrs.get("ID", "")
            if not node_id:
                self.problem(el, f"<{el.tag}> needs an ID attribute naming the node")
        else:
            node_id = el.tag
            if "ID" in el.attrs:
                self.problem(el, f"attribute ID is not allowed on <{el.tag}> (in the compact form the element name "
                                 "is the node ID)")
        cls = self.registry.get(node_id) if node_id else None
        spec = ElementSpec(el, node_id, el.attrs.get("name", node_id), cls)
        if cls is None:
            if node_id:
                self.problem(el, self.unknown_node_message(node_id))
            spec.children = [self.element(c) for c in el.children]
            return spec
        if explicit and explicit != cls.KIND:
            self.problem(el, f"{node_id} is {_a(cls.KIND)}, not {_a(explicit)}")
        n = len(el.children)
        if check_children:
            self.check_children(el, cls, n)
        for attr, raw in el.attrs.items():
            if attr == "name" or attr == "ID":
                continue
            if attr.startswith("_"):
                self.reserved_attribute(el, attr)
                continue
            port = cls.port(attr)
            if port is None:
                names = [p.name for p in cls.PORTS]
                self.problem(el, f"{node_id} has no port '{attr}'{_did_you_mean(attr, names)} "
                                 f"(its ports: {', '.join(names) or 'none'})")
                continue
            value = self.port_value(el, cls, port, raw)
            if value is not None:
                spec.values[attr] = value
        for port in cls.PORTS:
            if port.name in el.attrs:
                continue
            if port.default_key is not None:
                spec.values[port.name] = port.default_key
            elif port.has_default:
                spec.values[port.name] = Literal(port.default)
            elif port.required:
                self.problem(el, f"{node_id} is missing required port '{port.name}' ({port.type_name})")
        plain = {k: (v.value if isinstance(v, Literal) else v) for k, v in spec.values.items()}
        for message in cls.check_ports(plain, n):
            self.problem(el, f"{node_id}: {message}")
        spec.children = [self.element(c) for c in el.children]
        return spec

    def unknown_node_message(self, node_id: str) -> str:
        if node_id in _UNSUPPORTED_NODES:
            return _UNSUPPORTED_NODES[node_id]
        if node_id in self.lib.trees:
            return f"unknown node ID '{node_id}': it is a BehaviorTree, place it with <SubTree ID=\"{node_id}\"/>"
        return f"unknown node ID '{node_id}'{_did_you_mean(node_id, self.registry.ids())}"

    def check_children(self, el: XmlElement, cls: type[TreeNodeMixin], n: int) -> None:
        lo, hi = cls.MIN_CHILDREN, cls.MAX_CHILDREN
        if hi == 0 and n:
            self.problem(el, f"{cls.ID} is {_a(cls.KIND)} and cannot have child elements (it has {n})")
        elif n < lo or (hi is not None and n > hi):
            want = f"exactly {lo}" if lo == hi else (f"{lo} to {hi}" if hi is not None else f"at least {lo}")
            want = want.replace(" to ", " or ") if hi is not None and hi == lo + 1 else want
            self.problem(el, f"{cls.ID} needs {want} child element{'s' if (hi or lo) != 1 else ''}, it has {n}")

    def port_value(self, el: XmlElement, cls: type[TreeNodeMixin], port: Port, raw: str) -> Literal | KeyRef | None:
        if looks_like_key(raw):
            try:
                return parse_key(raw, port.name)
            except ValueError as e:
                self.problem(el, f"{cls.ID} port '{port.name}': {e}")
                return None
        if port.writes:
            self.problem(el, f"{cls.ID} port '{port.name}' is an {port.direction} port: bind it to a blackboard entry "
                             f"like {{{port.name}}}, not the literal {raw!r}")
            return None
        if port.name in cls.KEY_NAME_PORTS:
            return Literal(raw)
        try:
            return Literal(convert_literal(port, raw))
        except ValueError as e:
            self.problem(el, f"{cls.ID}: {e}")
            return None

    def reserved_attribute(self, el: XmlElement, attr: str) -> None:
        if attr in _SCRIPTED_ATTRIBUTES:
            self.problem(el, f"'{attr}': BT.CPP scripted pre/post-conditions are not supported (no Script language)")
        elif attr == "_autoremap":
            self.problem(el, "_autoremap only applies to <SubTree>")
        else:
            self.problem(el, f"unknown attribute '{attr}' (names starting with '_' are reserved)")

    # -- SubTree elements ----------------------------------------------------------------------------------
    def subtree(self, el: XmlElement) -> ElementSpec:
        tree_id = el.attrs.get("ID", "")
        spec = ElementSpec(el, tree_id, el.attrs.get("name", tree_id), None, is_subtree=True)
        if not tree_id:
            self.problem(el, "<SubTree> needs an ID attribute naming a BehaviorTree")
        elif tree_id not in self.lib.trees:
            self.problem(el, f"SubTree ID \"{tree_id}\" names no BehaviorTree"
                             f"{_did_you_mean(tree_id, list(self.lib.trees))} (defined: {', '.join(self.lib.trees)})")
        if el.children:
            self.problem(el, f"<SubTree ID=\"{tree_id}\"> cannot have child elements (its content is the "
                             f"BehaviorTree \"{tree_id}\")")
        for attr, raw in el.attrs.items():
            if attr in ("ID", "name"):
                continue
            if attr == "_autoremap":
                try:
                    spec.autoremap = parse_bool(raw)
                except ValueError as e:
                    self.problem(el, f"_autoremap: {e}")
                continue
            if attr.startswith("_"):
                self.reserved_attribute(el, attr)
                continue
            if not is_valid_port_name(attr):
                self.problem(el, f"invalid port name '{attr}' on <SubTree>")
                continue
            value = "{" + attr + "}" if raw == "{=}" else raw
            if looks_like_key(value):
                try:
                    parse_key(value, attr)
                except ValueError as e:
                    self.problem(el, f"SubTree \"{tree_id}\" port '{attr}': {e}")
                    continue
            spec.remaps[attr] = value
        return spec

    def keys_used(self, tree_id: str, visiting: frozenset[str] = frozenset()) -> set[str]:
        """Blackboard keys a tree refers to (its ports, its SubTrees' remaps and autoremapped keys)."""
        if tree_id in self._keys_memo:
            return self._keys_memo[tree_id]
        spec = self.specs.get(tree_id)
        if spec is None or tree_id in visiting:
            return set()
        keys: set[str] = set()
        for s in spec.walk():
            if s.is_subtree:
                for raw in s.remaps.values():
                    ref = parse_key(raw, "_") if looks_like_key(raw) else None
                    if ref is not None and not ref.root:
                        keys.add(ref.key)
                if s.autoremap:
                    inner = self.keys_used(s.node_id, visiting | {tree_id}) - set(s.remaps)
                    keys |= {k for k in inner if not k.startswith("_")}
            elif s.cls is not None:
                for name, value in s.values.items():
                    if isinstance(value, KeyRef) and not value.root:
                        keys.add(value.key)
                    elif name in s.cls.KEY_NAME_PORTS and isinstance(value, Literal) and isinstance(value.value, str):
                        if not value.value.startswith("@"):
                            keys.add(value.value)
        self._keys_memo[tree_id] = keys
        return keys

    def check_subtree_ports(self, s: ElementSpec) -> None:
        model = {p.name: p for p in self.lib.subtree_ports.get(s.node_id, [])}
        used = self.keys_used(s.node_id) | set(model)
        for inner in s.remaps:
            if inner not in used:
                self.problem(s.element, f"SubTree \"{s.node_id}\" has no port '{inner}'{_did_you_mean(inner, used)}: "
                                        f"its tree uses {', '.join(sorted(used)) or 'no blackboard entries'}")
        if not s.autoremap:
            for name, port in model.items():
                if name not in s.remaps and not port.has_default and port.default_key is None:
                    self.problem(s.element, f"SubTree \"{s.node_id}\" must remap port '{name}' (its TreeNodesModel "
                                            "declares it without a default)")

    def check_cycles(self) -> None:
        calls: dict[str, list[ElementSpec]] = {
            tid: [s for s in spec.walk() if s.is_subtree and s.node_id in self.lib.trees] if spec else []
            for tid, spec in self.specs.items()
        }
        reported: set[frozenset[str]] = set()

        def visit(tid: str, path: list[str]) -> None:
            for s in calls.get(tid, []):
                if s.node_id in path:
                    loop = path[path.index(s.node_id):] + [s.node_id]
                    if frozenset(loop) not in reported:
                        reported.add(frozenset(loop))
                        self.problem(s.element, "SubTree cycle: " + " -> ".join(loop))
                elif len(path) < len(calls) + 1:
                    visit(s.node_id, path + [s.node_id])

        for tid in calls:
            visit(tid, [tid])


# --------------------------------------------------------------------------------------------- expanding


@dataclass
class Instance:
    """One node of the expanded tree: its spec, where it lives, its resolved bindings."""

    uid: int
    spec: ElementSpec
    scope: Scope
    parent_uid: int | None
    bindings: dict[str, Binding] = field(default_factory=dict)
    inner_scope: Scope | None = None  # SubTree instances: the scope of the placed tree
    children: list[Instance] = field(default_factory=list)


class _Expander:
    """Instantiate the main tree: scopes per SubTree instance, bindings resolved, uids in pre-order."""

    def __init__(self, checker: _Checker, board: Blackboard):
        self.checker = checker
        self.board = board
        self.problems: list[Problem] = []
        self._uids = itertools.count()
        self._types: dict[tuple[int, str], tuple[Port, ElementSpec]] = {}

    def tree(self, tree_id: str, scope: Scope, stack: Sequence[str], parent_uid: int | None) -> Instance:
        spec = self.checker.specs[tree_id]
        assert spec is not None
        return self.node(spec, scope, [*stack, tree_id], parent_uid)

    def node(self, spec: ElementSpec, scope: Scope, stack: Sequence[str], parent_uid: int | None) -> Instance:
        uid = next(self._uids)
        inst = Instance(uid, spec, scope, parent_uid)
        if spec.is_subtree:
            inner = self.board.child_scope(scope, spec.element.attrs.get("name") or f"{spec.node_id}::{uid}",
                                           spec.autoremap, unique_suffix=f"::{uid}")
            self.wire_subtree(spec, inner)
            inst.inner_scope = inner
            if spec.node_id not in stack:  # a cycle was reported by the checker
                inst.children = [self.tree(spec.node_id, inner, stack, uid)]
            return inst
        assert spec.cls is not None
        for port in spec.cls.PORTS:
            value = spec.values.get(port.name)
            if isinstance(value, KeyRef):
                owner, key = scope.resolve(value.key, value.root)
                inst.bindings[port.name] = BoundKey(owner, key, str(value))
                self.note_type(owner, key, port, spec)
            else:
                inst.bindings[port.name] = value
        inst.children = [self.node(c, scope, stack, uid) for c in spec.children]
        return inst

    def wire_subtree(self, spec: ElementSpec, inner: Scope) -> None:
        remaps = dict(spec.remaps)
        if not spec.autoremap:  # BT.CPP: model defaults fill ports the element does not remap
            for port in self.checker.lib.subtree_ports.get(spec.node_id, []):
                if port.name not in remaps and port.default_text() is not None:
                    remaps[port.name] = port.default_text() or ""
        for name, raw in remaps.items():
            ref = parse_key(raw, name)
            if ref is not None:
                inner.remap(name, ref.key, ref.root)
            else:
                inner.pin(name, raw)

    def note_type(self, owner: Scope, key: str, port: Port, spec: ElementSpec) -> None:
        """BT.CPP refuses a tree whose entry is used with two types; strings convert to any scalar type."""
        slot = (id(owner), key)
        previous = self._types.get(slot)
        if previous is None or _compatible(previous[0], port) == "upgrade":
            self._types[slot] = (port, spec)
            return
        if _compatible(previous[0], port):
            return
        other_port, other = previous
        self.problems.append(Problem(
            spec.element.file, spec.element.line,
            f"{spec.node_id} port '{port.name}' uses entry '{key}' of scope {owner.path} as {port.type_name}, but "
            f"{other.node_id} port '{other_port.name}' ({other.element.file}:{other.element.line}) uses it as "
            f"{other_port.type_name}"))


def _compatible(first: Port, second: Port) -> bool | str:
    a, b = first.ptype, second.ptype
    if a.name == b.name or b.name == "any":
        return True
    if a.name == "any":
        return "upgrade"
    if a.name == "str" and b.scalar:
        return "upgrade"
    if b.name == "str" and a.scalar:
        return True
    return False


# --------------------------------------------------------------------------------------------- building


def _build(inst: Instance, context: Any, clock: Any, record: TickRecord,
           nodes: dict[int, py_trees.behaviour.Behaviour]) -> py_trees.behaviour.Behaviour:
    children = [_build(c, context, clock, record, nodes) for c in inst.children]
    spec = inst.spec
    config = NodeConfig(name=spec.name, node_id="SubTree" if spec.is_subtree else spec.node_id, uid=inst.uid,
                        bindings=inst.bindings, context=context, clock=clock,
                        source=(spec.element.file, spec.element.line), scope=inst.scope, record=record)
    node: py_trees.behaviour.Behaviour
    if spec.is_subtree:
        node = SubTree(config, children[0], spec.node_id)
        node.inner_scope = inst.inner_scope
    elif issubclass(spec.cls, ControlNode):  # type: ignore[arg-type]
        node = spec.cls(config, children)  # type: ignore[call-arg,misc]
    elif issubclass(spec.cls, DecoratorNode):  # type: ignore[arg-type]
        node = spec.cls(config, children[0])  # type: ignore[call-arg,misc]
    else:
        node = spec.cls(config)  # type: ignore[call-arg,misc]
    nodes[inst.uid] = node
    return node


def _analyse(path: str, registry: NodeRegistry) -> tuple[_Checker, Instance | None, Blackboard, list[Problem]]:
    lib = read_library(path)
    checker = _Checker(lib, registry)
    checker.run()
    problems = lib.problems + checker.problems
    board = Blackboard()
    root = None
    if not problems and lib.main_tree is not None:
        expander = _Expander(checker, board)
        root = expander.tree(lib.main_tree, board.root, [], None)
        problems = expander.problems
    return checker, root, board, sorted(set(problems), key=lambda p: (p.file != path, p.file, p.line, p.message))


def check_file(path: str, registry: NodeRegistry) -> list[Problem]:
    """Every problem of a tree file and its includes, in file order (empty when it loads)."""
    return _analyse(path, registry)[3]


def load_tree(path: str, registry: NodeRegistry, context: Any, clock: Any) -> RuntimeTree:
    """Load and build the main tree of a BehaviorTree.CPP v4 file; raises TreeFileError listing every problem.

    `context` is handed to every node as `self.context`; `clock` (anything with `now() -> float`
    seconds) drives Timeout, Delay and Sleep and is `self.clock` for every node."""
    checker, root, board, problems = _analyse(path, registry)
    if problems or root is None:
        raise TreeFileError(problems or [Problem(path, 0, "no main tree to load")])
    record = TickRecord()
    nodes: dict[int, py_trees.behaviour.Behaviour] = {}
    top = _build(root, context, clock, record, nodes)
    parents: dict[int, int | None] = {}

    def collect(inst: Instance) -> None:
        parents[inst.uid] = inst.parent_uid
        for c in inst.children:
            collect(c)

    collect(root)
    ordered = [nodes[uid] for uid in sorted(nodes)]
    return RuntimeTree(top, board, record, ordered, parents, checker.lib.main_tree or "", path)


def instantiate_node(cls: type[TreeNodeMixin], attributes: Mapping[str, str] | None = None, *,
                     context: Any = None, clock: Any = None, blackboard: Blackboard | None = None,
                     name: str | None = None, children: Sequence[py_trees.behaviour.Behaviour] = (),
                     uid: int = 0) -> Any:
    """Build one node outside a tree file, for unit tests: `attributes` as they would be written in
    XML (`{"graph": "{graph}", "threshold": "0.5"}`), keys bound in `blackboard.root`.

        bb = Blackboard(); bb.root.set("graph", graph)
        node = instantiate_node(SelectTarget, {"graph": "{graph}", "target": "{target}"}, blackboard=bb)
        node.tick_once(); assert bb.root.get("target") == 2

    Raises TreeFileError for attributes the tree-file loader would reject."""
    attrs = dict(attributes or {})
    if name is not None:
        attrs["name"] = name
    registry = NodeRegistry(builtins=False)
    registry.register(cls)
    lib = TreeLibrary("<python>")
    checker = _Checker(lib, registry)
    spec = checker.element(XmlElement(cls.ID, attrs, "<python>", 0), check_children=False)
    if checker.problems:
        raise TreeFileError(checker.problems)
    board = blackboard or Blackboard()
    bindings: dict[str, Binding] = {}
    for port in cls.PORTS:
        value = spec.values.get(port.name)
        if isinstance(value, KeyRef):
            owner, key = board.root.resolve(value.key, value.root)
            bindings[port.name] = BoundKey(owner, key, str(value))
        else:
            bindings[port.name] = value
    config = NodeConfig(name=spec.name, node_id=cls.ID, uid=uid, bindings=bindings, context=context, clock=clock,
                        source=("<python>", 0), scope=board.root, record=TickRecord())
    if issubclass(cls, ControlNode):
        return cls(config, list(children))
    if issubclass(cls, DecoratorNode):
        return cls(config, children[0])
    return cls(config)  # type: ignore[call-arg]


def _a(kind: str) -> str:
    return ("an " if kind[0] in "AEIOU" else "a ") + kind


def _did_you_mean(word: str, options: Sequence[str] | set[str]) -> str:
    close = difflib.get_close_matches(word, sorted(options), n=1, cutoff=0.75)
    return f" (did you mean '{close[0]}'?)" if close else ""
