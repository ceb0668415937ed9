"""Motion and workspace limits, loaded from the one configuration file robot/config/limits.json.

Joint position limits are not here: they are the URDF's (robot/kinematics.py reads them). A bad file
raises `LimitsError` whose message names the file and the field and says what was expected.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEFAULT_LIMITS = Path(__file__).resolve().parent / "config" / "limits.json"


class LimitsError(ValueError):
    """The limits file is missing, not JSON, or a field is absent or of the wrong kind."""


@dataclass(frozen=True)
class Limits:
    """Per-joint arrays have one value per joint, in `joint_names` order. Units: m, rad, s."""

    joint_names: tuple[str, ...]
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray
    workspace_min: np.ndarray
    workspace_max: np.ndarray
    min_ee_height: float
    min_fingertip_height: float
    min_wrist_height: float
    max_start_discontinuity: float
    max_velocity_jump: float
    sample_rate_hz: float
    max_line_deviation: float

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def sample_period(self) -> float:
        return 1.0 / self.sample_rate_hz


def load_limits(path: str | Path = DEFAULT_LIMITS) -> Limits:
    """Read and check the limits file; raises LimitsError naming the field at fault."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as e:
        raise LimitsError(f"{path}: cannot read the limits file: {e.strerror or e}") from e
    except json.JSONDecodeError as e:
        raise LimitsError(f"{path}: line {e.lineno}: not valid JSON: {e.msg}") from e
    if not isinstance(data, dict):
        raise LimitsError(f"{path}: expected a JSON object of limit fields")
    return limits_from_dict(data, source=str(path))


def limits_from_dict(data: dict, source: str = "limits") -> Limits:
    """Build Limits from a parsed mapping (what load_limits reads); `source` names it in errors."""

    def field(name: str):
        if name not in data:
            raise LimitsError(f"{source}: missing field '{name}'")
        return data[name]

    def number(name: str, positive: bool = False) -> float:
        v = field(name)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise LimitsError(f"{source}: field '{name}' must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise LimitsError(f"{source}: field '{name}' must be > 0, got {v!r}")
        return float(v)

    def vector(name: str, n: int, positive: bool = False) -> np.ndarray:
        v = field(name)
        ok = isinstance(v, list) and len(v) == n and all(
            not isinstance(x, bool) and isinstance(x, int | float) and math.isfinite(x) for x in v)
        if not ok:
            raise LimitsError(f"{source}: field '{name}' must be a list of {n} finite numbers, got {v!r}")
        arr = np.array(v, dtype=float)
        if positive and np.any(arr <= 0):
            raise LimitsError(f"{source}: field '{name}' must hold numbers > 0, got {v!r}")
        return arr

    names = field("joint_names")
    if not (isinstance(names, list) and names and all(isinstance(x, str) and x for x in names)):
        raise LimitsError(f"{source}: field 'joint_names' must be a non-empty list of joint names, got {names!r}")
    if len(set(names)) != len(names):
        raise LimitsError(f"{source}: field 'joint_names' has duplicates: {names!r}")
    n = len(names)
    wmin, wmax = vector("workspace_min_m", 3), vector("workspace_max_m", 3)
    if np.any(wmin >= wmax):
        raise LimitsError(f"{source}: field 'workspace_min_m' must be below 'workspace_max_m' on every axis")
    return Limits(
        joint_names=tuple(names),
        max_velocity=vector("max_velocity_rad_s", n, positive=True),
        max_acceleration=vector("max_acceleration_rad_s2", n, positive=True),
        max_jerk=vector("max_jerk_rad_s3", n, positive=True),
        workspace_min=wmin,
        workspace_max=wmax,
        min_ee_height=number("min_ee_height_m"),
        min_fingertip_height=number("min_fingertip_height_m"),
        min_wrist_height=number("min_wrist_height_m"),
        max_start_discontinuity=number("max_start_discontinuity_rad", positive=True),
        max_velocity_jump=number("max_velocity_jump_rad_s", positive=True),
        sample_rate_hz=number("sample_rate_hz", positive=True),
        max_line_deviation=number("max_line_deviation_m", positive=True),
    )
