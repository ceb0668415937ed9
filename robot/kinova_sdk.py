"""ctypes bindings of Kinova's JACO SDK (Gen2) command layer: struct layouts, enums, error codes, loading.

The SDK is two shared libraries: a *command layer* (`Kinova.API.USBCommandLayerUbuntu.so`, or the Ethernet
one whose symbols carry an `Ethernet_` prefix) and the *comm layer* it opens by bare name when `InitAPI`
runs (`USBCommLayerUbuntu.so`). Loading the comm layer first with RTLD_GLOBAL lets that bare-name lookup
find the copy already in the process, so the SDK folder need not be on LD_LIBRARY_PATH.

Every function returns an `int`: 1 is NO_ERROR, anything else is mapped to a named `KinovaError` subclass
by `raise_for_code`. C++ references are pointers at the ABI level; structs passed by value
(`SetActiveDevice`, `Send*Trajectory`) are passed by value through ctypes.

Units at this boundary are Kinova's: degrees, degrees per second, finger units 0 (open) … ~6800 (closed).
The driver (`robot.kinova_gen2`) converts to radians.
"""

from __future__ import annotations

import ctypes
import os
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path

# ----------------------------------------------------------------------------------------------------------
# Struct layouts (KinovaTypes.h / Kinova.API.*CommLayerUbuntu.h). Every field is 4 bytes: no padding.


class AngularInfo(ctypes.Structure):
    _fields_ = [(f"Actuator{i}", ctypes.c_float) for i in range(1, 8)]


class CartesianInfo(ctypes.Structure):
    _fields_ = [(name, ctypes.c_float) for name in ("X", "Y", "Z", "ThetaX", "ThetaY", "ThetaZ")]


class FingersPosition(ctypes.Structure):
    _fields_ = [("Finger1", ctypes.c_float), ("Finger2", ctypes.c_float), ("Finger3", ctypes.c_float)]


class AngularPosition(ctypes.Structure):
    _fields_ = [("Actuators", AngularInfo), ("Fingers", FingersPosition)]


class CartesianPosition(ctypes.Structure):
    _fields_ = [("Coordinates", CartesianInfo), ("Fingers", FingersPosition)]


class Limitation(ctypes.Structure):
    _fields_ = [
        (f"{kind}Parameter{i}", ctypes.c_float) for kind in ("speed", "force", "acceleration") for i in (1, 2, 3)
    ]


class UserPosition(ctypes.Structure):
    _fields_ = [
        ("Type", ctypes.c_int),  # POSITION_TYPE
        ("Delay", ctypes.c_float),
        ("CartesianPosition", CartesianInfo),
        ("Actuators", AngularInfo),
        ("HandMode", ctypes.c_int),  # HAND_MODE
        ("Fingers", FingersPosition),
    ]


class TrajectoryPoint(ctypes.Structure):
    _fields_ = [
        ("Position", UserPosition),
        ("LimitationsActive", ctypes.c_int),
        ("SynchroType", ctypes.c_int),
        ("Limitations", Limitation),
    ]


class TrajectoryFIFO(ctypes.Structure):
    _fields_ = [("TrajectoryCount", ctypes.c_uint), ("UsedPercentage", ctypes.c_float), ("MaxSize", ctypes.c_uint)]


class SensorsInfo(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_float)
        for name in (
            "Voltage",
            "Current",
            "AccelerationX",
            "AccelerationY",
            "AccelerationZ",
            *(f"ActuatorTemp{i}" for i in range(1, 8)),
            *(f"FingerTemp{i}" for i in range(1, 4)),
        )
    ]


class QuickStatus(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_ubyte)
        for name in (
            "Finger1Status",
            "Finger2Status",
            "Finger3Status",
            "RetractType",  # byte 3
            "RetractComplexity",
            "ControlEnableStatus",
            "ControlActiveModule",
            "ControlFrameType",
            "CartesianFaultState",
            "ForceControlStatus",
            "CurrentLimitationStatus",
            "RobotType",  # byte 11
            "RobotEdition",
            "TorqueSensorsStatus",
        )
    ]


SERIAL_LENGTH = 20
MAX_KINOVA_DEVICE = 20
API_VERSION_COUNT = 3


