"""GrRN training: AdamW, the paper's two-phase schedule, checkpoints every epoch, resume, DDP.

Schedule (paper §4.1's shape): epochs [0, phase1_epochs) train the detector with the adjacency
head frozen and no adjacency loss; the rest train the whole network at lr_phase2 (× 0.1 from
lr_drop_epoch). Param groups: backbone at lr_backbone, sampling offsets and reference points at
lr × lr_offsets_mult, the rest at lr; gradients clipped to clip_max_norm.

Determinism: the shuffle of epoch e is drawn from (seed, e); augmentation from (seed, e, index);
dropout from (seed, e, rank). Resuming at an epoch boundary therefore repeats exactly what an
uninterrupted run would have done.

Distributed: under `torchrun` (WORLD_SIZE > 1) each process takes every world-th sample of the
epoch's shuffle, gradients are averaged by DistributedDataParallel over gloo (CPU); rank 0 shows
progress and writes checkpoints and weights.

Run directly (what torchrun needs): `python -m perception.grrn.train --data DIR --out FILE.safetensors`.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, Subset
from tqdm import tqdm

from perception.grrn import weights as weights_io
from perception.grrn.config import GrrnConfig, config_names, get_config
from perception.grrn.data import TwinPiles, collate
from perception.grrn.grrn import GrRN, build
from perception.grrn.losses import GrrnLoss

CHECKPOINT_FORMAT = "grrn-checkpoint/1"


@dataclass
class TrainOptions:
    data: Path
    out: Path
    config: str = "twin-small"
    resume: bool = False
    init: Path | None = None  # start from these shipped weights (and continue their card's history)
    epochs: int | None = None
    batch_size: int | None = None
    workers: int = 0
    checkpoint_dir: Path | None = None
    threads: int | None = None
    overrides: dict = field(default_factory=dict)  # config fields to change (`--set key=value`)
    max_steps: int | None = None  # stop each epoch after this many steps (smoke tests)
    progress: bool = True
    device: str = "cpu"  # torch device to train on ("cuda", "cuda:1"); checkpoints and weights are written from the CPU

    def resolved_checkpoint_dir(self) -> Path:
        return self.checkpoint_dir or self.out.with_name(self.out.stem + "-checkpoints")


def parse_override(text: str) -> tuple[str, object]:
    """`key=value` with value parsed by the config field's type; errors name the field."""
    if "=" not in text:
        raise ValueError(f"--set {text!r}: expected KEY=VALUE")
    key, raw = text.split("=", 1)
    kinds = {f.name: f.type for f in fields(GrrnConfig)}
    if key not in kinds or key in ("name", "categories"):
        raise ValueError(
            f"--set {key}: not a settable GrRN config field (one of {sorted(set(kinds) - {'name', 'categories'})})"
        )
    kind = str(kinds[key])
    try:
        if kind == "bool":
            if raw.lower() not in ("true", "false", "1", "0"):
                raise ValueError(raw)
            return key, raw.lower() in ("true", "1")
        if kind == "int":
            return key, int(raw)
        if kind == "float":
            return key, float(raw)
        if kind.startswith("tuple"):
            return key, tuple(float(x) for x in raw.split(","))
        return key, raw
    except ValueError:
        raise ValueError(f"--set {key}={raw!r}: expected a {kind}") from None


def resolve_config(opts: TrainOptions) -> GrrnConfig:
    cfg = get_config(opts.config)
    changes = dict(opts.overrides)
    if opts.epochs is not None:
        changes["epochs"] = opts.epochs
        changes["phase1_epochs"] = min(changes.get("phase1_epochs", cfg.phase1_epochs), opts.epochs)
        if cfg.lr_drop_epoch and "lr_drop_epoch" not in changes:
            # The drop keeps its distance from the end: the last epoch(s) stay the low-rate ones.
            changes["lr_drop_epoch"] = max(0, opts.epochs - (cfg.epochs - cfg.lr_drop_epoch))
    if opts.batch_size is not None:
        changes["batch_size"] = opts.batch_size
    cfg = replace(cfg, **changes)
    cfg.validate(f"config {opts.config!r} with overrides {changes}")
    return cfg


