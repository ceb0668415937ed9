"""The tree's tip, outcomes and the drawn tree, from tick snapshots."""

from __future__ import annotations

from executive.runlog.timeline import draw_tree, outcomes, tree_tip


def _n(uid, parent, name, status, kind="action"):
    return {"uid": uid, "parent_uid": parent, "name": name, "node_id": name, "status": status, "message": "",
            "duration_s": 0.0, "kind": kind}


def test_tip_is_the_deepest_running_node_else_the_last_visited_leaf():
    nodes = [_n(1, None, "root", "RUNNING", "control"), _n(2, 1, "Fallback", "RUNNING", "control"),
             _n(3, 2, "Try", "FAILURE"), _n(4, 2, "Move", "RUNNING"), _n(5, 1, "Later", "SUCCESS")]
    assert tree_tip(nodes) == "Move"
    done = [_n(1, None, "root", "FAILURE", "control"), _n(2, 1, "Check", "SUCCESS", "condition"),
            _n(3, 1, "Act", "FAILURE")]
    assert tree_tip(done) == "Act" and tree_tip([]) == ""


def test_outcomes_are_finished_leaves_that_are_news():
    nodes = [_n(1, None, "root", "RUNNING", "control"), _n(2, 1, "Cond", "FAILURE", "condition"),
             _n(3, 1, "Act", "SUCCESS")]
    assert outcomes(nodes, {}) == ["Act: SUCCESS"]  # a condition's first verdict is not news
    assert outcomes(nodes, {2: "SUCCESS", 3: "RUNNING"}) == ["Cond: FAILURE", "Act: SUCCESS"]
    assert outcomes(nodes, {2: "FAILURE", 3: "SUCCESS"}) == []


def test_draw_tree_nests_children_in_visit_order():
    nodes = [_n(1, None, "root", "RUNNING", "control"), _n(2, 1, "A", "SUCCESS"), _n(3, 1, "B", "RUNNING", "control"),
             _n(4, 3, "B1", "RUNNING"), _n(5, 1, "C", "INVALID")]
    assert draw_tree(nodes, "B1").splitlines() == [
        "root [RUNNING] 0.00 ms",
        "|-- A [SUCCESS] 0.00 ms",
        "|-- B [RUNNING] 0.00 ms",
        "|   `-- B1 [RUNNING] 0.00 ms  <- tip",
        "`-- C [INVALID] 0.00 ms",
    ]
