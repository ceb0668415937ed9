"""`executive doctor`: which hardware is reachable, one line per item; always exits 0.

Reports the Kinova JACO SDK libraries (found where, or every place looked), the Kinova arms the SDK lists
(serial, model, firmware) and the RealSense cameras connected (name, serial, firmware, USB). Nothing moves:
the arm is only enumerated (InitAPI, GetDevices, CloseAPI).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from robot.kinova_gen2 import EthernetSettings, list_arms
from robot.kinova_sdk import KinovaError, KinovaLibraryNotFoundError, load_sdk


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("doctor", help="report which hardware (Kinova SDK, arms, RealSense) is reachable")
    parser.add_argument("--config", type=Path, help="hardware config (JSON) giving the SDK path and connection")
    parser.add_argument("--sdk-path", help="JACO SDK library folder (overrides the config and $KINOVA_SDK_PATH)")
    parser.add_argument("--connection", choices=("usb", "ethernet"), help="Kinova connection (default: config, usb)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for line in diagnose(config_path=args.config, sdk_path=args.sdk_path, connection=args.connection):
        print(line)
    return 0


def diagnose(
    config_path: Path | None = None,
    sdk_path: str | None = None,
    connection: str | None = None,
    list_realsense: Callable[[], list] | None = None,
) -> list[str]:
    """The report's lines. `list_realsense` replaces RealSense enumeration (tests).

    The hardware config is imported lazily, like pyrealsense2: a broken camera stack must not stop the
    doctor from reporting on the arm.
    """
    lines: list[str] = []
    ethernet = None
    if config_path is not None:
        try:
            from robot.hardware import load_hardware_config

            config = load_hardware_config(config_path)
            lines.append(f"config: {config_path}: ok")
            if sdk_path is None and config.kinova.sdk_path is not None:
                sdk_path = str(config.kinova.sdk_path)
            connection = connection or config.kinova.connection
            ethernet = config.kinova.ethernet
        except Exception as e:  # noqa: BLE001 - the doctor reports, it does not fail
            lines.append(f"config: error: {e}")
    connection = connection or "usb"
    lines.extend(_kinova_lines(connection, sdk_path, ethernet))
    lines.extend(_realsense_lines(list_realsense))
    return lines


def _kinova_lines(connection: str, sdk_path: str | None, ethernet) -> list[str]:
    try:
        sdk = load_sdk(connection, sdk_path)
    except KinovaLibraryNotFoundError as e:
        return [
            f"kinova sdk ({connection}): not found; looked in: {', '.join(e.searched)}",
            "kinova arms: not checked (no SDK)",
        ]
    except Exception as e:  # noqa: BLE001
        return [f"kinova sdk ({connection}): cannot load: {e}", "kinova arms: not checked (no SDK)"]
    lines = [f"kinova sdk ({connection}): found {sdk.paths.command_layer} (comm layer {sdk.paths.comm_layer})"]
    try:
        settings = (ethernet or EthernetSettings()) if connection == "ethernet" else None
        arms = list_arms(sdk, settings)
    except KinovaError as e:
        return [*lines, f"kinova arms: error: {e}"]
    except Exception as e:  # noqa: BLE001
        return [*lines, f"kinova arms: error: {type(e).__name__}: {e}"]
    if not arms:
        return [*lines, "kinova arms: none found (no Kinova arm found)"]
    return [*lines, *(f"kinova arm: serial {a.serial}, model {a.model}, firmware {a.version}" for a in arms)]


def _realsense_lines(list_realsense: Callable[[], list] | None) -> list[str]:
    try:
        if list_realsense is None:
            from robot.realsense import list_devices

            list_realsense = list_devices
        devices = list_realsense()
    except Exception as e:  # noqa: BLE001 - e.g. pyrealsense2 missing or libusb absent
        return [f"realsense: error: {type(e).__name__}: {e}"]
    if not devices:
        return ["realsense: no devices found"]
    return [f"realsense: {d.name}, serial {d.serial}, firmware {d.firmware}, usb {d.usb}" for d in devices]