def param_groups(model: GrRN, cfg: GrrnConfig) -> list[dict]:
    """AdamW groups; `lr_scale` multiplies each phase's base learning rate."""
    groups = {"backbone": [], "offsets": [], "rest": []}
    for name, p in model.named_parameters():
        if name.startswith("backbone."):
            groups["backbone"].append(p)
        elif "sampling_offsets" in name or "reference_points" in name:
            groups["offsets"].append(p)
        else:
            groups["rest"].append(p)
    scales = {"backbone": cfg.lr_backbone / cfg.lr, "offsets": cfg.lr_offsets_mult, "rest": 1.0}
    return [
        {"params": ps, "lr": cfg.lr * scales[k], "lr_scale": scales[k], "name": k} for k, ps in groups.items() if ps
    ]


def phase_of(cfg: GrrnConfig, epoch: int) -> int:
    return 1 if epoch < cfg.phase1_epochs else 2


def base_lr(cfg: GrrnConfig, epoch: int) -> float:
    lr = cfg.lr if phase_of(cfg, epoch) == 1 else cfg.lr_phase2
    if cfg.lr_drop_epoch and epoch >= cfg.lr_drop_epoch:
        lr *= 0.1
    return lr


def epoch_shard(n: int, seed: int, epoch: int, rank: int, world: int) -> list[int]:
    """This rank's sample indices for an epoch: a seeded shuffle, every world-th, equal lengths."""
    order = np.random.default_rng([seed, epoch]).permutation(n)
    per_rank = n // world if world > 1 else n
    return [int(i) for i in order[rank::world][:per_rank]]


def _seed_everything(cfg: GrrnConfig, epoch: int, rank: int) -> None:
    torch.manual_seed(int(np.random.SeedSequence([cfg.seed, epoch, rank]).generate_state(1)[0]))


def descend(
    loss: torch.Tensor, optimizer: torch.optim.Optimizer, params: list, clip_max_norm: float, where: str
) -> None:
    """One optimiser step down `loss`, the gradients of `params` clipped to clip_max_norm (0: not clipped).
    A loss that is not finite stops the run (FloatingPointError naming `where`) before any weight changes."""
    if not torch.isfinite(loss):
        raise FloatingPointError(f"GrRN loss is {loss.item()} at {where}")
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    if clip_max_norm > 0:
        torch.nn.utils.clip_grad_norm_(params, clip_max_norm)
    optimizer.step()


# --- checkpoints --------------------------------------------------------------------------


def _optimizer_tensors(opt: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict]:
    sd = opt.state_dict()
    tensors, scalars = {}, {}
    for pid, st in sd["state"].items():
        for k, v in st.items():
            if torch.is_tensor(v):
                tensors[f"state.{pid}.{k}"] = v
            else:
                scalars[f"{pid}.{k}"] = v
    groups = [{k: (list(v) if isinstance(v, tuple) else v) for k, v in g.items()} for g in sd["param_groups"]]
    return tensors, {"param_groups": groups, "scalars": scalars}


def _load_optimizer(opt: torch.optim.Optimizer, tensors: dict[str, torch.Tensor], meta: dict) -> None:
    state: dict[int, dict] = {}
    for key, v in tensors.items():
        _, pid, k = key.split(".", 2)
        state.setdefault(int(pid), {})[k] = v
    for key, v in meta.get("scalars", {}).items():
        pid, k = key.split(".", 1)
        state.setdefault(int(pid), {})[k] = v
    groups = [{k: (tuple(v) if k == "betas" else v) for k, v in g.items()} for g in meta["param_groups"]]
    opt.load_state_dict({"state": state, "param_groups": groups})


