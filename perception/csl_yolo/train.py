"""Training CSL-YOLO (paper §4.3): Adam at lr 1e-4 with a linear warm-up, then cosine decay,
mosaic off, flips and rotations (perception.csl_yolo.data), an EMA of the weights (YOLOv5's),
a checkpoint per epoch, `resume`, and DDP when started under `torchrun` (gloo on CPU).

    python -m perception.csl_yolo.train --data DIR --out FILE.safetensors [...]
    torchrun --nproc_per_node 2 -m perception.csl_yolo.train --data DIR --out FILE.safetensors

(`executive train csl-yolo` runs the same function.) Every random choice derives from --seed:
weight init, the per-epoch shuffle and each item's augmentation, so a resumed run replays the
same batches as an uninterrupted one.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from copy import deepcopy
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from torch import nn
from torch.utils.data import DataLoader

from perception.csl_yolo.anchors import best_possible_recall, fit_anchors
from perception.csl_yolo.data import Augment, GraspDataset, collate
from perception.csl_yolo.loss import CslYoloLoss, LossWeights
from perception.csl_yolo.model import CslYolo, CslYoloConfig
from perception.csl_yolo.options import TrainArgs, add_arguments, args_from_namespace
from perception.csl_yolo.weights import checkpoint_config, load_checkpoint, load_weights, save_checkpoint, save_weights


class ModelEMA:
    """Exponential moving average of the weights (YOLOv5): decay ramps up as 0.9999·(1 − e^(−n/2000))."""

    def __init__(self, model: nn.Module, decay: float = 0.9999, tau: float = 2000.0, updates: int = 0):
        self.ema = deepcopy(model).eval()
        self.decay, self.tau, self.updates = decay, tau, updates
        for p in self.ema.parameters():
            p.requires_grad_(False)

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        self.updates += 1
        d = self.decay * (1 - math.exp(-self.updates / self.tau))
        msd = model.state_dict()
        for k, v in self.ema.state_dict().items():
            if v.dtype.is_floating_point:
                v.mul_(d).add_(msd[k].detach(), alpha=1 - d)
            else:
                v.copy_(msd[k])


def _param_groups(model: nn.Module, weight_decay: float) -> list[dict]:
    """Weight decay on conv weights only, not on BN weights or biases (YOLOv5)."""
    decay, no_decay = [], []
    for module in model.modules():
        for name, p in module.named_parameters(recurse=False):
            (decay if name == "weight" and not isinstance(module, nn.BatchNorm2d) else no_decay).append(p)
    return [{"params": no_decay, "weight_decay": 0.0}, {"params": decay, "weight_decay": weight_decay}]


def lr_at(step: int, total: int, warmup: int, lr: float, lr_final: float) -> float:
    """Linear warm-up from 0, then cosine from lr to lr · lr_final."""
    if step < warmup:
        return lr * (step + 1) / warmup
    t = (step - warmup) / max(1, total - warmup)
    return lr * (lr_final + (1 - lr_final) * 0.5 * (1 + math.cos(math.pi * min(1.0, t))))


def _git_revision() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _epoch_batches(n: int, batch: int, epoch: int, seed: int, rank: int, world: int) -> list[list[int]]:
    """This process's batches: a seeded permutation, cut to a multiple of the world size and
    dealt round-robin, so every process runs the same number of steps."""
    perm = np.random.default_rng([seed, epoch, 7]).permutation(n)
    per_rank = max(1, n // world)
    mine = perm[: per_rank * world][rank::world] if n >= world else perm[np.arange(per_rank) % n]
    return [mine[i : i + batch].tolist() for i in range(0, len(mine), batch)]


def _distributed() -> tuple[int, int]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("gloo")
    return (dist.get_rank(), dist.get_world_size()) if world > 1 else (0, 1)


def _same_model(args: TrainArgs, config: CslYoloConfig, what: str) -> CslYoloConfig:
    mine = {"size": args.size, "img_size": args.img, "radius": float(args.radius), "window": args.window}
    theirs = {k: config.to_dict()[k] for k in mine}
    if mine != theirs:
        raise ValueError(f"{what} was trained with {theirs}, this run asks for {mine}")
    return config


def _model_config(args: TrainArgs, dataset: GraspDataset, ckpt: Path, log) -> CslYoloConfig:
    if args.resume and ckpt.is_file():
        return _same_model(args, checkpoint_config(ckpt), f"--resume: checkpoint {ckpt}")
    if args.init:
        # The anchors stay those the initial weights were trained with: refitting them would
        # re-scale every anchor's learned box regression.
        return _same_model(args, load_weights(args.init)[0].config, f"--init: {args.init}")
    config = CslYoloConfig(size=args.size, img_size=args.img, radius=float(args.radius), window=args.window)
    if args.anchors == "auto":
        wh = dataset.rectangle_sizes()
        config.anchors = fit_anchors(wh, seed=args.seed)
        log(f"anchors fitted to {len(wh)} rectangles: {np.round(config.anchors, 1).tolist()}, "
            f"best possible recall {best_possible_recall(wh, config.anchors):.3f}")
    return config


def train(args: TrainArgs) -> dict:
    """Train (or resume) and write the EMA weights to args.out after every epoch; returns a summary."""
    from tqdm import tqdm

    args.validate()
    rank, world = _distributed()

    def log(msg: str) -> None:
        if rank == 0:
            print(msg, file=sys.stderr, flush=True)

    torch.manual_seed(args.seed)
    dataset = GraspDataset(args.data, args.img, Augment() if args.augment else None, seed=args.seed)
    ckpt = args.checkpoint_path()
    config = _model_config(args, dataset, ckpt, log)
    model = CslYolo(config)
    ema = ModelEMA(model)
    optimizer = torch.optim.Adam(_param_groups(model, args.weight_decay), lr=args.lr, betas=(0.937, 0.999))
    start_epoch, step, history = 0, 0, []
    if args.resume and ckpt.is_file():
        state = load_checkpoint(ckpt, model, ema.ema, optimizer)
        start_epoch, step, history = state["epoch"], state["step"], state.get("history", [])
        ema.updates = state["ema_updates"]
        log(f"resumed from {ckpt}: {start_epoch} epochs, {step} steps done")
    else:
        if args.resume:
            log(f"--resume: no checkpoint at {ckpt} yet, starting fresh")
        if args.init:
            initial = load_weights(args.init)[0].state_dict()
            model.load_state_dict(initial)
            ema.ema.load_state_dict(initial)
            log(f"--init: starting from {args.init}")
    net: nn.Module = nn.parallel.DistributedDataParallel(model) if world > 1 else model
    loss_fn = CslYoloLoss(model.detect.anchors, model.detect.strides, args.img, args.radius, args.window,
                          LossWeights(box=args.box_weight, obj=args.obj_weight, angle=args.angle_weight))
    steps_per_epoch = len(_epoch_batches(len(dataset), args.batch, 0, args.seed, rank, world))
    total = args.epochs * steps_per_epoch
    warmup = min(max(round(args.warmup_epochs * steps_per_epoch), 1 if args.warmup_epochs else 0), total // 2)
    step_times: list[float] = []
    stopped = False
    for epoch in range(start_epoch, args.epochs):
        dataset.set_epoch(epoch)
        batches = _epoch_batches(len(dataset), args.batch, epoch, args.seed, rank, world)
        loader = DataLoader(dataset, batch_sampler=batches, collate_fn=collate, num_workers=args.workers)
        model.train()
        sums = {"loss": 0.0, "box": 0.0, "obj": 0.0, "angle": 0.0}
        bar = tqdm(loader, desc=f"epoch {epoch + 1}/{args.epochs}", disable=not (args.progress and rank == 0),
                   file=sys.stderr, dynamic_ncols=True)
        n_done = 0
        for imgs, targets in bar:
            t0 = time.perf_counter()
            lr = lr_at(step, total, warmup, args.lr, args.lr_final)
            for g in optimizer.param_groups:
                g["lr"] = lr
            loss, parts = loss_fn(net(imgs), targets)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 10.0)
            optimizer.step()
            ema.update(model)
            step += 1
            n_done += 1
            step_times.append(time.perf_counter() - t0)
            sums["loss"] += loss.item() / imgs.shape[0]
            for k in parts:
                sums[k] += parts[k]
            bar.set_postfix(loss=f"{sums['loss'] / n_done:.4f}", lr=f"{lr:.2e}")
            if args.max_steps and step >= args.max_steps:
                stopped = True
                break
        means = {k: v / max(1, n_done) for k, v in sums.items()}
        history.append({"epoch": epoch + 1, "steps": step, **means})
        log(f"epoch {epoch + 1}: " + ", ".join(f"{k} {v:.4f}" for k, v in means.items()))
        complete = n_done == len(batches)
        if rank == 0 and complete:  # a partial epoch (--max-steps) is not checkpointed
            state = {"epoch": epoch + 1, "step": step, "ema_updates": ema.updates, "history": history,
                     "args": asdict(args)}
            save_checkpoint(ckpt, model, ema.ema, optimizer, state)
        if rank == 0:
            card = {
                "training": {
                    "data": str(Path(args.data).resolve()),
                    "data_index": _dataset_summary(args.data),
                    "epochs_done": epoch + 1,
                    "steps": step,
                    "processes": world,
                    "args": asdict(args),
                    "history": history,
                },
                "git_revision": _git_revision(),
                "metrics": {},
            }
            save_weights(args.out, ema.ema, card)
        if world > 1:
            dist.barrier()
        if stopped:
            break
    median_step = float(np.median(step_times)) if step_times else None  # None: nothing left to train
    summary = {"epochs_done": history[-1]["epoch"] if history else start_epoch, "steps": step,
               "seconds_per_step": median_step, "steps_per_epoch": steps_per_epoch,
               "final": history[-1] if history else {}, "weights": args.out, "checkpoint": str(ckpt)}
    if world > 1:
        dist.destroy_process_group()
    return summary


def _dataset_summary(root: str) -> dict:
    try:
        d = json.loads((Path(root) / "index.json").read_text())
    except (OSError, ValueError):
        return {}
    return {k: d.get(k) for k in ("split", "seed", "objects", "categories")} | {"scenes": len(d.get("scenes", []))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m perception.csl_yolo.train", description=__doc__.splitlines()[0])
    add_arguments(parser)
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads per process (default 1)")
    ns = parser.parse_args(argv)
    torch.set_num_threads(max(1, ns.threads))
    try:
        summary = train(args_from_namespace(ns))
    except ValueError as e:
        print(f"{parser.prog}: error: {e}", file=sys.stderr)
        return 2
    if int(os.environ.get("RANK", "0")) == 0:
        print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
