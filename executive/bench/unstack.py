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
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from executive.commands.options import parse_range, positive, writable_dir
from executive.errors import UsageError

DEFAULT_SEED = 3_000_000


def register(subparsers) -> None:
    p = subparsers.add_parser("unstack", help="clearing rate and safety of tree files on seeded twin piles")
    p.add_argument("--scenes", type=int, default=20)
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--trees", nargs="+", required=True, help="tree files to compare")
    p.add_argument("--objects", default="3:6", help="objects per pile, MIN:MAX")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--max-ticks", type=int, default=8000)
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default=None, help="directory for episodes.jsonl, results.md, plots and MCAP logs")
    p.set_defaults(func=run)


def _episode(job: tuple) -> dict:
    tree, seed, objects, log_dir, max_ticks = job
    from executive.twin_run import run_twin_episode
    from twin.disassembly import secure_removal_order

    log = Path(log_dir) / f"{Path(tree).stem}-{seed}.mcap" if log_dir else None
    s = run_twin_episode(Path(tree), seed, objects, log_path=log, write_log=log is not None, max_ticks=max_ticks)
    d = asdict(s)
    d.update(tree=tree, seed=seed, secure_order_exists=secure_removal_order(seed, objects).exists)
    return d


def aggregate(records: list[dict]) -> dict:
    picks = sum(r["picks"] for r in records)
    removed = sum(r["removed"] for r in records)
    return {
        "cleared_rate": sum(r["cleared"] for r in records) / len(records),
        "insecure_pick_rate": sum(r["insecure_picks"] for r in records) / picks if picks else 0.0,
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
    }


def run(args) -> int:
    positive(args.scenes, "--scenes")
    positive(args.workers, "--workers")
    objects = parse_range(args.objects, "--objects")
    if objects[1] > 10:
        raise UsageError(f"--objects: MAX must be at most 10, got {objects[1]}")
    from executive.commands.run import check_tree

    trees = [str(check_tree(t)) for t in args.trees]
    out = writable_dir(args.out, "--out") if args.out else None
    log_dir = str(out / "logs") if out else None
    if log_dir:
        Path(log_dir).mkdir(exist_ok=True)
    jobs = [(t, args.seed + k, objects, log_dir, args.max_ticks) for k in range(args.scenes) for t in trees]
    records = []
    bar = tqdm(total=len(jobs), desc="unstack episodes", unit="episode")
    if args.workers > 1:
        with mp.get_context("spawn").Pool(args.workers) as pool:
            for r in pool.imap_unordered(_episode, jobs):
                records.append(r)
                bar.update(1)
    else:
        for job in jobs:
            records.append(_episode(job))
            bar.update(1)
    bar.close()
    records.sort(key=lambda r: (trees.index(r["tree"]), r["seed"]))
    result = {
        "trees": {t: aggregate([r for r in records if r["tree"] == t]) for t in trees},
        "scenes": args.scenes,
        "seed": args.seed,
        "objects": list(objects),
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
                f"{a['piles_without_secure_order']} piles have none), "
                f"failed grasps {a['failed_grasp_rate']:.1%}, {a['wall_s_per_object'] or 0:.1f} wall s/object"
            )
    return 0
