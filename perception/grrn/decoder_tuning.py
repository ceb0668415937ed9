"""Fine-tune GrRN's decoder and heads on cached encoder features, the backbone and encoder frozen.

Why: on this machine's CPU a training step of 4 images costs about 1 s forward and backward, and the
backbone and encoder take about 85 % of it; the decoder, the class and box heads and the adjacency head
alone take 0.06 s. The shipped network under-fits (it misclassifies objects of its own training piles,
README), so with the encoder frozen its outputs for each training image, under `variants` draws of the
augmentation (flip, colour jitter), are computed once into a cache on disk, and the decoder and heads then
train many more steps in the same hours. What this cannot mend is what the frozen encoder's features lack.

    cache:  DIR/src.npy, DIR/memory.npy   (N·variants, tokens, hidden) float16: I_e and O_e per image
            DIR/targets.json              labels, boxes, adjacency per entry
            DIR/cache.json                what it was made from (weights sha256, data, variants, seed)

Determinism: variant v of image i is augmented as `TwinPiles` does in epoch v; the shuffle of tuning epoch
e is drawn from (seed, e). A cache is reused only when cache.json says it was made from the same weights,
data, variants and seed; an interrupted one is filled on from where it stopped (`filled` in progress.json).
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from perception.grrn import weights as weights_io
from perception.grrn.data import TwinPiles, load_index
from perception.grrn.grrn import GrRN, feature_shapes
from perception.grrn.losses import GrrnLoss
from perception.grrn.train import descend, load_checkpoint, save_checkpoint

CACHE_FORMAT = "grrn-feature-cache/1"
ENCODE_BATCH = 8  # images per encoder pass while caching (512, the flush interval, is a multiple)


def decoder_parameters(model: GrRN) -> list[torch.nn.Parameter]:
    """What the tuning trains: the decoder, its queries and reference points, the class, box and adjacency heads."""
    t = model.transformer
    modules = [t.decoder, t.query_embed, t.reference_points, model.class_embed, model.bbox_embed, model.adjacency_head]
    return [p for m in modules for p in m.parameters()]


def freeze_encoder(model: GrRN) -> list[torch.nn.Parameter]:
    """Every parameter but `decoder_parameters` stops taking gradients; returns the trained ones."""
    trained = decoder_parameters(model)
    ids = {id(p) for p in trained}
    for p in model.parameters():
        p.requires_grad_(id(p) in ids)
    return trained


@dataclass
class FeatureCache:
    src: np.ndarray  # (entries, tokens, hidden) float16, memory-mapped
    memory: np.ndarray
    targets: list[dict]
    spatial_shapes: list[tuple[int, int]]

    def __len__(self) -> int:
        return len(self.targets)

    def batch(self, rows: list[int]) -> tuple[dict, list[dict]]:
        """`GrRN.decode`'s input for these entries (float32) and their targets as tensors."""
        src = torch.from_numpy(np.stack([self.src[r] for r in rows]).astype(np.float32))
        memory = torch.from_numpy(np.stack([self.memory[r] for r in rows]).astype(np.float32))
        targets = [
            {
                "labels": torch.tensor(self.targets[r]["labels"], dtype=torch.int64),
                "boxes": torch.tensor(self.targets[r]["boxes"], dtype=torch.float32).reshape(-1, 4),
                "adjacency": torch.tensor(self.targets[r]["adjacency"], dtype=torch.float32).reshape(
                    len(self.targets[r]["labels"]), len(self.targets[r]["labels"])
                ),
            }
            for r in rows
        ]
        return {"src": src, "memory": memory, "spatial_shapes": self.spatial_shapes}, targets


def cache_meta(weights_path: Path, data: Path, scenes: int, variants: int, seed: int, model: GrRN) -> dict:
    return {
        "format": CACHE_FORMAT,
        "weights_sha256": weights_io.sha256_of(weights_path),
        "data": str(data.resolve()),
        "scenes": scenes,
        "variants": variants,
        "seed": seed,
        "hidden": model.cfg.hidden,
        "spatial_shapes": [list(s) for s in feature_shapes(model.cfg)],
    }


