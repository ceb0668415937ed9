"""RuntimeTree: snapshots, blackboard activity, halt, tip, reset (runs independent and deterministic)."""

from __future__ import annotations

from py_trees.common import Status

from .scripted import FakeClock, load, node

TREE = """
<BehaviorTree ID="Main">
  <Sequence name="main">
    <MakeThing name="make" n="2" thing="{t}"/>
    <SubTree ID="Work" name="work" thing="{t}" out="{r}"/>
  </Sequence>
</BehaviorTree>
<BehaviorTree ID="Work">
  <ReactiveSequence>
    <UseThing name="use" thing="{thing}" scale="3" result="{out}"/>
    <Scripted name="move" script="R,R,S"/>
  </ReactiveSequence>
</BehaviorTree>
"""


def test_snapshot_lists_visited_nodes_in_visit_order(tmp_path):
    tree = load(tmp_path, TREE)
    assert tree.tick() == Status.RUNNING
    snap = tree.snapshot()
    assert [(e["uid"], e["parent_uid"], e["name"], e["node_id"], e["kind"], e["status"]) for e in snap] == [
        (0, None, "main", "Sequence", "control", "RUNNING"),
        (1, 0, "make", "MakeThing", "action", "SUCCESS"),
        (2, 0, "work", "SubTree", "subtree", "RUNNING"),
        (3, 2, "ReactiveSequence", "ReactiveSequence", "control", "RUNNING"),
        (4, 3, "use", "UseThing", "action", "SUCCESS"),
        (5, 3, "move", "Scripted", "action", "RUNNING"),
    ]
    assert all(isinstance(e["time_ns"], int) and e["time_ns"] >= 0 for e in snap)
    assert snap[0]["time_ns"] >= snap[1]["time_ns"]  # a control's time includes its children
    assert snap[0]["duration_s"] == snap[0]["time_ns"] / 1e9 and snap[0]["message"] == ""
    assert tree.tip().name == "move"
    tree.tick()
    assert [e["name"] for e in tree.snapshot()] == ["main", "work", "ReactiveSequence", "use", "move"]


def test_blackboard_activity_records_reads_and_writes_of_the_tick(tmp_path):
    tree = load(tmp_path, TREE)
    tree.tick()
    activity = tree.blackboard_activity()
    assert [(a["op"], a["key"], a["scope"], a["node"], a["port"]) for a in activity] == [
        ("write", "t", "/", "make", "thing"),
        ("write", "count", "/", "make", "count"),
        ("read", "t", "/", "use", "thing"),
        ("write", "r", "/", "use", "result"),
    ]
    assert activity[0]["value"].n == 2 and activity[3]["value"] == 6.0 and activity[2]["uid"] == 4
    tree.tick()
    assert [a["op"] for a in tree.blackboard_activity()] == ["read", "write"]  # cleared each tick
    assert tree.blackboard_values()["/"]["r"] == 6.0


def test_halt_stops_running_nodes_and_reports_them_idle(tmp_path):
    tree = load(tmp_path, TREE)
    tree.tick()
    move = node(tree, "move")
    tree.halt()
    assert move.halts == 1 and move.status == Status.INVALID
    assert {e["name"]: e["status"] for e in tree.snapshot()} == {
        "main": "IDLE", "work": "IDLE", "ReactiveSequence": "IDLE", "move": "IDLE"}
    assert tree.tip() is None


def test_reset_makes_runs_independent_and_deterministic(tmp_path):
    def run(tree):
        trace = []
        for _ in range(20):
            status = tree.tick()
            clock.advance(0.05)
            trace.append((status, [(e["uid"], e["status"]) for e in tree.snapshot()],
                          [(a["op"], a["key"]) for a in tree.blackboard_activity()]))
            if status != Status.RUNNING:
                return trace, tree.count, tree.blackboard_values()
        raise AssertionError("the tree did not finish")

    clock = FakeClock()
    tree = load(tmp_path, """
      <Sequence>
        <RunOnce><SetBlackboard value="1" output_key="once"/></RunOnce>
        <Delay delay_msec="100"><MakeThing thing="{t}"/></Delay>
      </Sequence>""", clock=clock)
    first = run(tree)
    assert first[1] == 3  # the Delay of 100 ms spans three ticks 50 ms apart
    tree.reset()
    assert tree.count == 0 and tree.blackboard_values() == {}
    second = run(tree)
    assert first[0] == second[0] and first[1] == second[1]
    assert first[2]["/"]["once"] == second[2]["/"]["once"] == "1"


def test_nodes_statuses_and_ascii_tree(tmp_path):
    tree = load(tmp_path, TREE)
    tree.tick()
    nodes = tree.nodes()
    assert [n["uid"] for n in nodes] == list(range(6))
    assert nodes[2]["tree_id"] == "Work" and nodes[4]["line"] == 11 and nodes[4]["file"].endswith("tree.xml")
    assert tree.statuses()[5] == "RUNNING"
    assert tree.ascii_tree().splitlines() == [
        '[RUNNING] Sequence "main"',
        '    [SUCCESS] MakeThing "make"',
        '    [RUNNING] SubTree Work "work"',
        "        [RUNNING] ReactiveSequence",
        '            [SUCCESS] UseThing "use"',
        '            [RUNNING] Scripted "move"',
    ]
    assert tree.ascii_tree({0: "FAILURE"}).splitlines()[0] == '[FAILURE] Sequence "main"'