class KinovaDevice(ctypes.Structure):
    _fields_ = [
        ("SerialNumber", ctypes.c_char * SERIAL_LENGTH),
        ("Model", ctypes.c_char * SERIAL_LENGTH),
        ("VersionMajor", ctypes.c_int),
        ("VersionMinor", ctypes.c_int),
        ("VersionRelease", ctypes.c_int),
        ("DeviceType", ctypes.c_int),
        ("DeviceID", ctypes.c_int),
    ]

    @property
    def serial(self) -> str:
        return self.SerialNumber.decode("ascii", "replace")

    @property
    def model(self) -> str:
        return self.Model.decode("ascii", "replace")

    @property
    def version(self) -> str:
        return f"{self.VersionMajor}.{self.VersionMinor}.{self.VersionRelease}"


class EthernetCommConfig(ctypes.Structure):
    """`InitEthernetAPI`'s argument. Uses `unsigned long`, so unlike the others it has natural padding."""

    _fields_ = [
        ("localIpAddress", ctypes.c_ulong),
        ("subnetMask", ctypes.c_ulong),
        ("robotIpAddress", ctypes.c_ulong),
        ("localCmdport", ctypes.c_ushort),
        ("localBcastPort", ctypes.c_ushort),
        ("robotPort", ctypes.c_ushort),
        ("rxTimeOutInMs", ctypes.c_ulong),
    ]


STRUCT_SIZES: dict[type[ctypes.Structure], int] = {
    AngularInfo: 28,
    CartesianInfo: 24,
    FingersPosition: 12,
    AngularPosition: 40,
    CartesianPosition: 36,
    Limitation: 36,
    UserPosition: 76,
    TrajectoryPoint: 120,
    TrajectoryFIFO: 12,
    SensorsInfo: 60,
    QuickStatus: 14,
    KinovaDevice: 60,
    # 3 longs, 3 shorts padded to a long boundary, 1 long.
    EthernetCommConfig: 40 if ctypes.sizeof(ctypes.c_ulong) == 8 else 20,
}


def _check_struct_sizes() -> None:
    # Not `assert`: these must hold even under `python -O`; a wrong layout corrupts memory in the SDK.
    for struct, size in STRUCT_SIZES.items():
        if ctypes.sizeof(struct) != size:
            raise ImportError(f"{struct.__name__} is {ctypes.sizeof(struct)} bytes, the JACO SDK expects {size}")


_check_struct_sizes()

# ----------------------------------------------------------------------------------------------------------
# Enums.


class PositionType(IntEnum):
    NOMOVEMENT_POSITION = 0
    CARTESIAN_POSITION = 1
    ANGULAR_POSITION = 2
    RETRACTED = 3
    PREDEFINED1 = 4
    PREDEFINED2 = 5
    PREDEFINED3 = 6
    CARTESIAN_VELOCITY = 7
    ANGULAR_VELOCITY = 8
    PREDEFINED4 = 9
    PREDEFINED5 = 10
    ANY_TRAJECTORY = 11
    TIME_DELAY = 12


class HandMode(IntEnum):
    HAND_NOMOVEMENT = 0
    POSITION_MODE = 1
    VELOCITY_MODE = 2


class RetractType(IntEnum):
    NORMAL_TO_READY = 0
    READY_STANDBY = 1  # homed
    READY_TO_RETRACT = 2
    RETRACT_STANDBY = 3
    RETRACT_TO_READY = 4
    NORMAL_STANDBY = 5
    NOT_INITIALIZED = 6


NO_ERROR = 1

# ----------------------------------------------------------------------------------------------------------
# Errors: every return code of the SDK headers, by name, each mapped to an exception class.


class KinovaError(RuntimeError):
    """A Kinova SDK call failed. `code` is the SDK's return code (0 when not from a return code)."""

    def __init__(self, message: str, code: int = 0, function: str = "") -> None:
        super().__init__(message)
        self.code = code
        self.function = function


class KinovaLibraryNotFoundError(KinovaError):
    """The SDK shared libraries are not where configuration, KINOVA_SDK_PATH or the defaults point."""

    def __init__(self, message: str, searched: Sequence[str]) -> None:
        super().__init__(message)
        self.searched = list(searched)


