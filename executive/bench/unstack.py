"""`executive bench unstack`: seeded twin episodes per tree on the same piles, scored for safety.

Scene seeds start at 3,000,000 by default, far from the dataset seeds (train 0…, iw-test 1,000,000…,
ow-test 2,000,000…), so no benchmark pile was ever seen in training. An insecure pick is one during
which another object moves more than 2 cm or tips over by more than 20°.

Before each episode the pile is also searched for a secure removal order (`twin.disassembly`): some
dropped piles hold an object in a pose only the load on it keeps, and every clearing of those
disturbs something. Their picks are reported apart, so a tree's avoidable insecure picks show.
"""

from __future__ import annotations

import json
import multiprocessing as mp
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from executive.bench.paired import bootstrap_ratio_ci
from executive.bench.unstack_report import GRASP_KINDS, TARGET_KINDS, piles_without
from executive.commands.options import DEFAULT_MAX_TICKS, parse_range, parse_seeds, positive, writable_dir
from executive.errors import UsageError

DEFAULT_SEED = 3_000_000


def register(subparsers) -> None:
    p = subparsers.add_parser("unstack", help="clearing rate and safety of tree files on seeded twin piles")
    p.add_argument("--scenes", type=int, default=20)
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--seeds", default=None,
                   help="exactly these piles instead of --scenes from --seed: S1,S2,… or a file with one seed a line "
                        "(re-running just the piles a change can reach)")
    p.add_argument("--trees", nargs="+", required=True, help="tree files to compare")
    p.add_argument("--objects", default="3:6", help="objects per pile, MIN:MAX")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--max-ticks", type=int, default=DEFAULT_MAX_TICKS)
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default=None, help="directory for episodes.jsonl, results.md, plots and MCAP logs")
    p.add_argument("--no-logs", action="store_true",
                   help="with --out, leave out the episodes' MCAP logs (and the disk they take: writing them made "
                        "an episode 15-20 %% slower here)")
    p.set_defaults(func=run)


def _episode(job: tuple) -> dict:
    tree, seed, objects, log_dir, max_ticks = job
    from executive.twin_run import run_twin_episode

    log = Path(log_dir) / f"{Path(tree).stem}-{seed}.mcap" if log_dir else None
    s = run_twin_episode(Path(tree), seed, objects, log_path=log, write_log=log is not None, max_ticks=max_ticks)
    d = asdict(s)
    d.update(tree=tree, seed=seed)
    return d


def _secure_order_exists(job: tuple) -> tuple[int, bool]:
    seed, objects = job
    from twin.disassembly import secure_removal_order

    return seed, secure_removal_order(seed, objects).exists


def _imap(fn, items: list, pool, bar):
    """fn over items, in the pool's processes when there is one, ticking the progress bar."""
    for result in pool.imap_unordered(fn, items) if pool is not None else map(fn, items):
        bar.update(1)
        yield result


