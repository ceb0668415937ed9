"""GrRN configurations: the paper's (§4.1) and `twin-small`, the one trained here on 2 CPU cores.

A config is plain data. It travels in every weights card, so a file can be rebuilt into exactly the
network that wrote it; `categories` is filled in from the training set's index.json.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace


@dataclass(frozen=True)
class GrrnConfig:
    name: str
    # backbone (perception.grrn.backbone)
    depth: int = 50  # ResNet-18, -34 or -50
    width: float = 1.0  # channel multiplier on ResNet's 64-128-256-512 stages
    norm: str = "frozen_batch"  # "group", "batch" or "frozen_batch"
    # transformer
    hidden: int = 256  # h
    heads: int = 8
    points: int = 4  # sampling points per head and level
    levels: int = 4  # 3 backbone stages + 1 stride-2 conv
    enc_layers: int = 6
    dec_layers: int = 6
    ffn: int = 1024
    dropout: float = 0.1
    queries: int = 300  # q
    box_refine: bool = False  # Deformable DETR's iterative box refinement
    # input: every image is resized to this size, so the adjacency head's token count e is fixed
    input_width: int = 800
    input_height: int = 600
    # adjacency head: two MLPs of (h + 4) → (h + 4) with this many hidden layers
    adj_hidden_layers: int = 3
    # classes (from the training set)
    categories: tuple[str, ...] = ()
    # losses and matching (eq. 4–8; DETR's matching costs)
    cls_loss: str = "focal"  # "focal" (Deformable DETR) or "ce" (the paper's eq. 4, weighted)
    no_object_weight: float = 0.01  # eq. 4's w_c of "no object" (cls_loss = "ce")
    focal_alpha: float = 0.25
    focal_gamma: float = 2.0
    cost_class: float = 2.0
    cost_bbox: float = 5.0
    cost_giou: float = 2.0
    loss_class: float = 2.0  # λ_class
    loss_bbox: float = 5.0  # λ_l1
    loss_giou: float = 2.0  # λ_GIoU
    loss_adj: float = 1.0  # λ_adj
    # optimisation (AdamW)
    lr: float = 2e-4
    lr_backbone: float = 2e-5
    lr_offsets_mult: float = 0.1  # sampling offsets and reference points learn 10× slower
    weight_decay: float = 1e-4
    clip_max_norm: float = 0.1
    batch_size: int = 2
    # schedule shape of §4.1: phase 1 trains the detector with the adjacency head frozen,
    # phase 2 the whole network at lr_phase2; lr × 0.1 from lr_drop_epoch on (0 = never)
    phase1_epochs: int = 300
    epochs: int = 800
    lr_phase2: float = 1e-4
    lr_drop_epoch: int = 0
    # augmentation
    hflip: float = 0.5
    jitter: tuple[float, float, float, float] = (0.2, 0.2, 0.2, 0.02)  # brightness, contrast, saturation, hue
    seed: int = 0

    @property
    def num_classes(self) -> int:
        return len(self.categories)

    def with_categories(self, categories: list[str] | tuple[str, ...]) -> GrrnConfig:
        return replace(self, categories=tuple(categories))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["categories"] = list(self.categories)
        d["jitter"] = list(self.jitter)
        return d

    @staticmethod
    def from_dict(d: dict, source: str = "config") -> GrrnConfig:
        """Rebuild a config from a card; unknown or missing fields are named in the error."""
        known = {f.name for f in fields(GrrnConfig)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"{source}: unknown GrRN config field(s) {unknown}")
        if "name" not in d:
            raise ValueError(f"{source}: GrRN config has no 'name'")
        d = dict(d)
        for key in ("categories", "jitter"):
            if key in d:
                d[key] = tuple(d[key])
        try:
            cfg = GrrnConfig(**d)
        except TypeError as e:
            raise ValueError(f"{source}: bad GrRN config ({e})") from e
        cfg.validate(source)
        return cfg

    def validate(self, source: str = "config") -> None:
        def bad(field_name: str, expected: str) -> ValueError:
            return ValueError(f"{source}: field '{field_name}' is {getattr(self, field_name)!r}, expected {expected}")

        if self.depth not in (18, 34, 50):
            raise bad("depth", "18, 34 or 50")
        if self.norm not in ("group", "batch", "frozen_batch"):
            raise bad("norm", "'group', 'batch' or 'frozen_batch'")
        if self.cls_loss not in ("focal", "ce"):
            raise bad("cls_loss", "'focal' or 'ce'")
        if self.hidden % self.heads or (self.hidden // self.heads) % 2:
            raise bad("hidden", f"a multiple of 2 × heads ({self.heads})")
        if self.hidden % 32:
            raise bad("hidden", "a multiple of 32 (the input projections use GroupNorm(32))")
        if self.levels < 2:
            raise bad("levels", "≥ 2")
        if self.input_width < 64 or self.input_height < 64:
            raise bad("input_width", "an input of at least 64×64 pixels")
        if not 0 <= self.phase1_epochs <= self.epochs:
            raise bad("phase1_epochs", f"between 0 and epochs ({self.epochs})")


CONFIGS: dict[str, GrrnConfig] = {
    # §4.1: ResNet50, h = 256, 8 heads, 4 points, 6 + 6 layers, 300 queries, 4 levels; the paper
    # trains phase 1 (COCO) at lr 1e-3 for 300 epochs, then the whole network at 1e-4 for 500.
    "paper": GrrnConfig(
        name="paper",
        depth=50,
        width=1.0,
        norm="frozen_batch",
        hidden=256,
        heads=8,
        points=4,
        levels=4,
        enc_layers=6,
        dec_layers=6,
        ffn=1024,
        queries=300,
        input_width=800,
        input_height=600,
        cls_loss="ce",
        lr=1e-3,
        lr_backbone=1e-4,
        phase1_epochs=300,
        epochs=800,
        lr_phase2=1e-4,
    ),
    # Sized for 2 CPU cores and scenes of ≤ 8 objects (measured: ~1.4 s of CPU per step of 4
    # images, ~0.35 s per image, one thread). Trained from scratch — no pretrained backbone exists
    # here — hence GroupNorm and the backbone at the full learning rate (the 10× lower
    # backbone rate of Deformable DETR protects pretrained features, which we do not have);
    # boxes refined layer by layer and no dropout, to converge within a few epochs.
    "twin-small": GrrnConfig(
        name="twin-small",
        depth=18,
        width=0.5,
        norm="group",
        hidden=128,
        heads=4,
        points=4,
        levels=4,
        enc_layers=3,
        dec_layers=3,
        ffn=512,
        dropout=0.0,
        queries=20,
        box_refine=True,
        input_width=256,
        input_height=192,
        cls_loss="focal",
        lr=2e-4,
        lr_backbone=2e-4,
        batch_size=4,
        phase1_epochs=3,
        epochs=8,
        lr_phase2=2e-4,
        lr_drop_epoch=7,
    ),
}


def get_config(name: str) -> GrrnConfig:
    """The named config; an unknown name lists the known ones."""
    try:
        return CONFIGS[name]
    except KeyError:
        raise ValueError(f"unknown GrRN config {name!r}, expected one of {sorted(CONFIGS)}") from None


def config_names() -> list[str]:
    return sorted(CONFIGS)
