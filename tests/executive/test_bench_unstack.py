"""`executive bench unstack`: the 2-scene smoke run through the CLI (JSON, records, table, plot, logs)
and its option checks. The long benchmark (100 piles) is run by hand; the README gives its command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from executive.cli import main

ORACLE = "trees/unstack_oracle.xml"


def test_two_scene_smoke_run(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["bench", "unstack", "--scenes", "2", "--trees", ORACLE, "--objects", "2:2", "--json", "--out", str(out)])
    assert rc == 0
    result = json.loads(capsys.readouterr().out)
    a = result["trees"][ORACLE]
    assert a["episodes"] == 2 and a["objects"] == 4
    for key in ("cleared_rate", "insecure_pick_rate", "failed_grasp_rate"):
        assert 0.0 <= a[key] <= 1.0
    assert a["picks"] >= a["removed"] > 0 and a["wall_s_per_object"] > 0
    lo, hi = a["insecure_pick_rate_ci95"]
    assert 0.0 <= lo <= a["insecure_pick_rate"] <= hi <= 1.0
    assert 0 <= a["insecure_picks_on_piles_with_secure_order"] <= a["insecure_picks"]
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert [r["seed"] for r in records] == [3_000_000, 3_000_001]
    assert all(isinstance(r["secure_order_exists"], bool) for r in records)
    # each record names what it ran on, as the run's log does
    assert all(r["environment"]["package.numpy"] == np.__version__ for r in records)
    assert result["environment"] == records[0]["environment"] and "git_revision" in result["environment"]
    assert a["piles_without_secure_order"] == sum(not r["secure_order_exists"] for r in records)
    assert sorted(p.name for p in (out / "logs").iterdir()) == [
        "unstack_oracle-3000000.mcap", "unstack_oracle-3000001.mcap"]
    picks = [p for r in records for p in r["pick_records"]]
    assert picks and all(p["widened"] is False and isinstance(p["target_label"], str) for p in picks)
    assert all(p["turned"] is False for p in picks)
    assert all(0.0 < p["opening_m"] <= 0.085 for p in picks)
    assert all(bool(p["crossed_during"]) == p["insecure"] for p in picks)  # every insecure pick has its phase
    assert sum(a["insecure_by_phase"].values()) == a["insecure_picks"]
    assert sum(n for _, n in a["insecure_by_grasp"].values()) == len(picks)
    assert a["insecure_by_grasp"]["widened"] == [0, 0]  # the oracle tree never widens
    assert a["insecure_by_grasp"]["turned"] == [0, 0]  # nor turns
    assert all(isinstance(p["picked_label"], str) and isinstance(p["resting_on_picked"], list) for p in picks)
    assert sum(n for _, n in a["insecure_by_target"].values()) == len(picks)
    assert a["insecure_by_target"]["covered"] == [0, 0]  # the oracle picks only what nothing rests on
    assert all(isinstance(p.get("held", False), bool) for p in picks)  # absent where no lift was checked
    assert any(p.get("held") for p in picks)
    assert sum(f for f, _ in a["failed_by_grasp"].values()) == a["failed_grasps"]
    assert all(p["turned_deg"] is None for p in picks)
    # Every object is in the tray or somewhere named; a pile called done yet not cleared is counted.
    for r in records:
        assert set(r["left"]) == {"pile", "hand", "table", "floor"}
        assert r["removed"] + sum(r["left"].values()) == r["objects"]
    assert a["objects_left"] == {k: sum(r["left"][k] for r in records) for k in ("pile", "hand", "table", "floor")}
    assert a["piles_done_not_cleared"] == sum(r["status"] == "SUCCESS" and not r["cleared"] for r in records)
    assert "unstack_oracle.xml" in (out / "results.md").read_text()
    assert "done, not cleared" in (out / "results.md").read_text()
    assert (out / "unstack.png").stat().st_size > 0


def test_no_logs_writes_the_records_without_the_episodes_logs(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["bench", "unstack", "--scenes", "1", "--trees", ORACLE, "--objects", "2:2", "--out", str(out), "--no-logs"]
    assert main(argv) == 0
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert [r["seed"] for r in records] == [3_000_000] and records[0]["log"] == ""
    assert records[0]["removed"] > 0 and not (out / "logs").exists()
    assert (out / "results.md").exists()


def test_the_records_name_the_environment_read_before_the_episodes_ran(tmp_path, monkeypatch):
    # A commit made while a long benchmark runs must not be the revision its records name (forty-fifth session).
    import executive.bench.unstack as bench_unstack
    import executive.runlog.writer as writer

    events = []
    real_episode, real_environment = bench_unstack._episode, writer.collect_environment_metadata
    monkeypatch.setattr(bench_unstack, "_episode", lambda job: events.append("episode") or real_episode(job))
    monkeypatch.setattr(writer, "collect_environment_metadata",
                        lambda: events.append("environment") or real_environment())
    argv = ["bench", "unstack", "--scenes", "1", "--trees", ORACLE, "--objects", "1:1", "--out", str(tmp_path / "o"),
            "--no-logs"]
    assert main(argv) == 0
    assert events == ["environment", "episode"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scenes", "0"], "--scenes"),
        (["--objects", "3:12"], "--objects"),
        (["--objects", "5:3"], "--objects"),
        (["--trees", "trees/no_such_tree.xml"], "no_such_tree.xml"),
        (["--seeds", "3000000,x"], "--seeds: item 2: expected a whole-number seed, got 'x'"),
        (["--seeds", "5,-1"], "--seeds: item 2: a seed must be at least 0, got -1"),
        (["--seeds", "5,6,5"], "--seeds: item 3: seed 5 is given twice"),
    ],
)
def test_bad_options_exit_2_naming_the_option(argv, message, capsys):
    base = {"--scenes": "1", "--trees": ORACLE}
    for flag, value in zip(argv[::2], argv[1::2], strict=True):
        base[flag] = value
    rc = main(["bench", "unstack", *[x for kv in base.items() for x in kv]])
    assert rc == 2
    assert message in capsys.readouterr().err


def test_seeds_come_from_a_list_or_a_file_whose_bad_line_is_named(tmp_path):
    from executive.commands.options import parse_seeds
    from executive.errors import UsageError

    assert parse_seeds("3300005, 3300016", "--seeds") == [3300005, 3300016]
    listed = tmp_path / "piles.txt"
    listed.write_text("# the piles a change can reach\n3300005\n\n3300016  # a comment\n")
    assert parse_seeds(str(listed), "--seeds") == [3300005, 3300016]
    listed.write_text("3300005\n33OO016\n")
    with pytest.raises(UsageError, match=r"piles.txt:2: expected a whole-number seed, got '33OO016'"):
        parse_seeds(str(listed), "--seeds")
    listed.write_text("# nothing\n")
    with pytest.raises(UsageError, match="no seeds"):
        parse_seeds(str(listed), "--seeds")


def test_the_table_counts_piles_without_a_secure_order_in_words():
    from executive.bench.unstack_report import markdown_table

    def row(n):
        a = {"episodes": 3, "cleared_rate": 1.0, "removed": 3, "objects": 3, "insecure_picks": 0, "picks": 3,
             "insecure_pick_rate": 0.0, "insecure_picks_on_piles_with_secure_order": 0,
             "piles_without_secure_order": n, "failed_grasps": 0, "failed_grasp_rate": 0.0, "retries": 0,
             "ticks": 10, "sim_s_per_object": 1.0, "wall_s_per_object": 1.0}
        return markdown_table({"trees": {"trees/unstack_oracle.xml": a}})

    assert "| 0/3 (0.0%) |" in row(1)  # a run recorded before the interval was kept shows none
    assert "(1 pile has none)" in row(1)
    assert "(0 piles have none)" in row(0) and "(2 piles have none)" in row(2)


def test_insecure_picks_are_counted_by_the_kind_of_grasp():
    from executive.bench.unstack import insecure_by_grasp
    from executive.bench.unstack_report import markdown_table

    picks = [
        {"insecure": True, "widened": False, "turned": True, "shallow": True},  # turned wins over the rest
        {"insecure": False, "widened": False, "turned": True, "lean_deg": 31.0},  # but leaning over turned
        {"insecure": True, "widened": False, "turned": True, "shifted_m": 0.02},  # and a moved centre over turned
        {"insecure": True, "widened": True, "shallow": False},
        {"insecure": False, "widened": True, "shallow": True},  # widened wins over shallow
        {"insecure": True, "widened": False, "shallow": True},
        {"insecure": False, "widened": False, "shallow": False},
        {"insecure": True, "disturbed": {}},  # a pick whose grasp was not recorded counts nowhere
    ]
    counts = insecure_by_grasp(picks)
    assert counts == {"leaning": [0, 1], "shifted": [1, 1], "turned": [1, 1], "widened": [1, 2], "shallow": [1, 1],
                      "as_detected": [0, 1]}
    a = {"episodes": 1, "cleared_rate": 1.0, "removed": 4, "objects": 4, "insecure_picks": 4, "picks": 6,
         "insecure_pick_rate": 0.67, "insecure_picks_on_piles_with_secure_order": 4,
         "piles_without_secure_order": 0, "failed_grasps": 0, "failed_grasp_rate": 0.0, "retries": 0,
         "ticks": 10, "sim_s_per_object": 1.0, "wall_s_per_object": 1.0, "insecure_by_grasp": counts}
    row = "| `unstack.xml` | 0/1 (0.0%) | 1/1 (100.0%) | 1/1 (100.0%) | 1/2 (50.0%) | 1/1 (100.0%) | 0/1 (0.0%) |"
    assert row in markdown_table({"trees": {"trees/unstack.xml": a}})


def test_insecure_picks_are_counted_by_whether_something_rested_on_the_picked_object():
    from executive.bench.unstack import insecure_by_target

    picks = [
        {"insecure": True, "picked_label": "book", "resting_on_picked": [3]},
        {"insecure": False, "picked_label": "cup", "resting_on_picked": [2, 4]},
        {"insecure": True, "picked_label": "mug", "resting_on_picked": []},
        {"insecure": False, "picked_label": "mug", "resting_on_picked": []},
        {"insecure": False, "picked_label": "can", "resting_on_picked": []},
        {"insecure": True, "picked_label": None, "resting_on_picked": []},  # the fingers pinched nothing
        {"insecure": True, "disturbed": {}},  # recorded before the field existed
    ]
    counts = insecure_by_target(picks)
    assert counts == {"covered": [1, 2], "free": [1, 3]}
    from executive.bench.unstack_report import markdown_table

    a = {"episodes": 1, "cleared_rate": 1.0, "removed": 4, "objects": 4, "insecure_picks": 4, "picks": 7,
         "insecure_pick_rate": 4 / 7, "insecure_picks_on_piles_with_secure_order": 4,
         "piles_without_secure_order": 0, "failed_grasps": 0, "failed_grasp_rate": 0.0, "retries": 0,
         "ticks": 10, "sim_s_per_object": 1.0, "wall_s_per_object": 1.0, "insecure_by_target": counts}
    assert "| `unstack.xml` | 1/2 (50.0%) | 1/3 (33.3%) |" in markdown_table({"trees": {"trees/unstack.xml": a}})


def test_failed_grasps_are_counted_by_kind_over_the_picks_that_were_checked():
    from executive.bench.unstack import failed_by_grasp

    picks = [
        {"insecure": False, "widened": False, "turned": True, "held": False},
        {"insecure": False, "widened": False, "turned": True, "held": True},
        {"insecure": True, "widened": True, "held": True},
        {"insecure": False, "widened": False, "held": False},
        {"insecure": False, "widened": False},  # the run ended before its lift was checked
    ]
    assert failed_by_grasp(picks) == {
        "leaning": [0, 0],
        "shifted": [0, 0],
        "turned": [1, 2],
        "widened": [0, 1],
        "shallow": [0, 0],
        "as_detected": [1, 1],
    }


def test_objects_left_and_piles_done_not_cleared_add_up_over_episodes():
    from executive.bench.unstack import aggregate
    from executive.bench.unstack_report import markdown_table

    def episode(status, cleared, left):
        return {"cleared": cleared, "removed": 3 - sum(left.values()), "objects": 3, "insecure_picks": 0,
                "failed_grasps": 0, "wall_s": 1.0, "sim_s": 1.0, "picks": 3, "retries": 0, "ticks": 5,
                "status": status, "secure_order_exists": True, "pick_records": [], "left": left}

    records = [
        episode("SUCCESS", True, {"pile": 0, "hand": 0, "table": 0, "floor": 0}),
        episode("SUCCESS", False, {"pile": 0, "hand": 1, "table": 0, "floor": 0}),  # it hangs on the open hand
        episode("FAILURE", False, {"pile": 1, "hand": 0, "table": 1, "floor": 0}),
    ]
    records.append({k: v for k, v in records[0].items() if k != "left"})  # recorded before "left" was kept
    a = aggregate(records)
    assert a["objects_left"] == {"pile": 1, "hand": 1, "table": 1, "floor": 0}
    assert a["piles_done_not_cleared"] == 1
    assert a["insecure_pick_rate_ci95"] == (0.0, 0.0)  # nothing insecure on any resampled set of piles
    assert "0/12 (0.0%; 95 % 0.0%–0.0%)" in markdown_table({"trees": {"trees/unstack.xml": a}})
    assert "| `unstack.xml` | 1 | 1 | 1 | 0 | 1 |" in markdown_table({"trees": {"trees/unstack.xml": a}})


def test_test_lifts_are_counted_with_what_they_set_back():
    from executive.bench.unstack import set_back
    from executive.bench.unstack_report import markdown_table

    picks = [
        {"insecure": False, "resting_on_picked": []},  # a tree without test lifts
        {"insecure": False, "resting_on_picked": [], "set_back": False},
        {"insecure": False, "resting_on_picked": [3], "set_back": True},  # caught a covered pick
        {"insecure": True, "resting_on_picked": [], "set_back": True},  # set back, but something fell anyway
    ]
    counts = set_back(picks)
    assert counts == {"tested": 3, "set_back": 2, "covered": 1, "insecure": 1}
    table = markdown_table({"trees": {"trees/unstack.xml": _aggregate_with(counts)}})
    assert "| `unstack.xml` | 3 | 2 | 1 | 1 |" in table
    assert "Test lifts" not in markdown_table({"trees": {"trees/unstack.xml": _aggregate_with(set_back(picks[:1]))}})


def test_insecure_picks_are_counted_by_the_phase_of_their_first_crossing():
    from executive.bench.unstack import insecure_by_phase
    from executive.bench.unstack_report import markdown_table

    picks = [
        {"insecure": True, "crossed_during": {"3": "Grip", "1": "Lift"}},  # the grip moved 3 first
        {"insecure": True, "crossed_during": {"2": "Lift"}},
        {"insecure": True, "crossed_during": {"4": "Lift"}},
        {"insecure": False, "crossed_during": {}},
        {"insecure": True},  # recorded before the phase was kept
    ]
    counts = insecure_by_phase(picks)
    assert counts == {"Lift": 2, "Grip": 1} and list(counts) == ["Lift", "Grip"]
    table = markdown_table({"trees": {"trees/unstack.xml": {**_aggregate_with({}), "insecure_by_phase": counts}}})
    assert "| tree | Lift | Grip |" in table and "| `unstack.xml` | 2 | 1 |" in table
    assert "first went past the rule" not in markdown_table({"trees": {"trees/unstack.xml": _aggregate_with({})}})


def _aggregate_with(set_back_counts: dict) -> dict:
    from executive.bench.unstack import aggregate

    record = {"cleared": True, "removed": 1, "objects": 1, "insecure_picks": 0, "failed_grasps": 0, "wall_s": 1.0,
              "sim_s": 1.0, "picks": 1, "retries": 0, "ticks": 5, "status": "SUCCESS", "secure_order_exists": True,
              "pick_records": []}
    return {**aggregate([record]), "set_back": set_back_counts}