def build_cache(
    model: GrRN, weights_path: Path, data: Path, cache_dir: Path, variants: int, seed: int, progress: bool = True
) -> FeatureCache:
    """The encoder's outputs for every training image under `variants` augmentations (made or reused)."""
    cfg = model.cfg
    dataset = TwinPiles(
        data,
        (cfg.input_width, cfg.input_height),
        cfg.categories,
        augment=True,
        hflip=cfg.hflip,
        jitter=cfg.jitter,
        seed=seed,
    )
    n = len(dataset) * variants
    meta = cache_meta(weights_path, data, len(dataset), variants, seed, model)
    shapes = [tuple(s) for s in meta["spatial_shapes"]]
    tokens = sum(h * w for h, w in shapes)
    cache_dir.mkdir(parents=True, exist_ok=True)
    meta_path, progress_path = cache_dir / "cache.json", cache_dir / "progress.json"
    old = json.loads(meta_path.read_text()) if meta_path.is_file() else None
    filled = 0
    if old is not None and old != meta:
        raise ValueError(
            f"{meta_path}: the cache was made from other weights, data or augmentation "
            f"(fields {sorted(k for k in meta if old.get(k) != meta[k])}); use another --cache folder"
        )
    if old is not None and progress_path.is_file():
        filled = int(json.loads(progress_path.read_text())["filled"])
    shape = (n, tokens, cfg.hidden)
    if old is None:
        meta_path.write_text(json.dumps(meta, indent=1))
        mode = "w+"
    else:
        mode = "r+"
    src = np.lib.format.open_memmap(cache_dir / "src.npy", mode=mode, dtype=np.float16, shape=shape)
    memory = np.lib.format.open_memmap(cache_dir / "memory.npy", mode=mode, dtype=np.float16, shape=shape)
    targets_path = cache_dir / "targets.json"
    targets: list[dict] = json.loads(targets_path.read_text())[:filled] if filled else []
    model.eval()
    bar = tqdm(total=n, initial=filled, desc="GrRN feature cache", disable=not progress, mininterval=5.0)
    with torch.inference_mode():
        for first in range(filled, n, ENCODE_BATCH):
            entries = range(first, min(first + ENCODE_BATCH, n))
            samples = []
            for entry in entries:
                variant, i = divmod(entry, len(dataset))
                dataset.set_epoch(variant)
                samples.append((variant, *dataset[i]))
            encoded = model.encode(torch.stack([image for _, image, _ in samples]))
            src[first : entries.stop] = encoded["src"].numpy().astype(np.float16)
            memory[first : entries.stop] = encoded["memory"].numpy().astype(np.float16)
            for variant, _, target in samples:
                targets.append(
                    {
                        "scene_id": target["scene_id"],
                        "variant": variant,
                        "labels": target["labels"].tolist(),
                        "boxes": target["boxes"].tolist(),
                        "adjacency": target["adjacency"].tolist(),
                    }
                )
            bar.update(len(entries))
            if entries.stop % 512 == 0 or entries.stop == n:
                src.flush()
                memory.flush()
                targets_path.write_text(json.dumps(targets))
                progress_path.write_text(json.dumps({"filled": entries.stop}))
    bar.close()
    return FeatureCache(src, memory, targets, shapes)


@dataclass
class TuneOptions:
    init: Path  # the weights to tune (their encoder is what the cache holds)
    data: Path
    out: Path
    cache: Path
    variants: int = 4
    epochs: int = 10
    batch_size: int = 8
    lr: float = 1e-4
    final_lr_fraction: float = 0.01  # cosine from lr to lr × this over all steps
    seed: int = 0
    threads: int | None = None
    max_steps: int | None = None  # per epoch (smoke tests)
    progress: bool = True

    def schedule(self) -> dict:
        """What a resumed run must share with the one it resumes (the learning-rate curve spans all epochs)."""
        return {
            "init": str(self.init),
            "variants": self.variants,
            "epochs": self.epochs,
            "batch_size": self.batch_size,
            "lr": self.lr,
            "final_lr_fraction": self.final_lr_fraction,
            "seed": self.seed,
            "max_steps": self.max_steps,
        }

    @property
    def checkpoint_dir(self) -> Path:
        return self.out.with_name(self.out.stem + "-checkpoints")


