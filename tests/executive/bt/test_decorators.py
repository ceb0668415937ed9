"""BT.CPP semantics of the decorators and time-based leaves (time from a fake clock, never wall time)."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from .scripted import FakeClock, load, node


@pytest.mark.parametrize(("tag", "script", "expected"), [
    ("Inverter", "S", Status.FAILURE), ("Inverter", "F", Status.SUCCESS), ("Inverter", "R", Status.RUNNING),
    ("ForceSuccess", "F", Status.SUCCESS), ("ForceSuccess", "R", Status.RUNNING),
    ("ForceFailure", "S", Status.FAILURE), ("ForceFailure", "R", Status.RUNNING),
])
def test_status_decorators(tmp_path, tag, script, expected):
    tree = load(tmp_path, f'<{tag}><Scripted name="c" script="{script}"/></{tag}>')
    assert tree.tick() == expected


def test_retry_retries_within_the_tick_up_to_num_attempts(tmp_path):
    tree = load(tmp_path, """
      <RetryUntilSuccessful num_attempts="3">
        <Scripted name="c" script="F,F,S"/>
      </RetryUntilSuccessful>""")
    assert tree.tick() == Status.SUCCESS
    assert node(tree, "c").ticks == 3
    short = load(tmp_path, """
      <RetryUntilSuccessful num_attempts="2">
        <Scripted name="c" script="F,F,S"/>
      </RetryUntilSuccessful>""", name="short.xml")
    assert short.tick() == Status.FAILURE
    assert node(short, "c").ticks == 2


def test_retry_waits_for_a_running_attempt(tmp_path):
    tree = load(tmp_path, """
      <RetryUntilSuccessful num_attempts="2">
        <Scripted name="c" script="R,F,R,S"/>
      </RetryUntilSuccessful>""")
    assert [tree.tick() for _ in range(3)] == [Status.RUNNING, Status.RUNNING, Status.SUCCESS]
    assert node(tree, "c").ticks == 4


def test_retry_forever_yields_after_each_instant_failure(tmp_path):
    tree = load(tmp_path, '<RetryUntilSuccessful num_attempts="-1"><Scripted name="c" script="F"/>'
                          '</RetryUntilSuccessful>')
    assert [tree.tick() for _ in range(5)] == [Status.RUNNING] * 5
    assert node(tree, "c").ticks == 5


def test_repeat_counts_cycles_and_stops_on_failure(tmp_path):
    tree = load(tmp_path, '<Repeat num_cycles="3"><Scripted name="c" script="S"/></Repeat>')
    assert tree.tick() == Status.SUCCESS
    assert node(tree, "c").ticks == 3
    failing = load(tmp_path, '<Repeat num_cycles="5"><Scripted name="c" script="S,F"/></Repeat>', name="f.xml")
    assert failing.tick() == Status.FAILURE
    assert node(failing, "c").ticks == 2
    zero = load(tmp_path, '<Repeat num_cycles="0"><Scripted name="c" script="S"/></Repeat>', name="z.xml")
    assert zero.tick() == Status.SUCCESS and node(zero, "c").ticks == 0


def test_repeat_forever_and_keep_running_until_failure(tmp_path):
    forever = load(tmp_path, '<Repeat num_cycles="-1"><Scripted name="c" script="S,S,S,F"/></Repeat>')
    assert [forever.tick() for _ in range(4)] == [Status.RUNNING] * 3 + [Status.FAILURE]
    keep = load(tmp_path, '<KeepRunningUntilFailure><Scripted name="c" script="S,R,S,F"/></KeepRunningUntilFailure>',
                name="keep.xml")
    assert [keep.tick() for _ in range(4)] == [Status.RUNNING] * 3 + [Status.FAILURE]
    assert node(keep, "c").inits == 3  # restarted after each success, not while running


def test_timeout_halts_a_child_that_runs_too_long(tmp_path):
    clock = FakeClock()
    tree = load(tmp_path, '<Timeout msec="100"><Scripted name="c" script="R"/></Timeout>', clock=clock)
    results = []
    for _ in range(3):
        results.append(tree.tick())
        clock.advance(0.05)
    assert results == [Status.RUNNING, Status.RUNNING, Status.FAILURE]  # 0, 50 ms, then 100 ms: timed out
    child = node(tree, "c")
    assert child.ticks == 2 and child.halts == 1
    assert "timed out" in node(tree, "Timeout").feedback_message
    # the next tick starts a new time window
    assert tree.tick() == Status.RUNNING and child.ticks == 3


def test_timeout_passes_a_result_in_time(tmp_path):
    clock = FakeClock()
    tree = load(tmp_path, '<Timeout msec="100"><Scripted name="c" script="R,S"/></Timeout>', clock=clock)
    assert tree.tick() == Status.RUNNING
    clock.advance(0.099)
    assert tree.tick() == Status.SUCCESS


def test_delay_waits_clock_time_before_ticking_the_child(tmp_path):
    clock = FakeClock(10.0)
    tree = load(tmp_path, '<Delay delay_msec="200"><Scripted name="c" script="S"/></Delay>', clock=clock)
    for _ in range(2):
        assert tree.tick() == Status.RUNNING
        clock.advance(0.1)
    assert node(tree, "c").ticks == 0
    assert tree.tick() == Status.SUCCESS  # 0.2 s of clock time passed
    assert node(tree, "c").ticks == 1
    assert tree.tick() == Status.RUNNING  # a new delay


def test_sleep_uses_the_clock(tmp_path):
    clock = FakeClock()
    tree = load(tmp_path, '<Sleep msec="300"/>', clock=clock)
    statuses = []
    for _ in range(4):
        statuses.append(tree.tick())
        clock.advance(0.1)
    assert statuses == [Status.RUNNING, Status.RUNNING, Status.RUNNING, Status.SUCCESS]


def test_run_once_skips_or_repeats_its_result(tmp_path):
    tree = load(tmp_path, """
      <Sequence>
        <RunOnce name="skip"><Scripted name="once" script="S"/></RunOnce>
        <RunOnce name="repeat" then_skip="false"><Scripted name="twice" script="F"/></RunOnce>
      </Sequence>""")
    assert tree.tick() == Status.FAILURE
    assert tree.tick() == Status.FAILURE  # the second RunOnce repeats its FAILURE without ticking
    assert node(tree, "once").ticks == 1 and node(tree, "twice").ticks == 1
    statuses = {e["name"]: e["status"] for e in tree.snapshot()}
    assert statuses["skip"] == "SKIPPED" and statuses["repeat"] == "FAILURE" and "once" not in statuses
    tree.reset()
    tree.tick()
    assert node(tree, "once").ticks == 2  # reset forgets the latch