class KinovaLibraryLoadError(KinovaError):
    """A library file exists but cannot be loaded (missing libusb/libudev, wrong architecture, missing symbol)."""


class KinovaNoDeviceError(KinovaError):
    """No Kinova arm found (1015), or not the one asked for."""


class KinovaNotInitializedError(KinovaError):
    """The API or the feature used was not initialised (1010, 2101)."""


class KinovaConnectionError(KinovaError):
    """USB/Ethernet communication with the arm failed."""


class KinovaTimeoutError(KinovaError):
    """The arm did not answer in time, or a motion did not finish in time."""


class KinovaCommandRejectedError(KinovaError):
    """The arm refused the command (NACK) or could not complete it."""


class KinovaInvalidParameterError(KinovaError):
    """The SDK rejected a parameter."""


class KinovaCommLayerError(KinovaError):
    """The command layer could not load or use its comm layer (2001–2015, 2102)."""


class KinovaFileError(KinovaError):
    """Firmware/file operations failed (5001–5003)."""


class KinovaUnknownError(KinovaError):
    """The SDK reported an unknown error (666) or a code this binding does not know."""


@dataclass(frozen=True)
class ErrorCode:
    code: int
    name: str
    description: str
    exception: type[KinovaError]


_CODES: list[ErrorCode] = [
    ErrorCode(666, "UNKNOWN_ERROR", "unknown error", KinovaUnknownError),
    # Comm layer (Kinova.API.*CommLayerUbuntu.h).
    ErrorCode(1001, "ERROR_LOAD_USB_LIBRARY", "unable to load the USB library (libusb-1.0)", KinovaConnectionError),
    ErrorCode(1002, "ERROR_OPEN_METHOD", "unable to access the USB open method", KinovaConnectionError),
    ErrorCode(1003, "ERROR_WRITE_METHOD", "unable to access the USB write method", KinovaConnectionError),
    ErrorCode(1004, "ERROR_READ_METHOD", "unable to access the USB read method", KinovaConnectionError),
    ErrorCode(1005, "ERROR_READ_INT_METHOD", "unable to access the USB read-int method", KinovaConnectionError),
    ErrorCode(1006, "ERROR_FREE_LIBRARY", "unable to free the USB library", KinovaConnectionError),
    ErrorCode(1007, "ERROR_JACO_CONNECTION", "USB connection problem between the arm and the computer",
              KinovaConnectionError),
    ErrorCode(1008, "ERROR_CLAIM_INTERFACE", "unable to claim the USB interface (permissions? udev rule?)",
              KinovaConnectionError),
    ErrorCode(1009, "ERROR_UNKNOWN_DEVICE", "unknown type of device", KinovaNoDeviceError),
    ErrorCode(1010, "ERROR_NOT_INITIALIZED", "the functionality used has not been initialised",
              KinovaNotInitializedError),
    ErrorCode(1011, "ERROR_LIBUSB_NO_DEVICE", "the USB library cannot find the arm", KinovaNoDeviceError),
    ErrorCode(1012, "ERROR_LIBUSB_BUSY", "the USB library is busy", KinovaConnectionError),
    ErrorCode(1013, "ERROR_LIBUSB_NOT_SUPPORTED", "not supported by the installed USB library", KinovaConnectionError),
    ErrorCode(1014, "ERROR_SENDPACKET_UNKNOWN", "unknown error while sending a packet", KinovaConnectionError),
    ErrorCode(1015, "ERROR_NO_DEVICE_FOUND", "no Kinova arm found", KinovaNoDeviceError),
    ErrorCode(1016, "ERROR_OPERATION_INCOMPLETED", "the operation was not entirely completed",
              KinovaCommandRejectedError),
    ErrorCode(1017, "ERROR_RS485_INVALID_HANDLE", "invalid RS-485 handle", KinovaConnectionError),
    ErrorCode(1018, "ERROR_RS485_IO_PENDING", "RS-485 I/O still pending", KinovaConnectionError),
    ErrorCode(1019, "ERROR_RS485_NOT_ENOUGH_MEMORY", "not enough memory for the RS-485 operation",
              KinovaConnectionError),
    ErrorCode(1020, "ERROR_RS485_TIMEOUT", "RS-485 operation timed out", KinovaTimeoutError),
    ErrorCode(1021, "ERROR_FUNCTION_NOT_ACCESSIBLE", "function not available in the current context",
              KinovaCommandRejectedError),
    ErrorCode(1022, "ERROR_COMM_TIMEOUT", "the arm did not answer in time", KinovaTimeoutError),
    # Command layer (Kinova.API.*CommandLayerUbuntu.h).
    ErrorCode(2001, "ERROR_INIT_API", "error while initialising the API", KinovaCommLayerError),
    ErrorCode(2002, "ERROR_LOAD_COMM_DLL", "the command layer could not load its comm layer (USBCommLayerUbuntu.so)",
              KinovaCommLayerError),
    ErrorCode(2003, "JACO_NACK_FIRST", "the arm refused the first packet", KinovaCommandRejectedError),
    ErrorCode(2004, "JACO_COMM_FAILED", "communication with the arm failed", KinovaConnectionError),
    ErrorCode(2005, "JACO_NACK_NORMAL", "the arm refused a packet", KinovaCommandRejectedError),
    ErrorCode(2006, "ERROR_INIT_COMM_METHOD", "unable to initialise the comm layer", KinovaCommLayerError),
    ErrorCode(2007, "ERROR_CLOSE_METHOD", "comm layer has no Close()", KinovaCommLayerError),
    ErrorCode(2008, "ERROR_GET_DEVICE_COUNT_METHOD", "comm layer has no GetDeviceCount()", KinovaCommLayerError),
    ErrorCode(2009, "ERROR_SEND_PACKET_METHOD", "comm layer has no SendPacket()", KinovaCommLayerError),
    ErrorCode(2010, "ERROR_SET_ACTIVE_DEVICE_METHOD", "comm layer has no SetActiveDevice()", KinovaCommLayerError),
    ErrorCode(2011, "ERROR_GET_DEVICES_LIST_METHOD", "comm layer has no GetDeviceList()", KinovaCommLayerError),
    ErrorCode(2012, "ERROR_SEMAPHORE_FAILED", "unable to initialise the system semaphore", KinovaCommLayerError),
    ErrorCode(2013, "ERROR_SCAN_FOR_NEW_DEVICE", "comm layer has no ScanForNewDevice()", KinovaCommLayerError),
    ErrorCode(2014, "ERROR_GET_ACTIVE_DEVICE_METHOD", "comm layer has no GetActiveDevice()", KinovaCommLayerError),
    ErrorCode(2015, "ERROR_OPEN_RS485_ACTIVATE", "comm layer has no OpenRS485_Activate()", KinovaCommLayerError),
    ErrorCode(2100, "ERROR_INVALID_PARAM", "a parameter is not valid", KinovaInvalidParameterError),
    ErrorCode(2101, "ERROR_API_NOT_INITIALIZED", "the API is not initialised (InitAPI not called or failed)",
              KinovaNotInitializedError),
    ErrorCode(2102, "ERROR_INIT_DATA_STRUCTURES_METHOD", "comm layer has no InitDataStructure()",
              KinovaCommLayerError),
    # KinovaTypes.h.
    ErrorCode(5001, "ERROR_UNKNOWFILE", "file does not exist or is corrupted", KinovaFileError),
    ErrorCode(5002, "ERROR_MEMORY", "out of memory", KinovaFileError),
    ErrorCode(5003, "ERROR_FILEREADING", "cannot read the file", KinovaFileError),
    ErrorCode(9999, "ERROR_NACK_RECEIVED", "the arm answered NACK to the command", KinovaCommandRejectedError),
]
ERROR_CODES: dict[int, ErrorCode] = {e.code: e for e in _CODES}


