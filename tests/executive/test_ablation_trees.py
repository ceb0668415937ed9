"""The ablation and attribution trees are `trees/unstack.xml` node for node but for the one swap each is
named for: otherwise a benchmark beside unstack.xml measures the drift as well (the thirty-first session's
look-again pass went into unstack.xml alone, and the three trees kept the older policy for a session)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import pytest

TREES = Path(__file__).resolve().parents[2] / "trees"
Node = tuple[str, dict[str, str]]


def nodes(path: Path) -> list[Node]:
    """The behaviour trees' elements in document order, as (tag, attributes). Comments are not elements, and
    the palette (<TreeNodesModel>) is left out: it lists the nodes a file uses, so the swap changes it."""
    root = ET.parse(path).getroot()
    return [(e.tag, dict(e.attrib)) for part in root if part.tag != "TreeNodesModel" for e in part.iter()]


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
    expected = [SWAPS[name](node) for node in nodes(TREES / "unstack.xml")]
    assert nodes(TREES / name) == expected


def test_the_comparison_sees_a_changed_port(tmp_path):
    drifted = tmp_path / "unstack_exact_graph.xml"
    text = (TREES / "unstack_exact_graph.xml").read_text()
    drifted.write_text(text.replace('probe_height="0.012"', 'probe_height="0.008"', 1))
    assert nodes(drifted) != [exact_graph(node) for node in nodes(TREES / "unstack.xml")]