def aggregate(records: list[dict]) -> dict:
    picks = sum(r["picks"] for r in records)
    removed = sum(r["removed"] for r in records)
    return {
        "cleared_rate": sum(r["cleared"] for r in records) / len(records),
        "insecure_pick_rate": sum(r["insecure_picks"] for r in records) / picks if picks else 0.0,
        # whole piles resampled (a pile's picks are not independent); `bench compare` pairs two trees' runs
        "insecure_pick_rate_ci95": bootstrap_ratio_ci(
            [r["insecure_picks"] for r in records], [r["picks"] for r in records]
        ),
        "failed_grasp_rate": sum(r["failed_grasps"] for r in records) / picks if picks else 0.0,
        "wall_s_per_object": sum(r["wall_s"] for r in records) / removed if removed else None,
        "sim_s_per_object": sum(r["sim_s"] for r in records) / removed if removed else None,
        "episodes": len(records),
        "objects": sum(r["objects"] for r in records),
        "removed": removed,
        "picks": picks,
        "insecure_picks": sum(r["insecure_picks"] for r in records),
        "failed_grasps": sum(r["failed_grasps"] for r in records),
        "retries": sum(r["retries"] for r in records),
        "ticks": sum(r["ticks"] for r in records),
        # piles no robot can clear without disturbing something (no secure removal order exists)
        "piles_without_secure_order": sum(not r["secure_order_exists"] for r in records),
        "insecure_picks_on_piles_with_secure_order": sum(
            r["insecure_picks"] for r in records if r["secure_order_exists"]
        ),
        "insecure_by_grasp": insecure_by_grasp([p for r in records for p in r.get("pick_records", [])]),
        "insecure_by_target": insecure_by_target([p for r in records for p in r.get("pick_records", [])]),
        "failed_by_grasp": failed_by_grasp([p for r in records for p in r.get("pick_records", [])]),
        "set_back": set_back([p for r in records for p in r.get("pick_records", [])]),
        "insecure_by_phase": insecure_by_phase([p for r in records for p in r.get("pick_records", [])]),
        "objects_left": objects_left(records),
        # the tree saw the pile area empty, yet an object is not in the tray (on the hand, dropped on the way)
        "piles_done_not_cleared": sum(r["status"] == "SUCCESS" and not r["cleared"] for r in records),
    }


def set_back(picks: list[dict]) -> dict[str, int]:
    """The test lift's verdicts: picks that lifted a little and looked (tested), those it set back down,
    how many of those were of an object something rested on (ground truth: covered), and how many set-backs
    still disturbed a neighbour beyond the insecure thresholds (insecure)."""
    tested = [p for p in picks if "set_back" in p]
    back = [p for p in tested if p["set_back"]]
    return {
        "tested": len(tested),
        "set_back": len(back),
        "covered": sum(bool(p.get("resting_on_picked")) for p in back),
        "insecure": sum(bool(p["insecure"]) for p in back),
    }


