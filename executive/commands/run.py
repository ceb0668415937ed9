"""`executive run --twin | --hardware`: run a tree file until the pile is cleared.

Exit status: 0 cleared, 1 the task failed (FAILURE, tick limit), 2 bad input (tree file, options,
missing weights, configuration).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from executive.commands.options import DEFAULT_MAX_TICKS, parse_range
from executive.errors import UsageError

DEFAULT_TREE = Path(__file__).resolve().parents[2] / "trees" / "unstack.xml"


def register(subparsers) -> None:
    p = subparsers.add_parser("run", help="run a tree file on the twin or the real robot")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--twin", action="store_true", help="run in the PyBullet digital twin")
    where.add_argument("--hardware", action="store_true", help="run on the Kinova Gen2 + RealSense (needs --config)")
    p.add_argument("--tree", default=str(DEFAULT_TREE), help="tree file (BehaviorTree.CPP v4 XML)")
    p.add_argument("--seed", type=int, default=0, help="pile seed (twin)")
    p.add_argument(
        "--objects",
        default=None,
        help="objects dropped into the pile, N or MIN:MAX (twin; default 3:5, as `bench unstack --objects`, "
        "so a benchmark pile replays with its seed; any pushed out while it forms are removed)",
    )
    p.add_argument("--gui", action="store_true", help="show the PyBullet GUI")
    p.add_argument("--log", default=None, help="MCAP log file (default runs/<timestamp>.mcap)")
    p.add_argument("--no-log", action="store_true", help="do not write a log")
    p.add_argument("--max-ticks", type=int, default=DEFAULT_MAX_TICKS, help="stop after this many ticks")
    p.add_argument("--tick-hz", type=float, default=20.0, help="tick rate on the (simulated) clock")
    p.add_argument("--realtime", action="store_true", help="pace the twin to wall-clock time")
    p.add_argument("--config", default=None, help="hardware configuration JSON (with --hardware)")
    p.add_argument(
        "--dry-run", action="store_true", help="with --hardware: plan and preview in the twin, never move the arm"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def check_tree(path: str) -> Path:
    from executive.bt.registry import default_registry
    from executive.bt.validate import validate_file

    tree = Path(path)
    if not tree.is_file():
        raise UsageError(f"--tree: no such file {path!r}")
    problems = validate_file(str(tree), default_registry())
    if problems:
        for problem in problems:
            print(problem, file=sys.stderr)
        raise UsageError(f"{path}: the tree file has {len(problems)} problem(s); nothing was started")
    return tree


def run(args: argparse.Namespace) -> int:
    if args.max_ticks < 1:
        raise UsageError(f"--max-ticks: must be at least 1, got {args.max_ticks}")
    if args.tick_hz <= 0:
        raise UsageError(f"--tick-hz: must be positive, got {args.tick_hz}")
    objects = parse_range(args.objects, "--objects") if args.objects is not None else (3, 5)
    if objects[1] > 10:
        raise UsageError(f"--objects: must be between 1 and 10, got {args.objects}")
    tree = check_tree(args.tree)
    if args.hardware:
        from executive.hardware_run import run_hardware

        return run_hardware(args, tree)
    from executive.twin_run import run_twin_episode

    log = None if args.no_log else args.log
    start = time.perf_counter()
    summary = run_twin_episode(
        tree,
        args.seed,
        objects,
        gui=args.gui,
        log_path=log,
        write_log=not args.no_log,
        max_ticks=args.max_ticks,
        tick_hz=args.tick_hz,
        realtime=args.realtime,
    )
    if args.json:
        print(json.dumps(summary.public()))
    else:
        print(
            f"{'cleared' if summary.cleared else 'NOT cleared'}: removed {summary.removed}/{summary.objects} objects, "
            f"{summary.picks} pick attempts, {summary.failed_grasps} failed grasps, "
            f"{summary.insecure_picks} insecure picks, "
            f"{summary.ticks} ticks, {summary.sim_s:.1f} s simulated, {time.perf_counter() - start:.1f} s wall"
            + (f"; log {summary.log}" if summary.log else "")
        )
    return 0 if summary.cleared else 1
