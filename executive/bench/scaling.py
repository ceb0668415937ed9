"""`executive bench scaling`: time per decision and per tick as the pile grows from 2 to 10 objects.

For each requested pile size n and pile k (seed = --seed + 100·n + k, so no two piles share a seed, and
all lie far from the dataset seeds: train 0…, iw-test 1,000,000…, ow-test 2,000,000…), a twin pile is
built and one frame captured. On that frame we time, --frames times each:

  - reasoning_ms: target selection, grasp selection and the 3-D grasp pose on the twin's ground-truth
    graph and grasps (no network: the part whose cost grows with the objects and rectangles in view);
  - decision_ms: one whole decision as the learned tree makes it: GrRN forward, CSL-YOLO forward (each
    only when its weights file is shipped, see "networks"), then the same reasoning on their output
    (ground truth stands in for a network that is not included).

Then one logged oracle episode on the same pile (at most --max-ticks ticks) gives, over the ticks that
did not perceive (rendering is `bench latency`'s business): tick_ms (one tree tick; the physics steps
between ticks are not in it), mcap_write_ms (writing that tick to the log) and tick_plus_log_ms.

Objects can fall off while a pile is built, so a pile may hold fewer objects than requested: results
are grouped by the objects actually in the pile ("objects"), and each group lists the sizes that were
requested for it ("requested"). `--out DIR` writes scaling.json and scaling.png (medians against objects).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from tqdm import tqdm

from executive.bench.stats import summary_ms, time_ms
from executive.commands.options import parse_range, positive, writable_dir
from executive.errors import UsageError

TREES = Path(__file__).resolve().parents[2] / "trees"
DEFAULT_SEED = 3_200_000
# twin.scene.MAX_OBJECTS, repeated here so that bad options are refused before pybullet is imported
# (its import prints a banner on stdout); a test checks that the two agree.
MAX_SIZE = 10
# Seeds are spaced 100 apart per size (seed + 100·n + k), so more piles than that would reuse a seed.
MAX_PILES = 100
TIMED_KEYS = ("decision_ms", "reasoning_ms", "tick_ms", "mcap_write_ms", "tick_plus_log_ms")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("scaling", help="time per decision and per tick against objects in the pile")
    p.add_argument("--sizes", default="2:10", help="objects per pile, MIN:MAX (default 2:10)")
    p.add_argument("--piles", type=int, default=3, help="piles per size (default 3)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"first seed (default {DEFAULT_SEED})")
    p.add_argument("--frames", type=int, default=5, help="repetitions per decision timing (default 5)")
    p.add_argument("--max-ticks", type=int, default=400, help="ticks of the timed oracle episode (default 400)")
    p.add_argument("--no-networks", action="store_true", help="leave GrRN and CSL-YOLO out of the decision")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--out", default=None, help="directory for scaling.json and scaling.png")
    p.set_defaults(func=run)


def _load_networks(use: bool) -> dict[str, Any]:
    """The networks whose weights are shipped, loaded once (loading is not part of a decision)."""
    from executive.context import DEFAULT_CSL_YOLO_WEIGHTS, DEFAULT_GRRN_WEIGHTS, ModelCache

    if not use:
        return {}
    models = ModelCache()
    nets = {}
    if DEFAULT_GRRN_WEIGHTS.is_file():
        nets["grrn"] = models.grrn(DEFAULT_GRRN_WEIGHTS)
    if DEFAULT_CSL_YOLO_WEIGHTS.is_file():
        nets["csl_yolo"] = models.csl_yolo(DEFAULT_CSL_YOLO_WEIGHTS)
    return nets


def _measure_pile(seed: int, n: int, frames: int, max_ticks: int, nets: dict[str, Any], warm_up: bool) -> dict:
    """Raw timings (ms lists) and counts for one pile; warm_up runs one untimed decision first."""
    from executive.bench.reasoning import reason_once
    from executive.twin_run import run_twin_episode
    from twin.episode import TwinEpisode

    episode = TwinEpisode(seed, objects=(n, n))
    try:
        objects = len(episode.world.objects)  # after the build: those that fell off are gone
        frame = episode.backend.camera.capture()
        graph, _ = episode.ground_truth_stack(episode.backend.camera.last_segmentation)
        grasps = episode.ground_truth_grasps()
    finally:
        episode.close()

    def decide() -> None:
        g = nets["grrn"].predict(frame.color) if "grrn" in nets else graph
        # DetectGrasps hands the rectangles on best first; sorting is part of its cost.
        r = sorted(nets["csl_yolo"].predict(frame.color), key=lambda x: -x.score) if "csl_yolo" in nets else grasps
        reason_once(g, r, frame)

    # Untimed first calls: the first forward pass and first reasoning pay for lazy initialisation. A
    # forward pass takes seconds on a CPU, so the networks are warmed up on the first pile only.
    reason_once(graph, grasps, frame)
    if warm_up:
        decide()
    reasoning = time_ms(lambda: reason_once(graph, grasps, frame), frames)
    decision = time_ms(decide, frames)
    with tempfile.TemporaryDirectory() as tmp:
        summary, timings = run_twin_episode(
            TREES / "unstack_oracle.xml",
            seed,
            (n, n),
            log_path=Path(tmp) / "x.mcap",
            max_ticks=max_ticks,
            return_timings=True,
        )
    quiet = [k for k, p in enumerate(timings["perceived"]) if not p]
    tick = [timings["tick_ms"][k] for k in quiet]
    log = [timings["log_ms"][k] for k in quiet]
    return {
        "record": {
            "seed": seed,
            "requested": n,
            "objects": objects,
            "episode_objects": summary.objects,  # the same pile rebuilt by the run: should match
            "visible": len(graph.detections),
            "grasps": len(grasps),
            "ticks": summary.ticks,
            "quiet_ticks": len(quiet),
        },
        "decision_ms": decision,
        "reasoning_ms": reasoning,
        "tick_ms": tick,
        "mcap_write_ms": log,
        "tick_plus_log_ms": [a + b for a, b in zip(tick, log, strict=True)],
    }


def measure(
    sizes: tuple[int, int] = (2, 10),
    piles: int = 3,
    seed: int = DEFAULT_SEED,
    frames: int = 5,
    max_ticks: int = 400,
    networks: bool = True,
    progress: bool = True,
) -> dict:
    """Run the benchmark; returns the JSON-ready result (see the module docstring)."""
    nets = _load_networks(networks)
    jobs = [(seed + 100 * n + k, n) for n in range(sizes[0], sizes[1] + 1) for k in range(piles)]
    pooled: dict[int, dict[str, list]] = {}
    records = []
    bar = tqdm(jobs, desc="bench scaling", unit="pile", file=sys.stderr, disable=not progress)
    for k, (pile_seed, n) in enumerate(bar):
        m = _measure_pile(pile_seed, n, frames, max_ticks, nets, warm_up=k == 0)
        records.append(m["record"])
        # Samples are pooled over the piles of one actual size, so a median is over all their repetitions
        # (decisions) or quiet ticks, not a median of per-pile medians.
        group = pooled.setdefault(m["record"]["objects"], {k: [] for k in TIMED_KEYS})
        for k in TIMED_KEYS:
            group[k].extend(m[k])
    rows = []
    for objects in sorted(pooled):
        mine = [r for r in records if r["objects"] == objects]
        row: dict[str, Any] = {
            "objects": objects,
            "requested": sorted({r["requested"] for r in mine}),
            "piles": len(mine),
        }
        row.update({k: summary_ms(pooled[objects][k]) for k in TIMED_KEYS})
        rows.append(row)
    return {
        "sizes": rows,
        "networks": list(nets),  # in the order a decision runs them
        "seed": seed,
        "frames": frames,
        "max_ticks": max_ticks,
        "episodes": records,
    }


def _median(row: dict, key: str) -> float | None:
    s = row.get(key)
    return s["median"] if s else None


def plot(result: dict, path: Path) -> None:
    """scaling.png: median decision/reasoning and tick/log time against objects in the pile (900×400 px)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["sizes"]
    nets = {"grrn": "GrRN", "csl_yolo": "CSL-YOLO"}
    decision_label = " + ".join([nets.get(n, n) for n in result["networks"]] + ["reasoning"])
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), dpi=100)
    panels = (
        (
            axes[0],
            (("decision_ms", f"decision ({decision_label})"), ("reasoning_ms", "reasoning only (ground truth)")),
            "Per decision",
        ),
        (
            axes[1],
            (("tick_plus_log_ms", "tick + log write"), ("tick_ms", "tick"), ("mcap_write_ms", "MCAP write")),
            "Per tick (ticks without perception)",
        ),
    )
    for ax, series, title in panels:
        for key, label in series:
            pts = [(r["objects"], _median(r, key)) for r in rows if _median(r, key) is not None]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
        ax.set(xlabel="objects in the pile", ylabel="median ms", title=title)
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    # Network forward passes are thousands of times the reasoning: a log axis keeps both readable.
    if result["networks"]:
        axes[0].set_yscale("log")
    axes[1].set_ylim(bottom=0)  # a tick panel that starts at zero shows growth to scale
    fig.suptitle(f"Scaling with the pile (seed {result['seed']}, medians over piles and repetitions)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    sizes = parse_range(args.sizes, "--sizes")
    if sizes[1] > MAX_SIZE:
        raise UsageError(f"--sizes: MAX must be at most {MAX_SIZE}, got {sizes[1]}")
    positive(args.piles, "--piles")
    if args.piles > MAX_PILES:
        raise UsageError(
            f"--piles: must be at most {MAX_PILES} (seeds are spaced {MAX_PILES} per size), got {args.piles}"
        )
    positive(args.frames, "--frames")
    positive(args.max_ticks, "--max-ticks")
    out = writable_dir(args.out, "--out") if args.out else None
    result = measure(sizes, args.piles, args.seed, args.frames, args.max_ticks, networks=not args.no_networks)
    if out:
        (out / "scaling.json").write_text(json.dumps(result, indent=1))
        plot(result, out / "scaling.png")
    if args.json:
        print(json.dumps(result))
    else:
        print(f"networks in the decision: {', '.join(result['networks']) or 'none'}")
        print(f"{'objects':>7} {'piles':>5} {'decision':>10} {'reasoning':>10} {'tick':>8} {'log':>8} {'tick+log':>9}")
        for r in result["sizes"]:
            cells = [_median(r, k) for k in TIMED_KEYS]
            text = [f"{c:.3f}" if c is not None else "-" for c in cells]
            print(
                f"{r['objects']:>7} {r['piles']:>5} {text[0]:>10} {text[1]:>10} {text[2]:>8} {text[3]:>8} {text[4]:>9}"
            )
        print("(median ms)")
    return 0