def error_for_code(code: int, function: str = "") -> KinovaError:
    """The exception for an SDK return code (never NO_ERROR): class and message from the table."""
    entry = ERROR_CODES.get(code)
    where = f"{function}: " if function else ""
    if entry is None:
        return KinovaUnknownError(f"{where}unknown Kinova SDK error code {code}", code, function)
    return entry.exception(f"{where}{entry.description} (Kinova SDK error {code} {entry.name})", code, function)


def raise_for_code(code: int, function: str = "") -> None:
    if code != NO_ERROR:
        raise error_for_code(code, function)


# ----------------------------------------------------------------------------------------------------------
# Finding and loading the libraries.

ENV_VAR = "KINOVA_SDK_PATH"
CONNECTIONS = ("usb", "ethernet")

# First name is what Kinova's JACO SDK installer ships; the others are kinova-ros' copies of the same files.
COMMAND_LAYER_NAMES = {
    "usb": ("Kinova.API.USBCommandLayerUbuntu.so", "USBCommandLayerUbuntu.so"),
    "ethernet": ("Kinova.API.EthCommandLayerUbuntu.so", "EthCommandLayerUbuntu.so"),
}
COMM_LAYER_NAMES = {
    "usb": ("USBCommLayerUbuntu.so", "Kinova.API.CommLayerUbuntu.so"),
    "ethernet": ("EthCommLayerUbuntu.so", "Kinova.API.EthCommLayerUbuntu.so"),
}
DEFAULT_SDK_DIRS = (
    "/opt/JACO-SDK/API",
    "/opt/JACO2SDK/API",
    "/opt/kinova/JACO-SDK/API",
    "/usr/local/lib",
    "/usr/lib",
)


