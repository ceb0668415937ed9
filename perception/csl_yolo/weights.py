"""Shipped weights and training checkpoints as `.safetensors` (never pickle).

Weights: the tensors of the (unfused) model plus metadata {"format", "config"}; a JSON card
next to the file (`FILE.json` for `FILE.safetensors`) repeats the config and adds the training
data, seeds, metrics and git revision. The file alone is enough to rebuild the model.

Checkpoints (for --resume): model, EMA model and Adam state tensors in one safetensors file,
with epoch, step, optimizer param groups and the training arguments as JSON metadata.

Every failure to load names the file and what was wrong (ValueError).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from safetensors import safe_open
from safetensors.torch import save_file

from perception.csl_yolo.model import CslYolo, CslYoloConfig

FORMAT = "csl-yolo/1"
DEFAULT_WEIGHTS = Path(__file__).resolve().parent.parent / "weights" / "csl-yolo-twin.safetensors"
CHECKPOINT_FORMAT = "csl-yolo-checkpoint/1"


def card_path(weights_path: str | Path) -> Path:
    return Path(weights_path).with_suffix(".json")


def _tensors(module: torch.nn.Module, prefix: str = "") -> dict[str, torch.Tensor]:
    return {prefix + k: v.detach().contiguous().clone() for k, v in module.state_dict().items()}


def _read(path: Path, expected_format: str) -> tuple[dict[str, torch.Tensor], dict[str, str]]:
    if not path.is_file():
        raise ValueError(f"{path}: no such weights file")
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = f.metadata() or {}
            tensors = {k: f.get_tensor(k) for k in f.keys()}
    except Exception as e:  # safetensors raises its own error types for truncated or garbage files
        raise ValueError(f"{path}: not a readable safetensors file ({type(e).__name__}: {e})") from None
    if meta.get("format") != expected_format:
        raise ValueError(f"{path}: metadata 'format' is {meta.get('format')!r}, expected {expected_format!r}")
    return tensors, meta


def _config(path: Path, meta: dict[str, str]) -> CslYoloConfig:
    try:
        return CslYoloConfig.from_dict(json.loads(meta["config"]))
    except KeyError:
        raise ValueError(f"{path}: metadata has no 'config'") from None
    except (ValueError, TypeError) as e:
        raise ValueError(f"{path}: metadata 'config' is invalid ({e})") from None


def _load_state(path: Path, module: torch.nn.Module, tensors: dict[str, torch.Tensor], what: str) -> None:
    expected = module.state_dict()
    missing = sorted(set(expected) - set(tensors))
    unexpected = sorted(set(tensors) - set(expected))
    wrong = sorted(k for k in set(expected) & set(tensors) if expected[k].shape != tensors[k].shape)
    if missing or unexpected or wrong:
        parts = []
        if missing:
            parts.append(f"missing {len(missing)} tensors (e.g. {missing[0]})")
        if unexpected:
            parts.append(f"{len(unexpected)} unexpected tensors (e.g. {unexpected[0]})")
        if wrong:
            k = wrong[0]
            parts.append(f"{len(wrong)} shape mismatches (e.g. {k}: file {tuple(tensors[k].shape)}, "
                         f"model {tuple(expected[k].shape)})")
        raise ValueError(f"{path}: {what} does not match its config: " + "; ".join(parts))
    module.load_state_dict(tensors, strict=True)


def save_weights(path: str | Path, model: CslYolo, card: dict | None = None) -> Path:
    """Write `path` (.safetensors) and its JSON card; returns the card path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    config = model.config.to_dict()
    save_file(_tensors(model), str(path), metadata={"format": FORMAT, "config": json.dumps(config)})
    full = {"model": "csl-yolo", "format": FORMAT, "weights": path.name, "config": config, **(card or {})}
    cp = card_path(path)
    cp.write_text(json.dumps(full, indent=1, sort_keys=True) + "\n")
    return cp


