"""The `<TreeNodesModel>`: the palette Groot2 needs to open files that use our own nodes.

One entry per node of ours (builtins are known to Groot2 already), in BT.CPP's format:

    <TreeNodesModel>
      <Action ID="SelectTarget">
        <input_port name="graph" type="StackGraph">the reasoned scene</input_port>
        <input_port name="threshold" type="float" default="0.5">adjacency probability cut</input_port>
        <output_port name="target" type="int">index of the chosen object</output_port>
        <description>Chooses an object nothing rests on (GrRN §3.1).</description>
      </Action>
    </TreeNodesModel>

`refresh_model(path, registry)` inserts or replaces that block in a tree file, leaving the rest of
the text (comments, layout) as it was and keeping `<SubTree>` port models already in the block.
"""

from __future__ import annotations

import re
from xml.sax.saxutils import escape, quoteattr

from executive.bt.registry import NodeRegistry
from executive.bt.xmlfile import XmlError, parse_xml_bytes

_PORT_TAGS = {"input": "input_port", "output": "output_port", "inout": "inout_port"}
_BLOCK_RE = re.compile(r"(?P<indent>[ \t]*)<TreeNodesModel\b[^>]*?(?:/>|>.*?</TreeNodesModel\s*>)", re.DOTALL)
_SUBTREE_RE = re.compile(r"<SubTree\b[^>]*?(?:/>|>.*?</SubTree\s*>)", re.DOTALL)
_ROOT_END_RE = re.compile(r"(?P<indent>[ \t]*)</root\s*>")


def _entry_lines(cls: type, indent: str) -> list[str]:
    lines = [f"{indent}<{cls.KIND} ID={quoteattr(cls.ID)}>"]
    for port in cls.PORTS:
        tag = _PORT_TAGS[port.direction]
        attrs = f"name={quoteattr(port.name)} type={quoteattr(port.type_name)}"
        default = port.default_text()
        if default is not None:
            attrs += f" default={quoteattr(default)}"
        if port.description:
            lines.append(f"{indent}  <{tag} {attrs}>{escape(port.description)}</{tag}>")
        else:
            lines.append(f"{indent}  <{tag} {attrs}/>")
    if cls.DESCRIPTION:
        lines.append(f"{indent}  <description>{escape(cls.DESCRIPTION)}</description>")
    lines.append(f"{indent}</{cls.KIND}>")
    return lines


def tree_nodes_model_xml(registry: NodeRegistry, indent: str = "", extra: list[str] | None = None) -> str:
    """The `<TreeNodesModel>` block for every non-builtin node of `registry`, sorted by ID.
    `extra`: raw entries (e.g. existing `<SubTree>` models) appended inside the block."""
    lines = [f"{indent}<TreeNodesModel>"]
    for cls in registry.custom():
        lines += _entry_lines(cls, indent + "  ")
    for raw in extra or []:
        lines.append(f"{indent}  {raw.strip()}")
    lines.append(f"{indent}</TreeNodesModel>")
    return "\n".join(lines)


def palette_xml(registry: NodeRegistry) -> str:
    """A complete BT.CPP v4 document holding only the model (what `executive trees models` prints;
    Groot2 can import it as a palette, like Nav2's *_nodes.xml)."""
    return '<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4">\n' + \
        tree_nodes_model_xml(registry, indent="  ") + "\n</root>\n"


def _normalised(block: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r">\s+<", "><", block)).strip()


def _existing_block(text: str) -> re.Match[str] | None:
    return _BLOCK_RE.search(text)


def refreshed_text(text: str, registry: NodeRegistry) -> str:
    """`text` (a tree file) with its TreeNodesModel replaced by, or extended with, the current one."""
    match = _existing_block(text)
    if match is not None:
        subtrees = _SUBTREE_RE.findall(match.group(0))
        block = tree_nodes_model_xml(registry, indent=match.group("indent"), extra=subtrees)
        return text[: match.start()] + block + text[match.end():]
    end = _ROOT_END_RE.search(text)
    if end is None:
        raise ValueError("the file has no </root> to put the TreeNodesModel before")
    indent = end.group("indent") + "  "
    block = tree_nodes_model_xml(registry, indent=indent)
    prefix = text[: end.start()]
    if not prefix.endswith("\n"):
        prefix += "\n"
    return prefix + block + "\n" + text[end.start():]


def refresh_model(path: str, registry: NodeRegistry) -> bool:
    """Insert or refresh the TreeNodesModel of the tree file at `path`; True when the file changed.
    Raises ValueError when the result would not be well-formed XML (the file is left alone)."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    new = refreshed_text(text, registry)
    if new == text:
        return False
    _check_well_formed(path, new)
    with open(path, "w", encoding="utf-8") as f:
        f.write(new)
    return True


def model_is_current(path: str, registry: NodeRegistry) -> bool:
    """True when the file's TreeNodesModel lists exactly the registry's nodes as they are now."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    match = _existing_block(text)
    if match is None:
        return not registry.custom()
    expected = tree_nodes_model_xml(registry, extra=_SUBTREE_RE.findall(match.group(0)))
    return _normalised(match.group(0)) == _normalised(expected)


def _check_well_formed(path: str, text: str) -> None:
    try:
        parse_xml_bytes(text.encode("utf-8"), path)
    except XmlError as e:
        raise ValueError(f"{path}: refreshing the model would break the file: {e.message}") from None