@dataclass(frozen=True)
class LibraryPaths:
    command_layer: Path
    comm_layer: Path
    searched: tuple[str, ...] = field(default=(), compare=False)


def _candidate_dirs(sdk_path: str | os.PathLike | None) -> tuple[list[Path], str]:
    """Folders to search and where they came from. Explicit beats implicit: no silent fallback."""
    if sdk_path is not None and str(sdk_path) != "":
        return [Path(sdk_path)], "the configured sdk_path"
    env = os.environ.get(ENV_VAR, "")
    if env:
        return [Path(p) for p in env.split(os.pathsep) if p], f"${ENV_VAR}"
    return [Path(d) for d in DEFAULT_SDK_DIRS], "the default install folders"


def find_libraries(connection: str = "usb", sdk_path: str | os.PathLike | None = None) -> LibraryPaths:
    """Locate the command and comm layer for `connection` ("usb" or "ethernet").

    `sdk_path` (from configuration) may be the folder holding both libraries or the command layer file
    itself; without it `KINOVA_SDK_PATH` (folders separated by ':') is used, then the default install
    folders. Raises `KinovaLibraryNotFoundError` listing every path looked at.
    """
    if connection not in CONNECTIONS:
        raise ValueError(f"connection must be one of {CONNECTIONS}, got {connection!r}")
    dirs, origin = _candidate_dirs(sdk_path)
    searched: list[str] = []
    for base in dirs:
        if base.is_file():
            command_candidates, folder = [base], base.parent
        else:
            command_candidates, folder = [base / n for n in COMMAND_LAYER_NAMES[connection]], base
        for command in command_candidates:
            searched.append(str(command))
            if not command.is_file():
                continue
            for comm_name in COMM_LAYER_NAMES[connection]:
                comm = folder / comm_name
                searched.append(str(comm))
                if comm.is_file():
                    return LibraryPaths(command, comm, tuple(searched))
    raise KinovaLibraryNotFoundError(
        f"Kinova JACO SDK ({connection}) not found via {origin}; looked for: {', '.join(searched)}. "
        f"Set kinova.sdk_path in the hardware config or {ENV_VAR} to the folder holding "
        f"{COMMAND_LAYER_NAMES[connection][0]} and {COMM_LAYER_NAMES[connection][0]}.",
        searched,
    )


