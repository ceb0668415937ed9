"""One tree run on a seeded twin pile, logged and scored (used by `executive run --twin` and the
unstacking benchmark)."""

from __future__ import annotations

import time
from pathlib import Path

from executive.commands.options import DEFAULT_MAX_TICKS
from executive.context import RunContext, RunSettings, SetupError
from executive.errors import UsageError
from executive.run import RunRecorder, RunSummary, load_and_setup, tick_loop
from executive.runlog import RunLogger
from executive.runlog.writer import default_log_path
from robot.kinematics import Kinematics
from robot.limits import load_limits
from twin.episode import TwinEpisode


def run_twin_episode(
    tree_path: Path,
    seed: int,
    objects: tuple[int, int] = (3, 5),
    *,
    gui: bool = False,
    log_path: str | Path | None = None,
    write_log: bool = True,
    max_ticks: int = DEFAULT_MAX_TICKS,
    tick_hz: float = 20.0,
    realtime: bool = False,
    split: str = "iw-test",
    return_timings: bool = False,
) -> RunSummary | tuple[RunSummary, dict]:
    wall_start = time.perf_counter()
    try:
        episode = TwinEpisode(seed, objects=objects, gui=gui, split=split)
    except RuntimeError as e:  # no display for --gui
        raise UsageError(f"{'--gui: ' if gui else ''}{e}") from None
    settings = RunSettings(tick_hz=tick_hz, seed=seed)
    ctx = RunContext(
        backend=episode.backend,
        kinematics=Kinematics.from_urdf(),
        limits=load_limits(),
        settings=settings,
        ground_truth=episode,
        segmentation=lambda: episode.backend.camera.last_segmentation,
    )
    logger = None
    try:
        try:
            tree = load_and_setup(tree_path, ctx)
        except SetupError as e:
            raise UsageError(f"{tree_path}: {e}") from None
        if write_log:
            path = Path(log_path) if log_path else default_log_path()
            logger = RunLogger(
                path,
                {
                    "tree": {"file": str(tree_path), "text": Path(tree_path).read_text()},
                    "config": {
                        "backend": "twin",
                        "objects": list(objects),
                        "tick_hz": tick_hz,
                        "max_ticks": max_ticks,
                        "split": split,
                        "drop_position": list(settings.drop_position),
                        "inference_threads": ctx.models.threads,
                    },
                    "seeds": {"pile": seed},
                    "weights": ctx.models.hashes(),
                },
                depth_encoding="32FC1",  # exact depth: replay re-decides grasps from it
            )
        recorder = RunRecorder(ctx, logger, episode.monitor, episode.object_states)
        sim_start = ctx.backend.clock.now()
        try:
            status, ticks = tick_loop(tree, ctx, recorder, max_ticks, realtime)
        except BaseException as e:
            ctx.backend.stop()  # the arm first
            tree.halt()
            recorder.finish()
            if logger:
                logger.close("INTERRUPTED" if isinstance(e, KeyboardInterrupt) else f"ERROR: {type(e).__name__}: {e}")
            raise
        recorder.finish()
        ctx.backend.stop()
        final = status.value if ticks < max_ticks or status.value in ("SUCCESS", "FAILURE") else "TICK_LIMIT"
        summary = RunSummary(
            cleared=episode.cleared(),
            removed=episode.removed_count(),
            objects=episode.initial_objects,
            insecure_picks=sum(r["insecure"] for r in recorder.pick_records),
            failed_grasps=recorder.failed_grasps,
            ticks=ticks,
            sim_s=round(ctx.backend.clock.now() - sim_start, 3),
            wall_s=round(time.perf_counter() - wall_start, 3),
            status=final,
            picks=recorder.picks,
            retries=recorder.plan_failures,
            log=str(logger.path) if logger else "",
            pick_records=recorder.pick_records,
            left=episode.objects_left(),
        )
        if logger:
            logger.log(int(ctx.backend.clock.now() * 1e9), "info", f"summary: {summary.public()}")
            logger.close(final)
        return (summary, recorder.timings) if return_timings else summary
    finally:
        episode.close()
