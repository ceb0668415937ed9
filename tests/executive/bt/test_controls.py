"""BT.CPP semantics of the control nodes, with scripted children that count ticks and halts."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from executive.bt import TreeRuntimeError

from .scripted import load, node


def ticks(tree, *names):
    return [node(tree, n).ticks for n in names]


# ----------------------------------------------------------------------------------------- sequences


def test_sequence_keeps_its_place_while_a_child_runs(tmp_path):
    tree = load(tmp_path, """
      <Sequence>
        <Scripted name="a" script="S"/>
        <Scripted name="b" script="R,R,S"/>
        <Scripted name="c" script="S"/>
      </Sequence>""")
    assert tree.tick() == Status.RUNNING
    assert tree.tick() == Status.RUNNING
    assert ticks(tree, "a", "b", "c") == [1, 2, 0]  # a is not re-ticked while b runs
    assert tree.tick() == Status.SUCCESS
    assert ticks(tree, "a", "b", "c") == [1, 3, 1]
    assert tree.tick() == Status.SUCCESS  # restarts from a after finishing (b's script ends on S)
    assert ticks(tree, "a", "b", "c") == [2, 4, 2]


def test_reactive_sequence_reticks_earlier_children_and_halts_the_running_one(tmp_path):
    tree = load(tmp_path, """
      <ReactiveSequence>
        <IsSet name="guard" flag="{ok}"/>
        <Scripted name="work" script="R"/>
      </ReactiveSequence>""")
    tree.blackboard.root.set("ok", True)
    assert tree.tick() == Status.RUNNING
    assert tree.tick() == Status.RUNNING
    assert node(tree, "guard").ticks == 2  # the condition is checked every tick
    work = node(tree, "work")
    assert work.ticks == 2 and work.halts == 0 and work.inits == 1
    tree.blackboard.root.set("ok", False)
    assert tree.tick() == Status.FAILURE
    assert work.halts == 1 and work.ticks == 2  # halted, not ticked
    assert [e["status"] for e in tree.snapshot() if e["name"] == "work"] == ["IDLE"]


def test_sequence_does_not_recheck_a_guard_before_its_running_child(tmp_path):
    tree = load(tmp_path, """
      <Sequence>
        <IsSet name="guard" flag="{ok}"/>
        <Scripted name="work" script="R"/>
      </Sequence>""")
    tree.blackboard.root.set("ok", True)
    tree.tick()
    tree.blackboard.root.set("ok", False)
    assert tree.tick() == Status.RUNNING  # unlike ReactiveSequence: the guard is not ticked again
    assert node(tree, "guard").ticks == 1 and node(tree, "work").halts == 0


def test_sequence_restarts_after_failure_but_sequence_with_memory_resumes(tmp_path):
    body = """
      <{tag}>
        <Scripted name="a" script="S"/>
        <Scripted name="b" script="F,S"/>
        <Scripted name="c" script="S"/>
      </{tag}>"""
    plain = load(tmp_path, body.format(tag="Sequence"), name="plain.xml")
    assert plain.tick() == Status.FAILURE
    assert plain.tick() == Status.SUCCESS
    assert ticks(plain, "a", "b", "c") == [2, 2, 1]  # restarted from a
    memory = load(tmp_path, body.format(tag="SequenceWithMemory"), name="memory.xml")
    assert memory.tick() == Status.FAILURE
    assert memory.tick() == Status.SUCCESS
    assert ticks(memory, "a", "b", "c") == [1, 2, 1]  # resumed at b


def test_async_sequence_yields_after_each_instant_child(tmp_path):
    tree = load(tmp_path, """
      <AsyncSequence>
        <Scripted name="a" script="S"/>
        <Scripted name="b" script="S"/>
      </AsyncSequence>""")
    assert tree.tick() == Status.RUNNING
    assert ticks(tree, "a", "b") == [1, 0]
    assert tree.tick() == Status.SUCCESS
    assert ticks(tree, "a", "b") == [1, 1]


def test_skipped_children_are_passed_over(tmp_path):
    tree = load(tmp_path, """
      <Sequence>
        <Scripted name="skip" script="K"/>
        <Scripted name="b" script="S"/>
      </Sequence>""")
    assert tree.tick() == Status.SUCCESS
    statuses = {e["name"]: e["status"] for e in tree.snapshot()}
    assert statuses == {"Sequence": "SUCCESS", "skip": "SKIPPED", "b": "SUCCESS"}
    only_skips = load(tmp_path, '<Fallback><Scripted name="k" script="K"/></Fallback>', name="k.xml")
    assert only_skips.tick() == Status.INVALID  # the whole tree was skipped


# ----------------------------------------------------------------------------------------- fallbacks


def test_fallback_keeps_its_place_reactive_fallback_retries_the_first_child(tmp_path):
    body = """
      <{tag}>
        <Scripted name="first" script="F,F,S"/>
        <Scripted name="second" script="R"/>
      </{tag}>"""
    plain = load(tmp_path, body.format(tag="Fallback"), name="plain.xml")
    assert [plain.tick() for _ in range(3)] == [Status.RUNNING] * 3
    assert ticks(plain, "first", "second") == [1, 3]
    reactive = load(tmp_path, body.format(tag="ReactiveFallback"), name="reactive.xml")
    assert reactive.tick() == Status.RUNNING
    assert reactive.tick() == Status.RUNNING
    assert reactive.tick() == Status.SUCCESS  # first succeeded on its third tick
    assert ticks(reactive, "first", "second") == [3, 2]
    assert node(reactive, "second").halts == 1


def test_fallback_fails_when_all_fail_and_succeeds_on_first_success(tmp_path):
    tree = load(tmp_path, """
      <Fallback>
        <Scripted name="a" script="F"/>
        <Scripted name="b" script="F,S"/>
        <Scripted name="c" script="S"/>
      </Fallback>""")
    assert tree.tick() == Status.SUCCESS  # c
    assert tree.tick() == Status.SUCCESS  # b now
    assert ticks(tree, "a", "b", "c") == [2, 2, 1]


# ----------------------------------------------------------------------------------------- parallel


def test_parallel_default_needs_all_successes_and_does_not_retick_finished_children(tmp_path):
    tree = load(tmp_path, """
      <Parallel>
        <Scripted name="quick" script="S"/>
        <Scripted name="slow" script="R,R,S"/>
      </Parallel>""")
    assert tree.tick() == Status.RUNNING
    assert tree.tick() == Status.RUNNING
    assert tree.tick() == Status.SUCCESS
    assert ticks(tree, "quick", "slow") == [1, 3]


def test_parallel_success_count_one_halts_the_others(tmp_path):
    tree = load(tmp_path, """
      <Parallel success_count="1">
        <Scripted name="slow" script="R"/>
        <Scripted name="quick" script="R,S"/>
      </Parallel>""")
    assert tree.tick() == Status.RUNNING
    assert tree.tick() == Status.SUCCESS
    assert node(tree, "slow").halts == 1


def test_parallel_failure_count(tmp_path):
    tree = load(tmp_path, """
      <Parallel success_count="-1" failure_count="2">
        <Scripted name="a" script="F"/>
        <Scripted name="b" script="R,F"/>
        <Scripted name="c" script="R"/>
      </Parallel>""")
    # one failure is tolerated by failure_count=2, but success_count=-1 (all 3) is already impossible:
    # BT.CPP decides after each child, so b and c are not even ticked
    assert tree.tick() == Status.FAILURE
    assert ticks(tree, "a", "b", "c") == [1, 0, 0]
    tolerant = load(tmp_path, """
      <Parallel success_count="1" failure_count="2">
        <Scripted name="a" script="F"/>
        <Scripted name="b" script="R,F"/>
        <Scripted name="c" script="R"/>
      </Parallel>""", name="tolerant.xml")
    assert tolerant.tick() == Status.RUNNING  # one failure of two allowed
    assert tolerant.tick() == Status.FAILURE  # the second failure
    assert node(tolerant, "c").halts == 1


def test_parallel_threshold_bound_to_the_blackboard_is_checked_at_tick(tmp_path):
    tree = load(tmp_path, """
      <Parallel success_count="{n}">
        <Scripted name="a" script="S"/>
      </Parallel>""")
    tree.blackboard.root.set("n", 3)
    with pytest.raises(TreeRuntimeError, match="success_count=3 needs 3 children but the Parallel has 1"):
        tree.tick()


# ----------------------------------------------------------------------------------------- branches


def test_if_then_else_does_not_recheck_the_condition_while_a_branch_runs(tmp_path):
    tree = load(tmp_path, """
      <IfThenElse>
        <IsSet name="cond" flag="{ok}"/>
        <Scripted name="then" script="R,S"/>
        <Scripted name="else" script="S"/>
      </IfThenElse>""")
    tree.blackboard.root.set("ok", True)
    assert tree.tick() == Status.RUNNING
    tree.blackboard.root.set("ok", False)
    assert tree.tick() == Status.SUCCESS
    assert node(tree, "cond").ticks == 1
    assert tree.tick() == Status.SUCCESS  # condition now false: else branch
    assert ticks(tree, "then", "else") == [2, 1]


def test_if_then_else_with_two_children_fails_on_false(tmp_path):
    tree = load(tmp_path, '<IfThenElse><IsSet flag="false"/><Scripted name="t" script="S"/></IfThenElse>')
    assert tree.tick() == Status.FAILURE
    assert node(tree, "t").ticks == 0


def test_while_do_else_rechecks_and_halts_the_other_branch(tmp_path):
    tree = load(tmp_path, """
      <WhileDoElse>
        <IsSet name="cond" flag="{ok}"/>
        <Scripted name="do" script="R"/>
        <Scripted name="else" script="R"/>
      </WhileDoElse>""")
    tree.blackboard.root.set("ok", True)
    assert tree.tick() == Status.RUNNING
    tree.blackboard.root.set("ok", False)
    assert tree.tick() == Status.RUNNING
    assert node(tree, "do").halts == 1
    assert ticks(tree, "cond", "do", "else") == [2, 1, 1]