_P = ctypes.POINTER
# Un-prefixed name → argtypes; the Ethernet library exports the same functions as Ethernet_<name>.
_SIGNATURES: dict[str, list] = {
    "InitAPI": [],
    "CloseAPI": [],
    "RefresDevicesList": [],
    "GetDevices": [_P(KinovaDevice), _P(ctypes.c_int)],
    "SetActiveDevice": [KinovaDevice],
    "GetAPIVersion": [_P(ctypes.c_int)],
    "StartControlAPI": [],
    "StopControlAPI": [],
    "SetAngularControl": [],
    "SetCartesianControl": [],
    "EraseAllTrajectories": [],
    "MoveHome": [],
    "InitFingers": [],
    "SendBasicTrajectory": [TrajectoryPoint],
    "SendAdvanceTrajectory": [TrajectoryPoint],
    "GetAngularPosition": [_P(AngularPosition)],
    "GetAngularVelocity": [_P(AngularPosition)],
    "GetAngularCommand": [_P(AngularPosition)],
    "GetCartesianPosition": [_P(CartesianPosition)],
    "GetGlobalTrajectoryInfo": [_P(TrajectoryFIFO)],
    "GetSensorsInfo": [_P(SensorsInfo)],
    "GetQuickStatus": [_P(QuickStatus)],
}
_ETHERNET_ONLY = {"InitEthernetAPI": [_P(EthernetCommConfig)]}


class KinovaSDK:
    """The loaded command layer with typed calls. Every call holds `lock`: the SDK is not thread-safe.

    Use `load_sdk` to build one. Methods raise the mapped `KinovaError` on any return code but NO_ERROR.
    """

    def __init__(self, command: ctypes.CDLL, comm: ctypes.CDLL, paths: LibraryPaths, connection: str) -> None:
        self.paths = paths
        self.connection = connection
        self.lock = threading.RLock()
        self._comm = comm  # kept referenced: the command layer resolved its symbols in it
        self._lib = command
        prefix = "Ethernet_" if connection == "ethernet" else ""
        signatures = dict(_SIGNATURES)
        if connection == "ethernet":
            signatures.update(_ETHERNET_ONLY)
        self._functions: dict[str, ctypes._CFuncPtr] = {}
        for name, argtypes in signatures.items():
            symbol = prefix + name
            try:
                fn = getattr(command, symbol)
            except AttributeError:
                raise KinovaLibraryLoadError(
                    f"{paths.command_layer}: has no symbol {symbol}; not a JACO SDK {connection} command layer?"
                ) from None
            fn.argtypes = argtypes
            fn.restype = ctypes.c_int
            self._functions[name] = fn

    # -- raw access ------------------------------------------------------------------------------------
    def call(self, name: str, *args) -> int:
        """Call an SDK function by its un-prefixed name and return its raw result."""
        with self.lock:
            return int(self._functions[name](*args))

    def check(self, name: str, *args) -> None:
        raise_for_code(self.call(name, *args), name)

    # -- lifecycle -------------------------------------------------------------------------------------
    def init_api(self, ethernet: EthernetCommConfig | None = None) -> None:
        if self.connection == "ethernet":
            if ethernet is None:
                raise ValueError("the Ethernet command layer needs an EthernetCommConfig")
            self.check("InitEthernetAPI", ctypes.byref(ethernet))
        else:
            self.check("InitAPI")

    def close_api(self) -> None:
        self.check("CloseAPI")

    def refresh_devices_list(self) -> None:
        self.check("RefresDevicesList")

    def get_devices(self) -> list[KinovaDevice]:
        """The arms on the bus. GetDevices returns the count and reports its error through `result`."""
        devices = (KinovaDevice * MAX_KINOVA_DEVICE)()
        result = ctypes.c_int(NO_ERROR)
        with self.lock:
            count = int(self._functions["GetDevices"](devices, ctypes.byref(result)))
        if result.value != NO_ERROR:
            if count == 0 and result.value in (1010, 1015):  # how the SDK says "no arm on the bus"
                code, name = result.value, ERROR_CODES[result.value].name
                message = f"GetDevices: no Kinova arm found (Kinova SDK error {code} {name})"
                raise KinovaNoDeviceError(message, code, "GetDevices")
            raise error_for_code(result.value, "GetDevices")
        if not 0 <= count <= MAX_KINOVA_DEVICE:
            raise KinovaUnknownError(f"GetDevices: implausible device count {count}", 0, "GetDevices")
        return [KinovaDevice.from_buffer_copy(devices[i]) for i in range(count)]

    def set_active_device(self, device: KinovaDevice) -> None:
        self.check("SetActiveDevice", device)

    def api_version(self) -> tuple[int, int, int]:
        v = (ctypes.c_int * API_VERSION_COUNT)()
        self.check("GetAPIVersion", v)
        return (v[0], v[1], v[2])

    # -- control ---------------------------------------------------------------------------------------
    def start_control(self) -> None:
        self.check("StartControlAPI")

    def stop_control(self) -> None:
        self.check("StopControlAPI")

    def set_angular_control(self) -> None:
        self.check("SetAngularControl")

    def erase_all_trajectories(self) -> None:
        self.check("EraseAllTrajectories")

    def move_home(self) -> None:
        self.check("MoveHome")

    def init_fingers(self) -> None:
        self.check("InitFingers")

    def send_basic_trajectory(self, point: TrajectoryPoint) -> None:
        self.check("SendBasicTrajectory", point)

    def send_advance_trajectory(self, point: TrajectoryPoint) -> None:
        self.check("SendAdvanceTrajectory", point)

    # -- state -----------------------------------------------------------------------------------------
    def _get(self, name: str, struct_type: type[ctypes.Structure]) -> ctypes.Structure:
        out = struct_type()
        self.check(name, ctypes.byref(out))
        return out

    def angular_position(self) -> AngularPosition:
        """Joint angles (deg, not wrapped to [0, 360)) and finger positions (finger units)."""
        return self._get("GetAngularPosition", AngularPosition)

    def angular_velocity(self) -> AngularPosition:
        """Raw joint velocities as the firmware reports them: half the true deg/s (see kinova_gen2)."""
        return self._get("GetAngularVelocity", AngularPosition)

    def angular_command(self) -> AngularPosition:
        return self._get("GetAngularCommand", AngularPosition)

    def cartesian_position(self) -> CartesianPosition:
        return self._get("GetCartesianPosition", CartesianPosition)

    def trajectory_fifo(self) -> TrajectoryFIFO:
        return self._get("GetGlobalTrajectoryInfo", TrajectoryFIFO)

    def sensors_info(self) -> SensorsInfo:
        return self._get("GetSensorsInfo", SensorsInfo)

    def quick_status(self) -> QuickStatus:
        return self._get("GetQuickStatus", QuickStatus)