def save_checkpoint(ckpt_dir: Path, model: GrRN, opt: torch.optim.Optimizer, state: dict) -> Path:
    """epoch-NNNN/{model,optimizer}.safetensors + state.json, then `last.json` points at it."""
    ckpt_dir.mkdir(parents=True, exist_ok=True)
    name = f"epoch-{state['epoch']:04d}"
    target = ckpt_dir / name
    tmp = ckpt_dir / (name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    weights_io.save_tensors(model.state_dict(), tmp / "model.safetensors")
    tensors, meta = _optimizer_tensors(opt)
    weights_io.save_tensors(tensors, tmp / "optimizer.safetensors")
    (tmp / "state.json").write_text(json.dumps({**state, "optimizer": meta, "format": CHECKPOINT_FORMAT}, indent=1))
    shutil.rmtree(target, ignore_errors=True)
    os.replace(tmp, target)
    pointer = ckpt_dir / "last.json"
    pointer.with_suffix(".json.tmp").write_text(json.dumps({"checkpoint": name, "epoch": state["epoch"]}))
    os.replace(pointer.with_suffix(".json.tmp"), pointer)
    for old in ckpt_dir.glob("epoch-*"):
        if old.name != name:
            shutil.rmtree(old, ignore_errors=True)
    return target


# Fields that shape only the training, not the network: fine-tuning shipped weights (--init) may
# change them (a heavier class loss, a lower learning rate), so such a run goes on from the card.
FINE_TUNE_FIELDS = frozenset(
    {"lr", "lr_backbone", "lr_offsets_mult", "lr_phase2", "weight_decay", "clip_max_norm", "hflip", "jitter"}
    | {f"loss_{k}" for k in ("class", "bbox", "giou", "adj")}
    | {f"cost_{k}" for k in ("class", "bbox", "giou")}
)


def _check_same_config(
    saved_config: dict, cfg: GrrnConfig, what: str, may_change: frozenset[str] = frozenset()
) -> None:
    """The network must be the same; only the schedule's length (epochs, lr drop) and `may_change` may differ."""
    free = {"epochs", "lr_drop_epoch"} | may_change
    saved = {k: v for k, v in saved_config.items() if k not in free}
    now = {k: v for k, v in cfg.to_dict().items() if k not in free}
    if saved != now:
        diff = sorted(k for k in set(saved) | set(now) if saved.get(k) != now.get(k))
        raise weights_io.WeightsError(f"{what} another config (fields {diff})")


def load_checkpoint(ckpt_dir: Path, model: GrRN, opt: torch.optim.Optimizer, cfg: GrrnConfig) -> dict | None:
    """Restore model and optimizer from `last.json`; None if there is no checkpoint yet."""
    pointer = ckpt_dir / "last.json"
    if not pointer.is_file():
        return None
    try:
        target = ckpt_dir / json.loads(pointer.read_text())["checkpoint"]
        state = json.loads((target / "state.json").read_text())
    except (OSError, ValueError, KeyError) as e:
        raise weights_io.WeightsError(f"{pointer}: unreadable checkpoint ({e})") from e
    if state.get("format") != CHECKPOINT_FORMAT:
        raise weights_io.WeightsError(f"{target / 'state.json'}: field 'format' is not {CHECKPOINT_FORMAT!r}")
    _check_same_config(state["config"], cfg, f"{target / 'state.json'}: checkpoint was made with")
    model_state = weights_io.load_tensors(target / "model.safetensors")
    weights_io.check_state_dict(model, model_state, str(target / "model.safetensors"))
    model.load_state_dict(model_state)
    _load_optimizer(opt, weights_io.load_tensors(target / "optimizer.safetensors"), state["optimizer"])
    return state


def load_init_weights(path: Path, model: GrRN, cfg: GrrnConfig) -> dict:
    """Load shipped weights into `model` to go on training them; returns the training state their card
    records (epochs done, history, steps, seconds), so the schedule and the history continue. The optimizer
    starts afresh: a weights file holds no optimizer state (its checkpoints may be gone). Fields that shape
    only the training (FINE_TUNE_FIELDS: loss weights, matching costs, learning rates, augmentation) may differ."""
    card = weights_io.read_card(path)
    _check_same_config(card["config"], cfg, f"{weights_io.card_path(path)}: --init weights use", FINE_TUNE_FIELDS)
    state = weights_io.load_tensors(path)
    weights_io.check_state_dict(model, state, str(path))
    model.load_state_dict(state)
    training = card.get("training") or {}
    history = list(training.get("history") or [])
    done = int(history[-1]["epoch"]) if history else int(training.get("epochs", 0))
    return {
        "epoch": done - 1,
        "history": history,
        "train_seconds": float(training.get("train_seconds", 0.0)),
        "steps": int(training.get("steps", 0)),
    }


# --- the loop -----------------------------------------------------------------------------


def _dist_info() -> tuple[int, int]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("gloo")
    return (dist.get_rank(), dist.get_world_size()) if world > 1 else (0, 1)


def _reduce_means(sums: dict[str, float], steps: int, world: int) -> dict[str, float]:
    keys = sorted(sums)
    t = torch.tensor([sums[k] for k in keys] + [float(steps)], dtype=torch.float64)
    if world > 1:
        dist.all_reduce(t)
    return {k: float(t[i] / max(t[-1].item(), 1.0)) for i, k in enumerate(keys)}


def parameter_checksum(model: torch.nn.Module) -> float:
    with torch.no_grad():
        return float(sum(p.double().abs().sum() for p in model.parameters()))


def train(opts: TrainOptions) -> dict:
    """Train GrRN; returns the card of the weights written to opts.out."""
    if opts.threads:
        torch.set_num_threads(opts.threads)
    rank, world = _dist_info()
    try:
        return _train(opts, rank, world)
    finally:
        if world > 1 and dist.is_initialized():
            dist.destroy_process_group()


def _train(opts: TrainOptions, rank: int, world: int) -> dict:
    cfg = resolve_config(opts)
    dataset = TwinPiles(
        opts.data, (cfg.input_width, cfg.input_height), augment=True, hflip=cfg.hflip, jitter=cfg.jitter, seed=cfg.seed
    )
    cfg = cfg.with_categories(dataset.categories)
    torch.manual_seed(cfg.seed)  # the same initial weights on every rank (DDP also broadcasts them)
    device = torch.device(opts.device)
    # Built on the CPU (the same initial weights whatever the device), then moved before the optimizer sees them;
    # checkpoints load into the moved tensors, and the optimizer's state follows its parameters' device.
    model = build(cfg).to(device)
    criterion = GrrnLoss(cfg).to(device)
    optimizer = torch.optim.AdamW(param_groups(model, cfg), lr=cfg.lr, weight_decay=cfg.weight_decay)
    ckpt_dir = opts.resolved_checkpoint_dir()
    state = {"epoch": -1, "history": [], "train_seconds": 0.0, "steps": 0}
    if opts.resume:
        loaded = load_checkpoint(ckpt_dir, model, optimizer, cfg)
        if loaded is not None:
            state = {k: loaded[k] for k in state}
            if rank == 0:
                print(f"grrn-train: resumed from {ckpt_dir} after epoch {state['epoch'] + 1}", file=sys.stderr)
    elif (ckpt_dir / "last.json").exists():
        raise ValueError(f"{ckpt_dir}: holds a checkpoint already; pass --resume to continue it or remove the folder")
    if opts.init is not None and state["epoch"] < 0:  # a checkpoint of this run, once there is one, wins
        state = load_init_weights(Path(opts.init), model, cfg)
        if rank == 0:
            print(f"grrn-train: starting from {opts.init} after its epoch {state['epoch'] + 1}", file=sys.stderr)
    if world > 1:
        for p in model.parameters():  # every rank starts from rank 0's tensors
            dist.broadcast(p.data, 0)

    ddp, ddp_phase = None, None
    for epoch in range(state["epoch"] + 1, cfg.epochs):
        phase = phase_of(cfg, epoch)
        for p in model.adjacency_parameters():
            p.requires_grad_(phase == 2)
        for g in optimizer.param_groups:
            g["lr"] = base_lr(cfg, epoch) * g["lr_scale"]
        if world > 1 and ddp_phase != phase:
            # DDP fixes the set of trained parameters when it is built: rebuild it per phase.
            ddp, ddp_phase = DistributedDataParallel(model), phase
        net = ddp if world > 1 else model
        model.train()
        _seed_everything(cfg, epoch, rank)
        dataset.set_epoch(epoch)
        shard = epoch_shard(len(dataset), cfg.seed, epoch, rank, world)
        loader = DataLoader(
            Subset(dataset, shard),
            batch_size=cfg.batch_size,
            shuffle=False,
            collate_fn=collate,
            num_workers=opts.workers,
        )
        total_steps = len(loader) if opts.max_steps is None else min(len(loader), opts.max_steps)
        bar = tqdm(
            total=total_steps,
            desc=f"GrRN epoch {epoch + 1}/{cfg.epochs} phase {phase}",
            disable=not (opts.progress and rank == 0),
            mininterval=1.0 if sys.stderr.isatty() else 30.0,
            dynamic_ncols=True,
        )
        sums: dict[str, float] = {}
        steps = 0
        t0, cpu0 = time.time(), time.process_time()
        for images, targets in loader:
            if steps >= total_steps:
                break
            images, targets = images.to(device), [_to_device(t, device) for t in targets]
            outputs = net(images)
            losses = criterion(outputs, targets, with_adjacency=phase == 2)
            trained = [p for p in model.parameters() if p.requires_grad]
            descend(losses["loss"], optimizer, trained, cfg.clip_max_norm, f"epoch {epoch + 1}, step {steps + 1}")
            steps += 1
            for k in ("loss", "cls", "l1", "giou", "adj"):
                if k in losses:
                    sums[k] = sums.get(k, 0.0) + float(losses[k].detach())
            bar.set_postfix({k: f"{v / steps:.3f}" for k, v in sums.items()}, refresh=False)
            bar.update(1)
        bar.close()
        seconds = time.time() - t0
        cpu_per_step = (time.process_time() - cpu0) / max(steps, 1)  # this process's CPU: honest under load
        means = _reduce_means(sums, steps, world)
        state["epoch"] = epoch
        state["steps"] += steps
        state["train_seconds"] += seconds
        record = {
            "epoch": epoch + 1,
            "phase": phase,
            "lr": base_lr(cfg, epoch),
            "steps": steps,
            "seconds": round(seconds, 1),
            "seconds_per_step": round(seconds / max(steps, 1), 3),
            "cpu_seconds_per_step": round(cpu_per_step, 3),
            **{k: round(v, 5) for k, v in means.items()},
        }
        state["history"].append(record)
        if rank == 0:
            print("grrn-train " + json.dumps(record), file=sys.stderr, flush=True)
            save_checkpoint(
                ckpt_dir, model, optimizer, {**state, "config": cfg.to_dict(), "options": _options_json(opts, world)}
            )
        if world > 1:
            dist.barrier()

    print(
        f"grrn-train rank {rank}/{world}: parameter checksum {parameter_checksum(model):.6f}",
        file=sys.stderr,
        flush=True,
    )
    card = {}
    if rank == 0:
        history = state["history"]
        card = weights_io.save(
            model,
            opts.out,
            {
                "data": {
                    "path": str(Path(opts.data).resolve()),
                    "split": dataset.index.split,
                    "seed": dataset.index.seed,
                    "scenes": len(dataset),
                    "objects": list(dataset.index.objects),
                    # The dataset's totals; its per-scene table stays in the dataset (it would fill the card).
                    "extra": {k: v for k, v in dataset.index.extra.items() if k != "per_scene"},
                },
                "training": {
                    "epochs": cfg.epochs,
                    "phase1_epochs": cfg.phase1_epochs,
                    "batch_size_per_process": cfg.batch_size,
                    "processes": world,
                    "steps": state["steps"],
                    "train_seconds": round(state["train_seconds"], 1),
                    "seconds_per_step": round(state["train_seconds"] / max(state["steps"], 1), 3),
                    "torch_threads": torch.get_num_threads(),
                    "device": opts.device,
                    "final": history[-1] if history else {},
                    "history": history,
                },
            },
        )
        print(f"grrn-train: wrote {opts.out} and {weights_io.card_path(opts.out)}", file=sys.stderr)
    return card


def _to_device(target: dict, device: torch.device) -> dict:
    """A target's tensors on `device`; its other fields (scene id, size) as they are."""
    return {k: v.to(device) if torch.is_tensor(v) else v for k, v in target.items()}


def _options_json(opts: TrainOptions, world: int) -> dict:
    return {
        "data": str(opts.data),
        "out": str(opts.out),
        "config": opts.config,
        "batch_size": opts.batch_size,
        "workers": opts.workers,
        "world_size": world,
        "overrides": {k: (list(v) if isinstance(v, tuple) else v) for k, v in opts.overrides.items()},
    }


# --- command line (shared with `executive train grrn`) -------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", required=True, type=Path, help="twin dataset folder (with index.json)")
    p.add_argument("--config", default="twin-small", choices=config_names(), help="network config (default twin-small)")
    p.add_argument(
        "--out", required=True, type=Path, help="weights file to write (.safetensors; the card goes beside it)"
    )
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint if there is one")
    p.add_argument(
        "--init",
        type=Path,
        help="start from these weights (e.g. the shipped ones; fresh optimizer) and continue their card's epochs",
    )
    p.add_argument("--epochs", type=int, help="total epochs (default: the config's)")
    p.add_argument("--batch-size", type=int, help="images per step and process (default: the config's)")
    p.add_argument("--workers", type=int, default=0, help="data-loading worker processes (default 0)")
    p.add_argument("--checkpoint-dir", type=Path, help="where checkpoints go (default: beside --out)")
    p.add_argument("--threads", type=int, help="torch CPU threads per process")
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="change a config field"
    )
    p.add_argument("--max-steps", type=int, help="stop every epoch after this many steps (smoke tests)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--device", default="cpu", help="torch device to train on: cpu (default), cuda, cuda:N")


