"""SubTree scopes as in BT.CPP v4: remapping, _autoremap, literals, {@root} keys, includes."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from executive.bt import TreeRuntimeError, load_tree

from .scripted import FakeClock, load, test_registry, write

TREES = """
<BehaviorTree ID="Main">
  <Sequence>
    <MakeThing name="make" n="3" thing="{outer_thing}" count="{outer_count}"/>
    <SubTree ID="Use" name="remapped" thing="{outer_thing}" scale="2.5" result="{outer_result}"/>
    <SubTree ID="Use" name="private"/>
    <SubTree ID="UseAuto" name="auto" _autoremap="true"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Use">
  <Sequence>
    <MakeThing name="inner_make" n="5" thing="{local}"/>
    <UseThing name="user" thing="{thing}" scale="{scale}" result="{result}"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="UseAuto">
  <Sequence>
    <UseThing name="auto_user" thing="{outer_thing}" result="{auto_result}"/>
    <UseThing name="root_user" thing="{@outer_thing}" result="{_private_result}"/>
  </Sequence>
</BehaviorTree>
"""


def test_remapped_private_and_autoremapped_subtrees(tmp_path):
    tree = load(tmp_path, TREES.replace('<SubTree ID="Use" name="private"/>', ""))
    assert tree.tick() == Status.SUCCESS
    values = tree.blackboard_values()
    root = values["/"]
    assert root["outer_count"] == 3
    assert root["outer_result"] == 7.5  # the subtree's result port is the parent's outer_result
    assert root["auto_result"] == 3.0  # autoremap: written straight into the parent
    assert "_private_result" not in root  # keys starting with '_' stay private under autoremap
    assert values["/auto"]["_private_result"] == 3.0
    inner = values["/remapped"]
    assert inner["scale"] == "2.5"  # a literal remap is stored as the string, converted when read
    assert "local" in inner and "local" not in root  # not remapped: private to the instance
    assert {n.name: n.seen for n in tree.find("user")} == {"user": 7.5}


def test_unremapped_ports_of_a_subtree_are_private_and_unset(tmp_path):
    tree = load(tmp_path, """
<BehaviorTree ID="Main">
  <Sequence>
    <MakeThing n="1" thing="{thing}"/>
    <SubTree ID="Use"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Use">
  <UseThing name="user" thing="{thing}"/>
</BehaviorTree>""")
    with pytest.raises(TreeRuntimeError, match=r"tree.xml:10: UseThing 'user': input port 'thing' reads \{thing\} "
                                               r"\(entry 'thing' of scope /Use::2\), which nothing has written"):
        tree.tick()


def test_two_instances_of_one_tree_have_their_own_scopes(tmp_path):
    tree = load(tmp_path, """
<BehaviorTree ID="Main">
  <Sequence>
    <SubTree ID="Make" n="1" out="{a}"/>
    <SubTree ID="Make" n="2" out="{b}"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Make">
  <MakeThing n="{n}" thing="{thing}" count="{out}"/>
</BehaviorTree>""")
    assert tree.tick() == Status.SUCCESS
    values = tree.blackboard_values()
    assert values["/"] == {"a": 1, "b": 2}
    scopes = sorted(k for k in values if k != "/")
    assert scopes == ["/Make::1", "/Make::3"]  # BT.CPP's ID::uid path for unnamed instances
    assert {values[s]["thing"].n for s in scopes} == {1, 2}


def test_nested_subtrees_remap_through_each_level(tmp_path):
    tree = load(tmp_path, """
<BehaviorTree ID="Main">
  <Sequence>
    <MakeThing n="4" thing="{top}"/>
    <SubTree ID="Middle" name="mid" m="{top}" r="{final}"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Middle">
  <SubTree ID="Leaf" name="leaf" x="{m}" y="{r}"/>
</BehaviorTree>
<BehaviorTree ID="Leaf">
  <UseThing thing="{x}" result="{y}"/>
</BehaviorTree>""")
    assert tree.tick() == Status.SUCCESS
    assert tree.blackboard_values()["/"]["final"] == 4.0
    activity = tree.blackboard_activity()
    reads = [a for a in activity if a["op"] == "read"]
    assert [(a["key"], a["scope"]) for a in reads] == [("top", "/")]  # resolved to the owning scope
    assert any(a["key"] == "final" and a["scope"] == "/" and a["op"] == "write" for a in activity)


def test_include_is_relative_to_the_including_file(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "deep").mkdir()
    write(tmp_path / "lib", '<include path="deep/leaf.xml"/>\n<BehaviorTree ID="Use">'
                            '<SubTree ID="Leaf" _autoremap="1"/></BehaviorTree>', name="use.xml", main=None)
    write(tmp_path / "lib" / "deep", '<BehaviorTree ID="Leaf"><UseThing thing="{thing}" result="{r}"/>'
                                     '</BehaviorTree>', name="leaf.xml", main=None)
    main = write(tmp_path, '<include path="lib/use.xml"/>\n<BehaviorTree ID="Main"><Sequence>'
                           '<MakeThing n="2" thing="{thing}"/><SubTree ID="Use" _autoremap="1"/></Sequence>'
                           '</BehaviorTree>')
    tree = load_tree(str(main), test_registry(), None, FakeClock())
    assert tree.tick() == Status.SUCCESS
    assert tree.blackboard_values()["/"]["r"] == 2.0
    files = {n["file"].replace(str(tmp_path), "") for n in tree.nodes()}
    assert files == {"/tree.xml", "/lib/use.xml", "/lib/deep/leaf.xml"}


def test_main_tree_is_the_only_tree_of_the_file_when_not_named(tmp_path):
    (tmp_path / "other.xml").write_text('<root BTCPP_format="4"><BehaviorTree ID="Other"><AlwaysFailure/>'
                                        '</BehaviorTree></root>')
    path = write(tmp_path, '<include path="other.xml"/><BehaviorTree ID="Mine"><AlwaysSuccess/></BehaviorTree>',
                 main=None)
    tree = load_tree(str(path), test_registry(), None, FakeClock())
    assert tree.main_tree == "Mine" and tree.tick() == Status.SUCCESS


def test_subtree_model_defaults_fill_unremapped_ports(tmp_path):
    tree = load(tmp_path, """
<BehaviorTree ID="Main">
  <Sequence>
    <MakeThing n="6" thing="{thing}"/>
    <SubTree ID="Use" thing="{thing}"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Use">
  <UseThing thing="{thing}" scale="{scale}" result="{result}"/>
</BehaviorTree>
<TreeNodesModel>
  <SubTree ID="Use">
    <input_port name="scale" default="0.5"/>
    <output_port name="result" default="{half}"/>
  </SubTree>
</TreeNodesModel>""")
    assert tree.tick() == Status.SUCCESS
    assert tree.blackboard_values()["/"]["half"] == 3.0
