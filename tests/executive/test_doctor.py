"""`executive doctor`, driven through its own parser (the full CLI imports commands that may not exist yet)."""

from __future__ import annotations

import argparse
import json

import pytest

from executive.commands import doctor
from robot.realsense import RealSenseDeviceInfo
from tests.robot.kinova_standin.standin import Standin, shared_standin


def _run(argv: list[str], capsys) -> tuple[int, list[str]]:
    parser = argparse.ArgumentParser(prog="executive")
    doctor.register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["doctor", *argv])
    rc = args.func(args)
    lines = capsys.readouterr().out.splitlines()
    assert all(line.strip() for line in lines)  # one non-empty line per item
    return rc, lines


@pytest.fixture
def standin_dir(tmp_path_factory):
    return shared_standin(tmp_path_factory, "usb")


@pytest.fixture
def standin(standin_dir):
    s = Standin(standin_dir, "usb")
    s.reset()
    yield s
    s.reset()


def test_reports_the_sdk_and_every_arm(standin_dir, standin, capsys):
    standin.set_device_count(2)
    rc, lines = _run(["--sdk-path", str(standin_dir)], capsys)
    assert rc == 0
    assert lines[0] == (
        f"kinova sdk (usb): found {standin_dir / 'Kinova.API.USBCommandLayerUbuntu.so'} "
        f"(comm layer {standin_dir / 'USBCommLayerUbuntu.so'})"
    )
    assert lines[1] == "kinova arm: serial STANDIN-0001, model JACO2 j2n6s200, firmware 6.2.5"
    assert lines[2] == "kinova arm: serial STANDIN-0002, model JACO2 j2n6s200, firmware 6.2.5"
    assert lines[3].startswith("realsense: ") and len(lines) >= 4
    # Enumerating only: nothing took control of the arm, and the API was closed.
    assert standin.call_sequence() == ["InitAPI", "RefresDevicesList", "GetDevices", "CloseAPI"]


def test_no_arm(standin_dir, standin, capsys):
    standin.set_device_count(0)
    rc, lines = _run(["--sdk-path", str(standin_dir)], capsys)
    assert rc == 0 and lines[1] == "kinova arms: none found (no Kinova arm found)"


def test_sdk_not_found_lists_where_it_looked(tmp_path, capsys):
    rc, lines = _run(["--sdk-path", str(tmp_path / "none")], capsys)
    assert rc == 0
    assert lines[0].startswith("kinova sdk (usb): not found; looked in: ")
    assert str(tmp_path / "none" / "Kinova.API.USBCommandLayerUbuntu.so") in lines[0]
    assert lines[1] == "kinova arms: not checked (no SDK)"


def test_sdk_from_the_environment(standin_dir, standin, monkeypatch, capsys):
    monkeypatch.setenv("KINOVA_SDK_PATH", str(standin_dir))
    rc, lines = _run([], capsys)
    assert rc == 0 and lines[0].startswith("kinova sdk (usb): found ") and lines[1].startswith("kinova arm: serial")


def test_sdk_error_is_a_line_not_a_crash(standin_dir, standin, capsys):
    standin.set_error("GetDevices", 1007)
    rc, lines = _run(["--sdk-path", str(standin_dir)], capsys)
    assert rc == 0 and lines[1].startswith("kinova arms: error: GetDevices: USB connection problem")


def test_config_gives_the_sdk_path_and_bad_config_is_reported(tmp_path, standin_dir, standin, capsys):
    good = tmp_path / "hardware.json"
    good.write_text(json.dumps({"kinova": {"sdk_path": str(standin_dir)}, "realsense": {"calibration_path": "c.json"}}))
    rc, lines = _run(["--config", str(good)], capsys)
    assert rc == 0 and lines[0] == f"config: {good}: ok" and lines[1].startswith("kinova sdk (usb): found")

    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"kinova": {"connection": "wifi"}, "realsense": {"calibration_path": "c.json"}}))
    rc, lines = _run(["--config", str(bad), "--sdk-path", str(tmp_path / "none")], capsys)
    assert rc == 0
    assert lines[0].startswith(f"config: error: {bad}: field 'kinova.connection'")
    assert lines[1].startswith("kinova sdk (usb): not found")


def test_realsense_devices_one_line_each(tmp_path):
    cameras = [
        RealSenseDeviceInfo("Intel RealSense D435", "123456789012", "5.16.0.1", "3.2"),
        RealSenseDeviceInfo("Intel RealSense D415", "987654321098", "5.15.1.0", "2.1"),
    ]
    lines = doctor.diagnose(sdk_path=str(tmp_path), list_realsense=lambda: cameras)
    assert lines[-2:] == [
        "realsense: Intel RealSense D435, serial 123456789012, firmware 5.16.0.1, usb 3.2",
        "realsense: Intel RealSense D415, serial 987654321098, firmware 5.15.1.0, usb 2.1",
    ]
    assert doctor.diagnose(sdk_path=str(tmp_path), list_realsense=lambda: [])[-1] == "realsense: no devices found"

    def broken():
        raise RuntimeError("libusb: no permission")

    assert doctor.diagnose(sdk_path=str(tmp_path), list_realsense=broken)[-1] == (
        "realsense: error: RuntimeError: libusb: no permission"
    )