def insecure_by_phase(picks: list[dict]) -> dict[str, int]:
    """{phase: insecure picks}, most first: each insecure pick counted once, at the step of the pick (the
    tree's running leaf: Touch, Grip, TestLift, Lift, SetDown, …) during which the first neighbour went past
    the rule. Picks recorded before the phase was kept count for nothing."""
    counts: dict[str, int] = {}
    for pick in picks:
        crossed = pick.get("crossed_during")
        if pick["insecure"] and crossed:
            phase = next(iter(crossed.values())) or "?"
            counts[phase] = counts.get(phase, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def objects_left(records: list[dict]) -> dict[str, int]:
    """{place: objects} summed over the episodes: where the objects not in the tray ended (see
    twin.episode.TwinEpisode.objects_left). Episodes recorded before this was kept count for nothing."""
    from twin.episode import LEFT_PLACES  # twin (pybullet) loads only when a benchmark runs

    totals = dict.fromkeys(LEFT_PLACES, 0)
    for r in records:
        for place, n in r.get("left", {}).items():
            totals[place] = totals.get(place, 0) + n
    return totals


def grasp_kind(pick: dict) -> str | None:
    """leaning (the hand came down the normal of a leaning surface), shifted (the centre was moved along
    the pads to fit), turned (the closing axis was turned from the rectangle's to fit), widened (the
    rectangle was opened wider to fit), shallow (the target rests on something, so the pads closed high),
    as_detected (none of these), or None for a pick whose grasp was not recorded."""
    if "widened" not in pick:
        return None
    if pick.get("lean_deg") is not None:
        return "leaning"
    if pick.get("shifted_m"):
        return "shifted"
    if pick.get("turned"):
        return "turned"
    return "widened" if pick["widened"] else "shallow" if pick.get("shallow") else "as_detected"


def insecure_by_grasp(picks: list[dict]) -> dict[str, list[int]]:
    """{kind: [insecure picks, picks]} for each kind of grasp, to show which kinds disturb the pile."""
    return _count_by_grasp(picks, lambda pick: bool(pick["insecure"]))


def failed_by_grasp(picks: list[dict]) -> dict[str, list[int]]:
    """{kind: [failed grasps, verified picks]} for each kind of grasp: picks whose lift VerifyHeld checked,
    and how many of them held nothing. Picks never checked (the run ended first) are left out."""
    return _count_by_grasp([p for p in picks if "held" in p], lambda pick: not pick["held"])


def _count_by_grasp(picks: list[dict], counts_as_bad: Callable[[dict], bool]) -> dict[str, list[int]]:
    counts = {kind: [0, 0] for kind in GRASP_KINDS}
    for pick in picks:
        kind = grasp_kind(pick)
        if kind is not None:
            counts[kind][0] += int(counts_as_bad(pick))
            counts[kind][1] += 1
    return counts


def insecure_by_target(picks: list[dict]) -> dict[str, list[int]]:
    """{"covered": [insecure, picks], "free": [...]}: picks of an object that something rested on (ground
    truth when the pick began: the policy chose, or grasped, a covered object) against picks of a
    free object (what moved was pushed, dragged or lost its support). Picks whose fingers pinched no
    object are in neither."""
    counts = {kind: [0, 0] for kind in TARGET_KINDS}
    for pick in picks:
        if pick.get("picked_label") is None:
            continue
        kind = "covered" if pick.get("resting_on_picked") else "free"
        counts[kind][0] += int(pick["insecure"])
        counts[kind][1] += 1
    return counts


def run(args) -> int:
    positive(args.scenes, "--scenes")
    positive(args.workers, "--workers")
    objects = parse_range(args.objects, "--objects")
    if objects[1] > 10:
        raise UsageError(f"--objects: MAX must be at most 10, got {objects[1]}")
    from executive.commands.run import check_tree

    trees = [str(check_tree(t)) for t in args.trees]
    out = writable_dir(args.out, "--out") if args.out else None
    log_dir = str(out / "logs") if out and not args.no_logs else None
    if log_dir:
        Path(log_dir).mkdir(exist_ok=True)
    seeds = parse_seeds(args.seeds, "--seeds") if args.seeds else [args.seed + k for k in range(args.scenes)]
    jobs = [(t, seed, objects, log_dir, args.max_ticks) for seed in seeds for t in trees]
    searches = [(seed, objects) for seed in seeds]  # once per pile, whatever the number of trees
    # Every record says what it ran on: the same seed and commit can run differently on another machine (the
    # thirty-fourth and thirty-fifth sessions' machines ran 145 of the 200 benchmark piles differently at one commit).
    # Read before the episodes run, so that a commit made while a long benchmark runs is not the one it names.
    from executive.runlog.writer import collect_environment_metadata

    environment = collect_environment_metadata()
    bar = tqdm(total=len(searches) + len(jobs), desc="secure-order search, then episodes", unit="job")
    pool = mp.get_context("spawn").Pool(args.workers) if args.workers > 1 else None
    try:
        secure = dict(_imap(_secure_order_exists, searches, pool, bar))
        records = list(_imap(_episode, jobs, pool, bar))
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    bar.close()
    for r in records:
        r["secure_order_exists"] = secure[r["seed"]]
        r["environment"] = environment
    records.sort(key=lambda r: (trees.index(r["tree"]), r["seed"]))
    result = {
        "trees": {t: aggregate([r for r in records if r["tree"] == t]) for t in trees},
        "scenes": len(seeds),
        "seed": seeds[0],
        "objects": list(objects),
        **({"seeds": seeds} if args.seeds else {}),
        "environment": environment,
    }
    if out:
        from executive.bench.unstack_report import write_report

        write_report(out, records, result)
    if args.json:
        print(json.dumps(result))
    else:
        for t, a in result["trees"].items():
            print(
                f"{t}: cleared {a['cleared_rate']:.0%}, insecure picks {a['insecure_pick_rate']:.1%} "
                f"({a['insecure_picks_on_piles_with_secure_order']} on piles with a secure order; "
                f"{piles_without(a['piles_without_secure_order'])}), "
                f"failed grasps {a['failed_grasp_rate']:.1%}, {a['wall_s_per_object'] or 0:.1f} wall s/object"
            )
    return 0
