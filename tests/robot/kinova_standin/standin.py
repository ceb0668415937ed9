"""Build the stand-in JACO SDK (standin.c) with gcc and drive its control panel from tests.

`build_standin(folder, connection)` compiles the comm layer and the command layer into `folder` under the
file names the real SDK uses, so `robot.kinova_sdk.load_sdk(connection, folder)` finds them. `Standin`
wraps the `Standin_*` functions (state, fault injection, the command log).
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from robot.kinova_sdk import COMM_LAYER_NAMES, COMMAND_LAYER_NAMES, EthernetCommConfig, TrajectoryPoint

SOURCE = Path(__file__).with_name("standin.c")


def build_standin(folder: Path, connection: str = "usb") -> Path:
    """Compile both layers into folder; returns folder. Skips the test when gcc is missing."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not found: the Kinova SDK stand-in cannot be compiled")
    folder.mkdir(parents=True, exist_ok=True)
    comm = folder / COMM_LAYER_NAMES[connection][0]
    command = folder / COMMAND_LAYER_NAMES[connection][0]
    flavour = ["-DSTANDIN_ETHERNET"] if connection == "ethernet" else []
    common = [gcc, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-fvisibility=hidden", *flavour]
    # The comm layer's soname is its bare file name: the command layer's dlopen(bare name) then finds the
    # copy the driver preloaded with RTLD_GLOBAL.
    _compile([*common, "-DSTANDIN_COMM_LAYER", f"-Wl,-soname,{comm.name}", "-o", str(comm), str(SOURCE)])
    # -Bsymbolic: the library's own calls never bind to a same-named symbol of another stand-in in the process.
    _compile([*common, "-Wl,-Bsymbolic", "-o", str(command), str(SOURCE), "-ldl", "-lpthread", "-lm"])
    return folder


def _compile(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"compiling the Kinova SDK stand-in failed: {' '.join(command)}\n{done.stderr}")


_BUILT: dict[str, Path] = {}


def shared_standin(tmp_path_factory, connection: str = "usb") -> Path:
    """One build per test session and flavour (gcc takes about a second), shared by the test modules."""
    if connection not in _BUILT:
        _BUILT[connection] = build_standin(tmp_path_factory.mktemp(f"kinova_standin_{connection}"), connection)
    return _BUILT[connection]


@dataclass
class LoggedCommand:
    t: float
    function: str
    point: TrajectoryPoint


class Standin:
    """The stand-in's control panel (same library handles as the driver: dlopen shares them)."""

    def __init__(self, folder: Path, connection: str = "usb") -> None:
        mode = ctypes.RTLD_GLOBAL
        self.comm = ctypes.CDLL(str(folder / COMM_LAYER_NAMES[connection][0]), mode=mode)
        self.lib = ctypes.CDLL(str(folder / COMMAND_LAYER_NAMES[connection][0]), mode=mode)
        L = self.lib
        L.Standin_SetError.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_int]
        L.Standin_SetDelay.argtypes = [ctypes.c_char_p, ctypes.c_int]
        L.Standin_CallCount.argtypes = [ctypes.c_char_p]
        L.Standin_CallCount.restype = ctypes.c_long
        for name in ("Standin_SetHomeSpeed", "Standin_SetFingerSpeed", "Standin_SetFingerObstacle"):
            getattr(L, name).argtypes = [ctypes.c_float]
        L.Standin_GetCommand.argtypes = [
            ctypes.c_int, ctypes.POINTER(ctypes.c_double), ctypes.c_char_p, ctypes.c_int,
            ctypes.POINTER(TrajectoryPoint),
        ]
        L.Standin_Now.restype = ctypes.c_double

    def reset(self, devices: int = 1) -> None:
        self.lib.Standin_Reset()
        self.comm.Standin_SetDeviceCount(devices)

    def set_device_count(self, n: int) -> None:
        self.comm.Standin_SetDeviceCount(n)

    def set_angles(self, deg) -> None:
        self.lib.Standin_SetAngles((ctypes.c_float * 6)(*deg))

    def angles(self) -> list[float]:
        out = (ctypes.c_float * 6)()
        self.lib.Standin_GetAngles(out)
        return list(out)

    def fingers(self) -> list[float]:
        out = (ctypes.c_float * 3)()
        self.lib.Standin_GetFingers(out)
        return list(out)

    def set_error(self, function: str, code: int, after_calls: int = 0) -> None:
        assert self.lib.Standin_SetError(function.encode(), code, after_calls), function

    def set_delay(self, function: str, ms: int) -> None:
        assert self.lib.Standin_SetDelay(function.encode(), ms), function

    def set_negative_speed_encoding(self, on: bool) -> None:
        self.lib.Standin_SetNegativeSpeedEncoding(int(on))

    def set_home_speed(self, deg_s: float) -> None:
        self.lib.Standin_SetHomeSpeed(deg_s)

    def set_finger_speed(self, units_s: float) -> None:
        self.lib.Standin_SetFingerSpeed(units_s)

    def set_finger_obstacle(self, units: float) -> None:
        self.lib.Standin_SetFingerObstacle(units)

    def call_count(self, function: str) -> int:
        return int(self.lib.Standin_CallCount(function.encode()))

    def call_sequence(self) -> list[str]:
        buf = ctypes.create_string_buffer(1 << 16)
        self.lib.Standin_CallSequence(buf, len(buf))
        return buf.value.decode().split()

    def commands(self) -> list[LoggedCommand]:
        out = []
        t = ctypes.c_double()
        name = ctypes.create_string_buffer(64)
        for i in range(self.lib.Standin_CommandCount()):
            point = TrajectoryPoint()
            self.lib.Standin_GetCommand(i, ctypes.byref(t), name, len(name), ctypes.byref(point))
            out.append(LoggedCommand(t.value, name.value.decode(), point))
        return out

    def fifo_count(self) -> int:
        return int(self.lib.Standin_FifoCount())

    def control_on(self) -> bool:
        return bool(self.lib.Standin_ControlOn())

    def active_serial(self) -> str:
        buf = ctypes.create_string_buffer(32)
        self.lib.Standin_ActiveSerial(buf, len(buf))
        return buf.value.decode()

    def ethernet_config(self) -> EthernetCommConfig:
        out = EthernetCommConfig()
        self.lib.Standin_EthernetConfig(ctypes.byref(out))
        return out

    def now(self) -> float:
        return float(self.lib.Standin_Now())
