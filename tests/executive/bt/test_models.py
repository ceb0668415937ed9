"""The TreeNodesModel export: parses as XML, lists our nodes with ports, types, defaults, descriptions."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from executive.bt import NodeRegistry, palette_xml, refresh_model, tree_nodes_model_xml
from executive.bt.models import model_is_current

from .scripted import test_registry, write


def test_model_lists_every_custom_node_with_its_ports():
    model = ET.fromstring(tree_nodes_model_xml(test_registry()))
    assert model.tag == "TreeNodesModel"
    entries = {e.get("ID"): e for e in model}
    assert set(entries) == {"IsSet", "MakeThing", "Scripted", "UseThing"}  # builtins are left out
    assert entries["IsSet"].tag == "Condition" and entries["MakeThing"].tag == "Action"
    make = entries["MakeThing"]
    ports = [(p.tag, p.get("name"), p.get("type"), p.get("default"), p.text) for p in make if p.tag != "description"]
    assert ports == [
        ("input_port", "n", "int", "7", "the number inside"),
        ("output_port", "thing", "Thing", None, "the new Thing"),
        ("output_port", "count", "int", "{count}", "n again"),
    ]
    assert make.find("description").text == "Writes a Thing and an int."
    use = entries["UseThing"]
    assert [p.get("default") for p in use.findall("input_port")] == [None, "1.0"]


def test_palette_is_a_complete_btcpp4_document():
    root = ET.fromstring(palette_xml(test_registry()))
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    assert [c.tag for c in root] == ["TreeNodesModel"]
    assert len(ET.fromstring(palette_xml(NodeRegistry()))[0]) == 0  # builtins only: empty model


def test_refresh_inserts_then_replaces_the_block_and_keeps_subtree_models(tmp_path):
    path = write(tmp_path, '<BehaviorTree ID="Main">\n  <!-- keep me -->\n  <AlwaysSuccess/>\n</BehaviorTree>')
    registry = test_registry()
    assert not model_is_current(str(path), registry)
    assert refresh_model(str(path), registry)
    text = path.read_text()
    assert "<!-- keep me -->" in text and text.count("<TreeNodesModel>") == 1
    assert model_is_current(str(path), registry)
    assert not refresh_model(str(path), registry)  # idempotent
    # an old block (stale entries + a SubTree model) is replaced, the SubTree model kept
    stale = text.replace("<TreeNodesModel>", '<TreeNodesModel>\n    <Action ID="Gone"/>\n'
                                             '    <SubTree ID="Main"><input_port name="x"/></SubTree>')
    path.write_text(stale)
    assert not model_is_current(str(path), registry)
    assert refresh_model(str(path), registry)
    root = ET.parse(path).getroot()
    ids = [e.get("ID") for e in root.find("TreeNodesModel")]
    assert "Gone" not in ids and "Main" in ids and "UseThing" in ids
    assert model_is_current(str(path), registry)
