"""`executive bench planning`: Ruckig segment and IK times over random, seeded problems.

Each problem is what the executive meets when it plans a pick:
  - IK: a grasp pose over the pile (centre within 0.15 m of (0, −0.5), 3–10 cm high, any θ, top-down or
    tilted up to 0.3 rad) solved from the observe configuration;
  - Ruckig: one rest-to-rest segment between two random configurations within the joint limits
    (the calculation only; `sample_ms` reports sampling it at 240 Hz separately).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np
from tqdm import tqdm

from executive.errors import UsageError
from robot.grasp_pose import tilted_grasp
from robot.kinematics import OBSERVE_Q, Kinematics
from robot.limits import load_limits
from robot.planning import calculate_segment, sample_segment

PILE_CENTER = (0.0, -0.5)
PILE_RADIUS = 0.15


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("planning", help="Ruckig and IK times over random problems (ms)")
    parser.add_argument("--problems", type=int, default=200, help="number of random problems (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random problems (default 0)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def _stats(ms: list[float]) -> dict[str, float]:
    a = np.asarray(ms)
    return {"median": round(float(np.median(a)), 4), "p99": round(float(np.percentile(a, 99)), 4)}


def benchmark(problems: int = 200, seed: int = 0, progress: bool = True) -> dict:
    """Time `problems` IK queries and Ruckig segments; returns the JSON-ready result."""
    if problems < 1:
        raise UsageError(f"--problems must be at least 1, got {problems}")
    kin = Kinematics.from_urdf()
    limits = load_limits()
    rng = np.random.default_rng(seed)
    ik_ms, ruckig_ms, sample_ms = [], [], []
    solved = 0
    kin.ik(kin.fk(OBSERVE_Q), OBSERVE_Q)  # warm-up: first calls pay for imports and caches
    calculate_segment(OBSERVE_Q, OBSERVE_Q + 0.1, limits)
    for _ in tqdm(range(problems), desc="bench planning", file=sys.stderr, disable=not progress):
        r, a = PILE_RADIUS * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
        centre = [PILE_CENTER[0] + r * math.cos(a), PILE_CENTER[1] + r * math.sin(a), rng.uniform(0.03, 0.10)]
        tilt = 0.0 if rng.uniform() < 0.5 else rng.uniform(0.0, 0.3)
        target = tilted_grasp(centre, rng.uniform(-math.pi / 2, math.pi / 2), tilt).matrix()
        t0 = time.perf_counter()
        res = kin.ik(target, OBSERVE_Q)
        ik_ms.append((time.perf_counter() - t0) * 1e3)
        solved += int(res.ok)

        q0, q1 = kin.random_configuration(rng), kin.random_configuration(rng)
        t0 = time.perf_counter()
        seg = calculate_segment(q0, q1, limits)
        t1 = time.perf_counter()
        sample_segment(seg, limits)
        t2 = time.perf_counter()
        ruckig_ms.append((t1 - t0) * 1e3)
        sample_ms.append((t2 - t1) * 1e3)
    return {
        "ruckig_ms": _stats(ruckig_ms),
        "ik_ms": _stats(ik_ms),
        "sample_ms": _stats(sample_ms),
        "ik_solved": solved,
        "problems": problems,
        "seed": seed,
    }


def run(args: argparse.Namespace) -> int:
    result = benchmark(args.problems, args.seed)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{'quantity':<12}{'median ms':>12}{'p99 ms':>12}")
        for key in ("ruckig_ms", "ik_ms", "sample_ms"):
            print(f"{key[:-3]:<12}{result[key]['median']:>12.3f}{result[key]['p99']:>12.3f}")
        print(f"IK solved {result['ik_solved']}/{result['problems']} grasp poses (seed {result['seed']})")
    return 0