def tune(opts: TuneOptions) -> dict:
    """Train the decoder and heads of `opts.init` on its cached encoder features; writes `opts.out` and its card."""
    if opts.threads:
        torch.set_num_threads(opts.threads)
    model, card = weights_io.load(opts.init)
    cfg = model.cfg
    cache = build_cache(model, opts.init, opts.data, opts.cache, opts.variants, opts.seed, opts.progress)
    torch.manual_seed(opts.seed)
    trained = freeze_encoder(model)
    optimizer = torch.optim.AdamW(trained, lr=opts.lr, weight_decay=cfg.weight_decay)
    criterion = GrrnLoss(cfg)
    steps_per_epoch = len(cache) // opts.batch_size
    if opts.max_steps is not None:
        steps_per_epoch = min(steps_per_epoch, opts.max_steps)
    if steps_per_epoch < 1:
        raise ValueError(f"{opts.cache}: {len(cache)} cached images, fewer than one batch of {opts.batch_size}")
    total = steps_per_epoch * opts.epochs
    state = {"epoch": -1, "history": [], "train_seconds": 0.0, "steps": 0}
    schedule = opts.schedule()
    loaded = load_checkpoint(opts.checkpoint_dir, model, optimizer, cfg)
    if loaded is not None:
        saved = loaded.get("schedule", {})
        if saved != schedule:
            changed = sorted(k for k in schedule if saved.get(k) != schedule[k])
            raise ValueError(
                f"{opts.checkpoint_dir}: its run had other options (fields {changed}); "
                "rerun it as it was, or write to another --out"
            )
        state = {k: loaded[k] for k in state}
        print(f"grrn-tune: resumed from {opts.checkpoint_dir} after epoch {state['epoch'] + 1}", file=sys.stderr)
    model.train()
    for epoch in range(state["epoch"] + 1, opts.epochs):
        order = np.random.default_rng([opts.seed, epoch]).permutation(len(cache))
        torch.manual_seed(int(np.random.SeedSequence([opts.seed, epoch]).generate_state(1)[0]))
        sums: dict[str, float] = {}
        bar = tqdm(
            total=steps_per_epoch,
            desc=f"GrRN decoder epoch {epoch + 1}/{opts.epochs}",
            disable=not opts.progress,
            mininterval=5.0,
        )
        t0 = time.time()
        for step in range(steps_per_epoch):
            done = epoch * steps_per_epoch + step
            lr = opts.lr * (
                opts.final_lr_fraction + (1 - opts.final_lr_fraction) * 0.5 * (1 + np.cos(np.pi * done / total))
            )
            for g in optimizer.param_groups:
                g["lr"] = lr
            encoded, targets = cache.batch(
                [int(r) for r in order[step * opts.batch_size : (step + 1) * opts.batch_size]]
            )
            losses = criterion(model.decode(encoded), targets, with_adjacency=True)
            descend(losses["loss"], optimizer, trained, cfg.clip_max_norm, f"tuning epoch {epoch + 1}, step {step + 1}")
            for k in ("loss", "cls", "l1", "giou", "adj"):
                sums[k] = sums.get(k, 0.0) + float(losses[k].detach())
            bar.set_postfix({k: f"{v / (step + 1):.3f}" for k, v in sums.items()}, refresh=False)
            bar.update(1)
        bar.close()
        seconds = time.time() - t0
        record = {
            "epoch": epoch + 1,
            "stage": "decoder",
            "lr": round(lr, 8),
            "steps": steps_per_epoch,
            "seconds": round(seconds, 1),
            **{k: round(v / steps_per_epoch, 5) for k, v in sums.items()},
        }
        state["epoch"], state["steps"] = epoch, state["steps"] + steps_per_epoch
        state["train_seconds"] += seconds
        state["history"].append(record)
        print("grrn-tune " + json.dumps(record), file=sys.stderr, flush=True)
        save_checkpoint(opts.checkpoint_dir, model, optimizer, {**state, "config": cfg.to_dict(), "schedule": schedule})

    training = dict(card.get("training") or {})
    training["decoder_tuning"] = {
        "from": {"weights": str(opts.init), "sha256": card.get("sha256")},
        "frozen": "backbone, level projections, encoder",
        "cache": {"variants": opts.variants, "seed": opts.seed, "entries": len(cache)},
        "epochs": opts.epochs,
        "batch_size": opts.batch_size,
        "lr": opts.lr,
        "final_lr_fraction": opts.final_lr_fraction,
        "steps": state["steps"],
        "train_seconds": round(state["train_seconds"], 1),
        "torch_threads": torch.get_num_threads(),
        "history": state["history"],
    }
    index = load_index(opts.data)
    data = {
        "path": str(opts.data.resolve()),
        "split": index.split,
        "seed": index.seed,
        "scenes": len(index.scene_ids),
        "objects": list(index.objects),
        "extra": {k: v for k, v in index.extra.items() if k != "per_scene"},
    }
    training["decoder_tuning"]["from"]["data"] = card.get("data", {})
    out_card = weights_io.save(model, opts.out, {"data": data, "training": training, "metrics": {}})
    print(f"grrn-tune: wrote {opts.out} and {weights_io.card_path(opts.out)}", file=sys.stderr)
    return out_card