def options_from_args(args: argparse.Namespace) -> TrainOptions:
    """Checked options; bad values raise ValueError naming the option."""
    if not (Path(args.data) / "index.json").is_file():
        raise ValueError(f"--data {args.data}: no index.json there (expected a twin dataset folder)")
    if Path(args.out).suffix != ".safetensors":
        raise ValueError(f"--out {args.out}: expected a file name ending in .safetensors")
    for name in ("epochs", "batch_size", "max_steps", "threads"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise ValueError(f"--{name.replace('_', '-')} {v}: expected a positive integer")
    if args.workers < 0:
        raise ValueError(f"--workers {args.workers}: expected 0 or more")
    if args.init is not None and not Path(args.init).is_file():
        raise ValueError(f"--init {args.init}: weights file is missing")
    check_device(args.device)
    return TrainOptions(
        data=Path(args.data),
        out=Path(args.out),
        config=args.config,
        resume=args.resume,
        init=args.init,
        epochs=args.epochs,
        batch_size=args.batch_size,
        workers=args.workers,
        checkpoint_dir=args.checkpoint_dir,
        threads=args.threads,
        overrides=dict(parse_override(s) for s in args.overrides),
        max_steps=args.max_steps,
        progress=not args.no_progress,
        device=args.device,
    )


def check_device(name: str) -> None:
    """ValueError naming --device unless torch can train on `name` here."""
    try:
        device = torch.device(name)
    except (RuntimeError, ValueError) as e:
        raise ValueError(f"--device {name}: not a torch device (expected cpu, cuda or cuda:N)") from e
    if device.type not in ("cpu", "cuda"):
        raise ValueError(f"--device {name}: expected cpu, cuda or cuda:N")
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise ValueError(f"--device {name}: this torch ({torch.__version__}) sees no CUDA device")
        if device.index is not None and device.index >= torch.cuda.device_count():
            raise ValueError(f"--device {name}: only {torch.cuda.device_count()} CUDA device(s) here")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m perception.grrn.train", description="Train GrRN on a twin dataset."
    )
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        train(options_from_args(args))
    except ValueError as e:  # bad input: data, weights, options (WeightsError and dataset errors included)
        print(f"grrn-train: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
