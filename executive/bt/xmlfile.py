"""Reading BehaviorTree.CPP v4 tree files: XML with line numbers, `<include>`, the tree definitions.

    <root BTCPP_format="4" main_tree_to_execute="Main">
      <include path="common/pick.xml"/>          <!-- relative to this file -->
      <BehaviorTree ID="Main"> …exactly one child element… </BehaviorTree>
      <TreeNodesModel> …the palette Groot2 needs; ignored here, except <SubTree> port models… </TreeNodesModel>
    </root>

`read_library(path)` returns every `<BehaviorTree>` of the file and of the files it includes, the
main tree's ID, and the problems found on the way (malformed XML, a missing include, a missing main
tree…), each with its file and line. Nothing here knows about node classes; loader.py does.
"""

from __future__ import annotations

import os
import xml.parsers.expat
from dataclasses import dataclass, field

from executive.bt.errors import Problem
from executive.bt.ports import NO_DEFAULT, InputPort, Port, is_valid_port_name


@dataclass
class XmlElement:
    """One XML element with the file and line it starts on (attribute order kept)."""

    tag: str
    attrs: dict[str, str]
    file: str
    line: int
    children: list[XmlElement] = field(default_factory=list)


class XmlError(Exception):
    def __init__(self, line: int, message: str):
        super().__init__(message)
        self.line = line
        self.message = message