def load_sdk(connection: str = "usb", sdk_path: str | os.PathLike | None = None) -> KinovaSDK:
    """Find and load the SDK: the comm layer first with RTLD_GLOBAL, then the command layer."""
    paths = find_libraries(connection, sdk_path)
    mode = os.RTLD_NOW | os.RTLD_GLOBAL
    libs = []
    for path in (paths.comm_layer, paths.command_layer):
        try:
            libs.append(ctypes.CDLL(str(path), mode=mode))
        except OSError as e:
            raise KinovaLibraryLoadError(
                f"{path}: cannot be loaded ({e}); the JACO SDK needs libusb-1.0 and libudev installed"
            ) from None
    comm, command = libs
    return KinovaSDK(command, comm, paths, connection)


def ip_to_sdk(address: str) -> int:
    """An IPv4 dotted quad as `inet_addr` returns it (network byte order in a host integer)."""
    import socket
    import struct

    return struct.unpack("=I", socket.inet_aton(address))[0]


def point_with_angles(
    position_type: PositionType, angles: Sequence[float], fingers: Sequence[float] | None = None,
    hand_mode: HandMode = HandMode.HAND_NOMOVEMENT,
) -> TrajectoryPoint:
    """A zeroed TrajectoryPoint of `position_type` carrying joint values (deg or deg/s) and finger values."""
    point = TrajectoryPoint()
    point.Position.Type = int(position_type)
    for i, value in enumerate(angles):
        setattr(point.Position.Actuators, f"Actuator{i + 1}", float(value))
    point.Position.HandMode = int(hand_mode)
    if fingers is not None:
        for i, value in enumerate(fingers):
            setattr(point.Position.Fingers, f"Finger{i + 1}", float(value))
    return point


def actuator_values(info: AngularInfo, dof: int) -> list[float]:
    return [float(getattr(info, f"Actuator{i + 1}")) for i in range(dof)]


def finger_values(info: FingersPosition, count: int) -> list[float]:
    return [float(getattr(info, f"Finger{i + 1}")) for i in range(count)]