def load_weights(path: str | Path) -> tuple[CslYolo, dict]:
    """(model in eval mode, card). The card is the JSON next to the file, or the file's metadata
    when there is none."""
    path = Path(path)
    tensors, meta = _read(path, FORMAT)
    config = _config(path, meta)
    model = CslYolo(config)
    _load_state(path, model, tensors, "the weights")
    model.eval()
    cp = card_path(path)
    if cp.is_file():
        try:
            card = json.loads(cp.read_text())
        except ValueError as e:
            raise ValueError(f"{cp}: the weights card is not JSON ({e})") from None
    else:
        card = {"model": "csl-yolo", "format": FORMAT, "config": config.to_dict()}
    return model, card


def save_checkpoint(path: str | Path, model: CslYolo, ema: CslYolo, optimizer: torch.optim.Optimizer,
                    state: dict) -> None:
    """Everything needed to resume: weights, EMA weights, Adam moments, and `state` (JSON-able)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tensors = {**_tensors(model, "model."), **_tensors(ema, "ema.")}
    opt = optimizer.state_dict()
    for idx, st in opt["state"].items():
        for key, value in st.items():
            t = value if torch.is_tensor(value) else torch.tensor(value)
            tensors[f"opt.{idx}.{key}"] = t.detach().contiguous().clone()
    meta = {
        "format": CHECKPOINT_FORMAT,
        "config": json.dumps(model.config.to_dict()),
        "param_groups": json.dumps(opt["param_groups"]),
        "state": json.dumps(state),
    }
    tmp = path.with_name(path.name + ".tmp")
    save_file(tensors, str(tmp), metadata=meta)
    tmp.replace(path)  # a killed run never leaves a half-written checkpoint behind


def load_checkpoint(path: str | Path, model: CslYolo, ema: CslYolo, optimizer: torch.optim.Optimizer) -> dict:
    """Restore model, EMA and optimizer in place; returns the saved `state` dict."""
    path = Path(path)
    tensors, meta = _read(path, CHECKPOINT_FORMAT)
    config = _config(path, meta)
    if config.to_dict() != model.config.to_dict():
        raise ValueError(
            f"{path}: checkpoint config {config.to_dict()} differs from this run's {model.config.to_dict()}"
        )
    _load_state(path, model, {k[6:]: v for k, v in tensors.items() if k.startswith("model.")}, "the model")
    _load_state(path, ema, {k[4:]: v for k, v in tensors.items() if k.startswith("ema.")}, "the EMA model")
    try:
        groups = json.loads(meta["param_groups"])
        state = json.loads(meta["state"])
    except (KeyError, ValueError) as e:
        raise ValueError(f"{path}: checkpoint metadata is incomplete ({e})") from None
    opt_state: dict[int, dict] = {}
    for k, v in tensors.items():
        if k.startswith("opt."):
            _, idx, key = k.split(".", 2)
            opt_state.setdefault(int(idx), {})[key] = v
    try:
        optimizer.load_state_dict({"state": opt_state, "param_groups": groups})
    except (ValueError, KeyError) as e:
        raise ValueError(f"{path}: optimizer state does not fit this model ({e})") from None
    return state


def checkpoint_config(path: str | Path) -> CslYoloConfig:
    """The model config stored in a checkpoint (to rebuild the model before resuming)."""
    path = Path(path)
    _, meta = _read(path, CHECKPOINT_FORMAT)
    return _config(path, meta)


def record_metrics(weights_path: str | Path, key: str, metrics: dict) -> Path:
    """Store `metrics` under card["metrics"][key] (e.g. the split name) in the weights' JSON card."""
    cp = card_path(weights_path)
    try:
        card = json.loads(cp.read_text()) if cp.is_file() else {"model": "csl-yolo", "format": FORMAT}
    except ValueError as e:
        raise ValueError(f"{cp}: the weights card is not JSON ({e})") from None
    card.setdefault("metrics", {})[key] = metrics
    cp.write_text(json.dumps(card, indent=1, sort_keys=True) + "\n")
    return cp
