"""End to end on the twin: the oracle tree clears seeded piles by friction grasps, safely; the log
replays; the run's own tree re-decides every logged decision identically; bad input exits 2."""

import argparse
import json
from pathlib import Path

import pytest

from executive.commands import run as run_cmd
from executive.errors import UsageError
from executive.runlog.counterfactual import compare
from executive.runlog.reader import read_log
from executive.twin_run import run_twin_episode

TREES = Path(__file__).resolve().parents[2] / "trees"
ORACLE = TREES / "unstack_oracle.xml"


@pytest.fixture(scope="module")
def oracle_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    return [
        (
            run_twin_episode(ORACLE, seed, (3, 3), log_path=out / f"oracle-{seed}.mcap", max_ticks=4000),
            out / f"oracle-{seed}.mcap",
        )
        for seed in (0, 1, 2)
    ]




def test_oracle_clears_seeded_piles_without_insecure_picks(oracle_runs):
    for summary, _ in oracle_runs:
        assert summary.insecure_picks == 0, summary
        assert summary.sim_s > 10  # the arm really moved the objects, taking simulated time
        assert summary.cleared, summary
        assert summary.removed == summary.objects >= 2  # objects knocked out while the pile forms are removed


def test_the_log_holds_every_tick_and_the_decisions(oracle_runs):
    summary, path = oracle_runs[0]
    log = read_log(path)
    assert log.complete and log.final_status == "SUCCESS"
    assert len(log.ticks) == summary.ticks
    kinds = [d.kind for d in log.decisions]
    assert kinds.count("target") >= 3 and kinds.count("grasp") >= 3
    assert log.tree_text.startswith("<?xml")
    assert json.loads(log.metadata["config"]["inference_threads"]) == 1  # the networks' thread count, fixed


def test_replaying_with_its_own_tree_reproduces_every_decision(oracle_runs):
    _, path = oracle_runs[1]
    rows = compare(read_log(path), ORACLE)
    assert rows and not any(r.differs for r in rows), [(r.logged, r.replayed) for r in rows if r.differs]


def test_the_topmost_tree_decides_differently_somewhere_or_agrees_explicitly(oracle_runs):
    _, path = oracle_runs[2]
    rows = compare(read_log(path), TREES / "unstack_topmost.xml")
    assert rows
    for r in rows:
        assert r.replayed, "every decision point gets a counterfactual decision"
        assert r.replayed[0][0] == "target"


def _run_args(*argv):
    p = argparse.ArgumentParser()
    run_cmd.register(p.add_subparsers())
    return p.parse_args(["run", *argv])


def test_missing_weights_stop_the_learned_tree_with_the_file_name(tmp_path):
    tree = tmp_path / "learned.xml"
    text = (
        (TREES / "unstack.xml")
        .read_text()
        .replace('<include path="pick.xml"/>', f'<include path="{TREES / "pick.xml"}"/>')
    )
    text = text.replace('source="grrn"', 'source="grrn" weights="/nonexistent/grrn.safetensors"')
    tree.write_text(text)
    args = _run_args("--twin", "--tree", str(tree), "--no-log", "--max-ticks", "5")
    with pytest.raises(UsageError, match="/nonexistent/grrn.safetensors"):
        args.func(args)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--tree", "/nonexistent.xml"], "--tree"),
        (["--max-ticks", "0"], "--max-ticks"),
        (["--objects", "0"], "--objects"),
        (["--objects", "3:11"], "--objects"),
        (["--objects", "five"], "--objects"),
    ],
)
def test_bad_run_options_are_usage_errors(argv, message):
    args = _run_args("--twin", *argv)
    with pytest.raises(UsageError, match=message):
        args.func(args)


def test_a_broken_tree_file_is_rejected_before_anything_starts(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="Main"><Sequence>'
        '<Perceive frame="{f}"/><NoSuchNode/></Sequence></BehaviorTree></root>'
    )
    args = _run_args("--twin", "--tree", str(bad), "--no-log")
    with pytest.raises(UsageError, match="nothing was started"):
        args.func(args)
    assert "NoSuchNode" in capsys.readouterr().err


def test_json_summary_has_the_documented_keys(tmp_path, capsys):
    args = _run_args(
        "--twin", "--tree", str(ORACLE), "--seed", "5", "--objects", "1", "--json", "--log", str(tmp_path / "one.mcap")
    )
    code = args.func(args)
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(summary) == {
        "cleared",
        "removed",
        "objects",
        "insecure_picks",
        "failed_grasps",
        "ticks",
        "sim_s",
        "wall_s",
    }
    assert code == (0 if summary["cleared"] else 1)


@pytest.mark.slow
def test_the_last_can_leaves_the_opened_hand():
    # Pile 3,000,006: with the hand opening at only the grasp's 20 N, the last object (a can) stayed
    # between the "open" fingers after the release and rode away with the retreat: not cleared.
    summary = run_twin_episode(ORACLE, 3_000_006, (3, 5), write_log=False)
    assert summary.cleared and summary.insecure_picks == 0, summary


@pytest.mark.slow
def test_a_book_lying_across_two_mugs_is_picked_with_a_leaning_grasp(tmp_path):
    # Pile 3,300,016: the only object nothing rests on is a book lying 33° across two mugs. Pads coming
    # straight down would squeeze its leaning faces, so no straight grasp is offered, and the oracle gave
    # up without a pick. A leaning grasp comes down the book's top face normal, its pads square to the faces.
    summary = run_twin_episode(ORACLE, 3_300_016, (3, 6), log_path=tmp_path / "run.mcap")
    assert summary.cleared and summary.insecure_picks == 0, summary
    first = summary.pick_records[0]
    assert first["picked_label"] == "book" and first["held"]
    assert 25.0 <= abs(first["lean_deg"]) <= 40.0


@pytest.mark.slow
def test_when_nothing_plans_the_learned_tree_looks_again_and_plans_from_faint_detections():
    # Pile 3,300,166: GrRN saw a bar on a book above 0.3; every grasp of the bar put the palm onto a third object
    # it scored 0.14, and the same round failed 24 times without a pick (111 ticks). Planned from the detections
    # down to 0.1, the hand picks (the pile's first pick starts within 600 ticks). Tied to the shipped weights (and
    # their one-thread scores).
    summary = run_twin_episode(TREES / "unstack.xml", 3_300_166, (3, 6), write_log=False, max_ticks=600)
    assert summary.picks >= 1 and summary.ticks == 600, summary


@pytest.mark.slow
def test_when_no_free_object_plans_the_after_no_plan_pass_takes_the_highest_other_with_the_test_lift():
    # Pile 3,300,922: three objects side by side. GrRN saw the mug lying on the two others, and every grasp of the mug
    # put the fingers on them: 24 rounds without a pick (121 ticks). The forty-fifth session's variant of the learned
    # tree (not shipped: README, "When no free object's grasp plans") ends with a pass of SelectTarget
    # after_no_plan="highest", which takes the highest of the others, with the test lift, and clears the pile. Tied to
    # the shipped weights.
    variant = Path(__file__).resolve().parents[2] / "docs/results/unstack-s45/no-plan-tree/unstack.xml"
    assert run_twin_episode(TREES / "unstack.xml", 3_300_922, (3, 6), write_log=False, max_ticks=600).picks == 0
    summary = run_twin_episode(variant, 3_300_922, (3, 6), write_log=False)
    assert summary.cleared and summary.insecure_picks == 0, summary
