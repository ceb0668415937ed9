"""`executive run --hardware --config FILE [--dry-run]`: the same tree on the real Kinova Gen2 and
RealSense. With --dry-run, perception uses the real camera and the real arm's joint state, but every
planned trajectory is executed only on the twin's model of the arm (a preview): the real arm never
receives a motion command.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from executive.context import RunContext, RunSettings, SetupError
from executive.errors import UsageError
from executive.run import RunRecorder, load_and_setup, tick_loop
from executive.runlog import RunLogger
from executive.runlog.writer import default_log_path
from robot.interfaces import Backend
from robot.kinematics import Kinematics
from robot.limits import load_limits


def _preview_backend(hardware: Backend) -> tuple[Backend, object]:
    """Arm and gripper of the twin (starting where the real arm is), camera of the hardware."""
    from twin.backend import TwinBackend
    from twin.camera import CameraModel, Lighting
    from twin.world import World

    world = World(with_arm=True)
    twin = TwinBackend(world, CameraModel(), Lighting())
    twin.arm.reset(hardware.arm.joint_state().position)
    return Backend("dry-run", twin.arm, twin.gripper, hardware.camera, twin.clock), world


def run_hardware(args: argparse.Namespace, tree: Path) -> int:
    from robot.hardware import build_hardware_backend, load_hardware_config
    from robot.kinova_sdk import KinovaError

    if not args.config:
        raise UsageError("--hardware needs --config FILE (see robot/config/hardware.example.json)")
    try:
        config = load_hardware_config(args.config)
    except (ValueError, OSError) as e:
        raise UsageError(str(e)) from None
    try:
        hardware = build_hardware_backend(config)
    except (KinovaError, RuntimeError, OSError) as e:
        print(f"executive run: cannot reach the hardware: {e}")
        return 2
    preview_world = None
    backend = hardware
    if args.dry_run:
        backend, preview_world = _preview_backend(hardware)
    ctx = RunContext(
        backend=backend,
        kinematics=Kinematics.from_urdf(),
        limits=load_limits(),
        settings=RunSettings(tick_hz=args.tick_hz),
    )
    logger = None
    try:
        try:
            runtime = load_and_setup(tree, ctx)
        except SetupError as e:
            raise UsageError(f"{tree}: {e}") from None
        if not args.no_log:
            logger = RunLogger(
                Path(args.log) if args.log else default_log_path(),
                {
                    "tree": {"file": str(tree), "text": tree.read_text()},
                    "config": {"backend": backend.name, "hardware_config": str(args.config), "tick_hz": args.tick_hz,
                               "inference_threads": ctx.models.threads},
                    "weights": ctx.models.hashes(),
                },
            )
        recorder = RunRecorder(ctx, logger)
        start = time.perf_counter()
        try:
            status, ticks = tick_loop(runtime, ctx, recorder, args.max_ticks, realtime=False)
        except BaseException as e:
            backend.stop()  # the arm first, then the log
            hardware.stop()
            runtime.halt()
            recorder.finish()
            if logger:
                logger.close("INTERRUPTED" if isinstance(e, KeyboardInterrupt) else f"ERROR: {type(e).__name__}: {e}")
                logger = None
            raise
        backend.stop()
        recorder.finish()
        if logger:
            logger.close(status.value)
            logger = None
        print(
            f"{status.value}: {ticks} ticks, {time.perf_counter() - start:.1f} s, {recorder.picks} picks"
            + (" (dry run: the arm did not move)" if args.dry_run else "")
        )
        return 0 if status.value == "SUCCESS" else 1
    finally:
        hardware.stop()
        hardware.close()
        if preview_world is not None:
            preview_world.close()
