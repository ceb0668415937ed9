"""`executive bench latency`: median and p95 per stage of the loop on this machine.

Stages: perceive (render or capture), grrn and csl_yolo (a forward pass each, when their weights are
shipped, on the run's fixed INFERENCE_THREADS torch threads, as `executive run` runs them; the same at
torch's own thread count, the machine's cores, under `networks_at_torch_default_threads`;
csl_yolo_flip_average: CSL-YOLO with its outputs averaged over the image's flips, as DetectGrasps
flip_average="true" runs it), reasoning
(target and grasp selection and the 3-D grasp pose), ik, ruckig (one segment), tick (one tree tick
without perception), mcap_write (logging one tick).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from executive.bench.stats import summary_ms, time_ms
from executive.commands.options import positive

TREES = Path(__file__).resolve().parents[2] / "trees"


def register(subparsers) -> None:
    p = subparsers.add_parser("latency", help="per-stage latency of the loop")
    p.add_argument("--frames", type=int, default=30, help="frames per perception stage")
    p.add_argument("--seed", type=int, default=3_100_000)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def measure(frames: int = 30, seed: int = 3_100_000) -> dict:
    from executive.bench.reasoning import reason_once
    from executive.context import INFERENCE_THREADS, ModelCache
    from executive.twin_run import run_twin_episode
    from robot.kinematics import OBSERVE_Q, Kinematics
    from robot.limits import load_limits
    from robot.planning import plan_segment
    from twin.episode import TwinEpisode

    result: dict = {}
    episode = TwinEpisode(seed, objects=(4, 4))
    try:
        frame = episode.backend.camera.capture()
        result["perceive_ms"] = summary_ms(time_ms(episode.backend.camera.capture, frames))
        graph, _ = episode.ground_truth_stack(episode.backend.camera.last_segmentation)
        grasps = episode.ground_truth_grasps()
    finally:
        episode.close()
    import torch

    result["inference_threads"] = INFERENCE_THREADS
    result.update(_networks_ms(ModelCache(), frame, frames))
    default = {"threads": torch.get_num_threads(), **_networks_ms(ModelCache(threads=None), frame, frames)}
    result["networks_at_torch_default_threads"] = default

    result["reasoning_ms"] = summary_ms(time_ms(lambda: reason_once(graph, grasps, frame), frames))
    kin, limits = Kinematics.from_urdf(), load_limits()
    rng = np.random.default_rng(seed)
    targets = [kin.fk(kin.random_configuration(rng)) for _ in range(100)]
    result["ik_ms"] = summary_ms([time_ms(lambda t=t: kin.ik(t, OBSERVE_Q), 1)[0] for t in targets])
    goals = [kin.random_configuration(rng) for _ in range(100)]
    result["ruckig_ms"] = summary_ms([time_ms(lambda g=g: plan_segment(OBSERVE_Q, g, limits), 1)[0] for g in goals])
    # One logged oracle run for the tree tick and the log write per tick (ticks that perceived excluded).
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        summary, timings = run_twin_episode(
            TREES / "unstack_oracle.xml", seed, (2, 2), log_path=Path(tmp) / "bench.mcap", return_timings=True
        )
    quiet = [k for k, p in enumerate(timings["perceived"]) if not p]
    result["tick_ms"] = summary_ms([timings["tick_ms"][k] for k in quiet])
    result["mcap_write_ms"] = summary_ms([timings["log_ms"][k] for k in quiet])
    result["tick_plus_log_ms"] = summary_ms([timings["tick_ms"][k] + timings["log_ms"][k] for k in quiet])
    nets = [result[k]["median"] for k in ("grrn_ms", "csl_yolo_ms") if result.get(k)]
    result["networks_total_median_ms"] = round(sum(nets), 3) if len(nets) == 2 else None
    return result


def _networks_ms(models, frame, frames: int) -> dict:
    """Both networks' forward passes on the frame's colour image (None for one whose weights are missing)."""
    from executive.context import DEFAULT_CSL_YOLO_WEIGHTS, DEFAULT_GRRN_WEIGHTS

    result = {}
    for key, path, load in (
        ("grrn_ms", DEFAULT_GRRN_WEIGHTS, models.grrn),
        ("csl_yolo_ms", DEFAULT_CSL_YOLO_WEIGHTS, models.csl_yolo),
    ):
        if path.is_file():
            model = load(path)
            model.predict(frame.color)  # warm-up
            result[key] = summary_ms(time_ms(lambda m=model: m.predict(frame.color), frames))
        else:
            result[key] = None
    result["csl_yolo_flip_average_ms"] = None
    if DEFAULT_CSL_YOLO_WEIGHTS.is_file():
        model = models.csl_yolo(DEFAULT_CSL_YOLO_WEIGHTS)
        model.predict(frame.color, flip_average=True)  # warm-up
        result["csl_yolo_flip_average_ms"] = summary_ms(
            time_ms(lambda: model.predict(frame.color, flip_average=True), frames))
    return result


def run(args) -> int:
    positive(args.frames, "--frames")
    result = measure(args.frames, args.seed)
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k:24} {v}")
    return 0