def parse_xml(path: str, shown_as: str) -> XmlElement:
    """Parse a file into XmlElements (text and comments dropped). Raises XmlError(line, message)."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise XmlError(0, f"cannot read the file: {e.strerror or e}") from None
    return parse_xml_bytes(data, shown_as)


def parse_xml_bytes(data: bytes, shown_as: str) -> XmlElement:
    """Parse XML text; elements are attributed to the file named `shown_as`."""
    parser = xml.parsers.expat.ParserCreate()
    stack: list[XmlElement] = []
    roots: list[XmlElement] = []

    def start(tag: str, attrs: dict[str, str]) -> None:
        el = XmlElement(tag, dict(attrs), shown_as, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(el)
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as e:
        raise XmlError(e.lineno, f"malformed XML: {xml.parsers.expat.ErrorString(e.code)} (column {e.offset + 1})") \
            from None
    return roots[0]


@dataclass
class TreeDefinition:
    """One `<BehaviorTree ID>`: its single root element (None when the definition is broken)."""

    tree_id: str
    root: XmlElement | None
    file: str
    line: int


@dataclass
class TreeLibrary:
    """The trees of a file and of its includes, and which one is the main tree."""

    path: str
    trees: dict[str, TreeDefinition] = field(default_factory=dict)
    main_tree: str | None = None
    subtree_ports: dict[str, list[Port]] = field(default_factory=dict)  # <SubTree> models of TreeNodesModel
    defined_in: dict[str, list[str]] = field(default_factory=dict)  # file (as shown) -> tree IDs defined there
    problems: list[Problem] = field(default_factory=list)

    def problem(self, file: str, line: int, message: str) -> None:
        self.problems.append(Problem(file, line, message))


def read_library(path: str) -> TreeLibrary:
    """Read a tree file and everything it includes; problems are collected, not raised."""
    lib = TreeLibrary(path)
    root = _read_file(lib, path, os.path.abspath(path), stack=[], loaded=set())
    if root is None:
        return lib
    root_trees = lib.defined_in.get(path, [])
    main = root.attrs.get("main_tree_to_execute")
    if main is not None:
        if main in lib.trees:
            lib.main_tree = main
        else:
            lib.problem(path, root.line, f"main_tree_to_execute=\"{main}\" names no BehaviorTree "
                                         f"(defined: {_names(lib.trees)})")
    elif not lib.trees:
        lib.problem(path, root.line, "the file defines no <BehaviorTree>")
    elif len(root_trees) == 1 or len(lib.trees) == 1:
        lib.main_tree = root_trees[0] if len(root_trees) == 1 else next(iter(lib.trees))
    else:
        lib.problem(path, root.line, f"no main tree: the file defines {len(lib.trees)} trees ({_names(lib.trees)}); "
                                     "name one with main_tree_to_execute on <root>")
    return lib


def _names(trees: dict[str, TreeDefinition]) -> str:
    return ", ".join(trees) or "none"


def _read_file(lib: TreeLibrary, shown_as: str, abspath: str, stack: list[str], loaded: set[str]) -> XmlElement | None:
    try:
        root = parse_xml(abspath, shown_as)
    except XmlError as e:
        lib.problem(shown_as, e.line, e.message)
        return None
    loaded.add(abspath)
    if root.tag != "root":
        lib.problem(shown_as, root.line, f"the document element must be <root>, not <{root.tag}>")
        return None
    fmt = root.attrs.get("BTCPP_format")
    if fmt is None:
        lib.problem(shown_as, root.line, '<root> lacks BTCPP_format="4"')
    elif fmt != "4":
        lib.problem(shown_as, root.line, f'BTCPP_format="{fmt}": only BehaviorTree.CPP version 4 files are supported')
    trees_here = [c for c in root.children if c.tag == "BehaviorTree"]
    models = 0
    for child in root.children:
        if child.tag == "include":
            _include(lib, child, shown_as, abspath, stack + [abspath], loaded)
        elif child.tag == "BehaviorTree":
            _define(lib, child, anonymous_ok=len(trees_here) == 1)
        elif child.tag == "TreeNodesModel":
            models += 1
            if models > 1:
                lib.problem(shown_as, child.line, "only one <TreeNodesModel> is allowed per file")
            _subtree_models(lib, child)
        else:
            lib.problem(shown_as, child.line, f"unexpected <{child.tag}> under <root> "
                                              "(expected <BehaviorTree>, <include> or <TreeNodesModel>)")
    return root


def _include(lib: TreeLibrary, el: XmlElement, shown_as: str, abspath: str, stack: list[str], loaded: set[str]) -> None:
    rel = el.attrs.get("path")
    if not rel:
        lib.problem(el.file, el.line, '<include> needs a path attribute (path="other.xml", relative to this file)')
        return
    if "ros_pkg" in el.attrs:
        lib.problem(el.file, el.line, "<include ros_pkg=...> is not supported (there is no ROS here); use a path")
        return
    target = os.path.normpath(os.path.join(os.path.dirname(abspath), rel))
    target_shown = rel if os.path.isabs(rel) else os.path.normpath(os.path.join(os.path.dirname(shown_as), rel))
    if target in stack:
        lib.problem(el.file, el.line, f"include cycle: {target_shown} includes this file again")
        return
    if target in loaded:
        return  # already read through another include: its trees are known
    if not os.path.isfile(target):
        lib.problem(el.file, el.line, f"included file {rel!r} not found (looked for {target_shown})")
        return
    _read_file(lib, target_shown, target, stack, loaded)


def _define(lib: TreeLibrary, el: XmlElement, anonymous_ok: bool) -> None:
    tree_id = el.attrs.get("ID")
    if tree_id is None:
        if not anonymous_ok:
            lib.problem(el.file, el.line, "<BehaviorTree> needs an ID attribute when a file defines several trees")
            return
        tree_id = f"BehaviorTree_{len(lib.trees)}"  # BT.CPP's name for an anonymous tree
    if tree_id in lib.trees:
        first = lib.trees[tree_id]
        lib.problem(el.file, el.line,
                    f"BehaviorTree \"{tree_id}\" is defined twice (first at {first.file}:{first.line})")
        return
    for attr in el.attrs:
        if attr not in ("ID", "_fullpath"):
            lib.problem(el.file, el.line, f"unknown attribute {attr!r} on <BehaviorTree>")
    if len(el.children) != 1:
        lib.problem(el.file, el.line, f"BehaviorTree \"{tree_id}\" must have exactly one child element, "
                                      f"it has {len(el.children)}")
        lib.trees[tree_id] = TreeDefinition(tree_id, None, el.file, el.line)
        lib.defined_in.setdefault(el.file, []).append(tree_id)
        return
    lib.trees[tree_id] = TreeDefinition(tree_id, el.children[0], el.file, el.line)
    lib.defined_in.setdefault(el.file, []).append(tree_id)


def _subtree_models(lib: TreeLibrary, models: XmlElement) -> None:
    """BT.CPP reads `<SubTree ID>` entries of the model: ports a SubTree element must remap (or defaults)."""
    for entry in models.children:
        if entry.tag != "SubTree" or "ID" not in entry.attrs:
            continue
        ports: list[Port] = []
        for p in entry.children:
            if p.tag not in ("input_port", "output_port", "inout_port"):
                continue
            name = p.attrs.get("name", "")
            if not is_valid_port_name(name):
                lib.problem(p.file, p.line, f"invalid port name {name!r} in the model of SubTree {entry.attrs['ID']!r}")
                continue
            default = p.attrs.get("default")
            ports.append(InputPort(name, "any", default=NO_DEFAULT if default is None else default))
        lib.subtree_ports[entry.attrs["ID"]] = ports
