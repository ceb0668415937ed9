"""Ports: literal conversion, {key} bindings, runtime type checks, and building single nodes."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from executive.bt import (
    Blackboard,
    InputPort,
    OutputPort,
    TreeFileError,
    TreeRuntimeError,
    instantiate_node,
)
from executive.bt.ports import KeyRef, convert_literal, parse_key

from .scripted import MakeThing, Thing, UseThing, load


@pytest.mark.parametrize(("type_", "text", "value"), [
    (bool, "true", True), (bool, "0", False), (bool, "FALSE", False),
    (int, "42", 42), (int, "-3", -3), (float, "0.25", 0.25), (float, "1e-3", 0.001), (float, "7", 7.0),
    (str, " spaced ", " spaced "), ("list[float]", "1;2.5;-3", [1.0, 2.5, -3.0]), ("list[int]", "", []),
    ("list[str]", "a;b", ["a", "b"]), ("any", "x", "x"),
])
def test_literals_convert_to_the_port_type(type_, text, value):
    result = convert_literal(InputPort("p", type_), text)
    assert result == value and type(result) is type(value)


@pytest.mark.parametrize(("type_", "text", "message"), [
    (bool, "yes", "expected a bool (true/false/1/0), got 'yes'"),
    (int, "3.5", "expected an integer, got '3.5'"),
    (int, "", "expected an integer, got ''"),
    (float, "nan", "expected a number, got 'nan'"),
    (float, "fast", "expected a number, got 'fast'"),
    ("list[int]", "1;x", "in the ';'-separated list '1;x': expected an integer, got 'x'"),
    ("StackGraph", "abc", "has type StackGraph, which has no literal form"),
])
def test_bad_literals_are_refused_with_a_message(type_, text, message):
    with pytest.raises(ValueError, match="port 'p'") as err:
        convert_literal(InputPort("p", type_), text)
    assert message in str(err.value)


def test_key_bindings():
    assert parse_key("{target}", "p") == KeyRef("target")
    assert parse_key("{@frame}", "p") == KeyRef("frame", root=True)
    assert parse_key("{=}", "graph") == KeyRef("graph")
    assert parse_key("0.5", "p") is None
    with pytest.raises(ValueError, match="malformed blackboard key"):
        parse_key("{two words}", "p")


def test_port_declarations_are_checked():
    with pytest.raises(ValueError, match="invalid port name"):
        InputPort("_hidden")
    with pytest.raises(ValueError, match="invalid port name"):
        InputPort("name")
    with pytest.raises(ValueError, match=r"default \['x'\] does not fit type int"):
        InputPort("n", int, default=["x"])
    with pytest.raises(ValueError, match="a default must be a {key} binding"):
        OutputPort("out", int, default=3)
    port = InputPort("threshold", float, default="0.5")
    assert port.default == 0.5 and not port.required and port.default_text() == "0.5"
    assert InputPort("x", int).required and not InputPort("x", int, required=False).required
    assert OutputPort("out", int, default="{result}").default_text() == "{result}"


def test_default_literal_strings_convert():
    with pytest.raises(ValueError, match="expected an integer"):
        InputPort("n", int, default="x")


def test_set_blackboard_strings_convert_when_a_typed_port_reads_them(tmp_path):
    tree = load(tmp_path, """
      <Sequence>
        <SetBlackboard value="4" output_key="n"/>
        <SetBlackboard value="{n}" output_key="copy"/>
        <MakeThing n="{copy}" thing="{t}"/>
        <UseThing thing="{t}" scale="{n}" result="{r}"/>
      </Sequence>""")
    assert tree.tick() == Status.SUCCESS
    values = tree.blackboard_values()["/"]
    assert values["n"] == "4" and values["copy"] == "4" and values["count"] == 4 and values["r"] == 16.0


def test_runtime_type_errors_name_the_node_and_line(tmp_path):
    tree = load(tmp_path, """
      <Sequence>
        <SetBlackboard value="many" output_key="n"/>
        <MakeThing n="{n}" thing="{t}"/>
      </Sequence>""")
    with pytest.raises(TreeRuntimeError, match=r"tree.xml:6: MakeThing 'MakeThing': input port 'n' reads \{n\}: "
                                               r"expected an integer, got 'many'"):
        tree.tick()


def test_writing_a_value_of_the_wrong_type_is_refused():
    node = instantiate_node(MakeThing, {"thing": "{t}"})
    with pytest.raises(TreeRuntimeError, match=r"output port 'count' \(int\) cannot take str"):
        node.set_output("count", "three")
    with pytest.raises(TreeRuntimeError, match="'n' is an input port; it cannot be written"):
        node.set_output("n", 3)
    with pytest.raises(TreeRuntimeError, match="no port named 'nope'"):
        node.get_input("nope")


def test_instantiate_node_binds_to_a_given_blackboard():
    board = Blackboard()
    board.root.set("thing", Thing(2))
    node = instantiate_node(UseThing, {"thing": "{thing}", "scale": "1.5"}, blackboard=board)
    node.tick_once()
    assert node.status == Status.SUCCESS and node.seen == 3.0
    assert node.has_input("thing") and not node.has_input("result")
    assert [a["op"] for a in board.activity()] == ["read"]  # result is optional and unbound: dropped
    with pytest.raises(TreeFileError, match="UseThing: port 'scale' \\(float\\): expected a number"):
        instantiate_node(UseThing, {"thing": "{thing}", "scale": "big"})
    with pytest.raises(TreeFileError, match="missing required port 'thing'"):
        instantiate_node(UseThing, {})


def test_named_type_values_are_checked_when_read(tmp_path):
    board = Blackboard()
    board.root.set("thing", "not a thing")
    node = instantiate_node(UseThing, {"thing": "{thing}"}, blackboard=board)
    with pytest.raises(TreeRuntimeError, match="expected Thing, found str"):
        node.tick_once()


def test_unset_blackboard_and_root_keys(tmp_path):
    tree = load(tmp_path, """
<BehaviorTree ID="Main">
  <Sequence>
    <SetBlackboard value="5" output_key="n"/>
    <SubTree ID="Inner"/>
    <UnsetBlackboard key="n"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Inner">
  <Sequence>
    <MakeThing n="{@n}" thing="{@made}"/>
    <SetBlackboard value="{@n}" output_key="@copy"/>
  </Sequence>
</BehaviorTree>""")
    assert tree.tick() == Status.SUCCESS
    root = tree.blackboard_values()["/"]
    assert "n" not in root and root["made"].n == 5 and root["copy"] == "5"
    assert tree.blackboard_activity()[-1] == {"key": "n", "scope": "/", "op": "write", "value": None, "uid": 6,
                                              "node": "UnsetBlackboard", "port": "key"}
