"""The ablation and attribution trees are `trees/unstack.xml` node for node but for the one swap each is
named for: otherwise a benchmark beside unstack.xml measures the drift as well (the thirty-first session's
look-again pass went into unstack.xml alone, and the three trees kept the older policy for a session)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from executive.bt.xmlfile import XmlElement, read_library

TREES = Path(__file__).resolve().parents[2] / "trees"
Node = tuple[str, dict[str, str]]


def nodes(path: Path) -> dict[str, list[Node]]:
    """Each behaviour tree of the file (and of what it includes), read as the executive reads it: its elements in
    document order, as (tag, attributes). Comments and the palette (<TreeNodesModel>) are not part of it."""
    library = read_library(str(path))
    assert library.problems == []

    def walk(element: XmlElement) -> Iterator[Node]:
        yield element.tag, element.attrs
        for child in element.children:
            yield from walk(child)

    return {tree_id: list(walk(tree.root)) for tree_id, tree in library.trees.items() if tree.root is not None}


def swapped(path: Path, swap: Callable[[Node], Node]) -> dict[str, list[Node]]:
    return {tree_id: [swap(node) for node in tree] for tree_id, tree in nodes(path).items()}


def exact_graph(node: Node) -> Node:
    tag, attrib = node
    if tag == "DetectStack" and attrib.get("source") == "grrn":
        return tag, {**attrib, "source": "ground_truth"}
    return node


def exact_grasps(node: Node) -> Node:
    tag, attrib = node
    if tag == "DetectGrasps" and attrib.get("source") == "csl_yolo":
        kept = {k: v for k, v in attrib.items() if k != "conf_threshold"}
        return tag, {**kept, "source": "ground_truth", "leaning": "40", "seeds": "true"}
    return node


def topmost_learned(node: Node) -> Node:
    tag, attrib = node
    if tag == "SelectTarget":
        return "SelectTopmost", {k: v for k, v in attrib.items() if k in ("graph", "frame", "target", "tried")}
    return node


SWAPS: dict[str, Callable[[Node], Node]] = {
    "unstack_exact_graph.xml": exact_graph,
    "unstack_exact_grasps.xml": exact_grasps,
    "unstack_topmost_learned.xml": topmost_learned,
}


@pytest.mark.parametrize("name", sorted(SWAPS))
def test_an_ablation_tree_is_the_learned_tree_with_its_one_swap(name):
    assert nodes(TREES / name) == swapped(TREES / "unstack.xml", SWAPS[name])


def test_the_comparison_sees_a_changed_port(tmp_path):
    drifted = tmp_path / "unstack_exact_graph.xml"
    (tmp_path / "pick.xml").write_text((TREES / "pick.xml").read_text())  # its <include>
    text = (TREES / "unstack_exact_graph.xml").read_text()
    drifted.write_text(text.replace('probe_height="0.012"', 'probe_height="0.008"', 1))
    assert nodes(drifted) != swapped(TREES / "unstack.xml", exact_graph)
