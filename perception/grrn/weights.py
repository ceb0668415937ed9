"""GrRN weights on disk: `NAME.safetensors` (tensors only) and the card `NAME.json` beside it.

The card says what the tensors are: the config that rebuilds the network, the training data
(path, split, seed, size), training time and settings, metrics, the git revision and the
file's SHA-256. Loading reads tensors with safetensors (never unpickles) and checks file, card
and config against each other; any disagreement is a `WeightsError` naming the file and what
does not match.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import subprocess
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from perception.grrn.config import GrrnConfig
from perception.grrn.grrn import GrRN, build

CARD_FORMAT = "grrn-card/1"
# The shipped weights (issue 6): trained with the twin-small config on twin piles.
DEFAULT_WEIGHTS = Path(__file__).resolve().parent.parent / "weights" / "grrn-twin-small.safetensors"


class WeightsError(ValueError):
    """A weights file or its card is missing, unreadable, or does not match the network."""


def card_path(weights_path: str | Path) -> Path:
    return Path(weights_path).with_suffix(".json")


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def git_revision() -> str:
    """The checkout's commit (with "-dirty" if it has changes), or "unknown" outside git."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return rev + ("-dirty" if dirty else "")


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def save_tensors(state: dict[str, torch.Tensor], path: str | Path, metadata: dict[str, str] | None = None) -> None:
    """Write tensors atomically (a killed process never leaves a half-written file in place)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    save_file({k: v.detach().contiguous().cpu() for k, v in state.items()}, str(tmp), metadata=metadata)
    os.replace(tmp, path)


def load_tensors(path: str | Path) -> dict[str, torch.Tensor]:
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f"{path}: weights file is missing")
    try:
        return load_file(str(path))
    except (SafetensorError, OSError, ValueError) as e:
        raise WeightsError(f"{path}: not a readable safetensors file ({e})") from e


def save(model: GrRN, path: str | Path, card: dict | None = None) -> dict:
    """Write the model's tensors and its card; returns the card written."""
    path = Path(path)
    cfg = model.cfg
    save_tensors(model.state_dict(), path, metadata={"format": CARD_FORMAT, "config": cfg.name})
    full = {
        "format": CARD_FORMAT,
        "model": "GrRN",
        "weights": path.name,
        "sha256": sha256_of(path),
        "config": cfg.to_dict(),
        "git_revision": git_revision(),
        "torch": torch.__version__,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "data": {},
        "training": {},
        "metrics": {},
    }
    full.update({k: v for k, v in (card or {}).items() if k not in ("format", "weights", "sha256", "config")})
    _atomic_write_text(card_path(path), json.dumps(full, indent=1, sort_keys=True) + "\n")
    return full


def read_card(weights_path: str | Path) -> dict:
    path = card_path(weights_path)
    if not path.is_file():
        raise WeightsError(f"{path}: the card of {Path(weights_path).name} is missing")
    try:
        card = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise WeightsError(f"{path}: not a JSON card ({e})") from e
    if not isinstance(card, dict) or card.get("format") != CARD_FORMAT:
        got = card.get("format") if isinstance(card, dict) else type(card).__name__
        raise WeightsError(f"{path}: field 'format' is {got!r}, expected {CARD_FORMAT!r}")
    if not isinstance(card.get("config"), dict):
        raise WeightsError(f"{path}: field 'config' is missing")
    return card


def update_card(weights_path: str | Path, **fields: dict) -> dict:
    """Replace top-level card fields (e.g. metrics=…) without touching the tensors."""
    card = read_card(weights_path)
    card.update(fields)
    _atomic_write_text(card_path(weights_path), json.dumps(card, indent=1, sort_keys=True) + "\n")
    return card


def check_state_dict(model: torch.nn.Module, state: dict[str, torch.Tensor], source: str) -> None:
    """Raise a WeightsError listing the tensors that are missing, unexpected or of another shape."""
    expected = model.state_dict()
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    shapes = [
        f"'{k}' is {tuple(state[k].shape)} in the file, {tuple(v.shape)} in the model"
        for k, v in expected.items()
        if k in state and tuple(state[k].shape) != tuple(v.shape)
    ]
    problems = []
    if shapes:
        problems.append(f"{len(shapes)} tensor(s) of another shape: " + "; ".join(shapes[:3]))
    if missing:
        problems.append(f"{len(missing)} missing: " + ", ".join(missing[:3]))
    if unexpected:
        problems.append(f"{len(unexpected)} unexpected: " + ", ".join(unexpected[:3]))
    if problems:
        raise WeightsError(f"{source}: does not match the network — " + " | ".join(problems))


def load(path: str | Path) -> tuple[GrRN, dict]:
    """The network (eval mode) and card of a weights file; a `WeightsError` names any mismatch."""
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f"{path}: weights file is missing")
    card = read_card(path)
    cpath = card_path(path)
    try:
        cfg = GrrnConfig.from_dict(card["config"], source=f"{cpath} field 'config'")
    except ValueError as e:
        raise WeightsError(str(e)) from e
    if cfg.num_classes < 1:
        raise WeightsError(f"{cpath}: field 'config.categories' is empty")
    recorded = card.get("sha256")
    if recorded and recorded != (actual := sha256_of(path)):
        raise WeightsError(
            f"{path}: SHA-256 {actual[:12]}… does not match the card {cpath.name} ({str(recorded)[:12]}…): "
            "the card belongs to another file"
        )
    state = load_tensors(path)
    model = build(cfg)
    check_state_dict(model, state, f"{path} (config {cfg.name!r} from {cpath.name})")
    model.load_state_dict(state, strict=True)
    model.eval()
    return model, card
