"""PNG pictures of logged perceptions, for `executive replay --export`: the colour image with
boxes, labels, grasp rectangles, the chosen target and grasp (the colours of the Foxglove overlay),
and the adjacency matrix as a heat map with object ids on both axes."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from executive.runlog.foxglove import COLOURS
from executive.runlog.reader import PerceptionRecord, RunLog


def _bgr(name: str) -> tuple[int, int, int]:
    r, g, b, _ = COLOURS[name]
    return (int(b * 255), int(g * 255), int(r * 255))


def _text(img: np.ndarray, text: str, org: tuple[int, int], colour: tuple[int, int, int], scale: float = 0.45) -> None:
    (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    x, y = org
    y = max(y, h + 2)
    cv2.rectangle(img, (x, y - h - 2), (x + w + 2, y + base), (0, 0, 0), cv2.FILLED)
    cv2.putText(img, text, (x + 1, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)


def annotated_image(p: PerceptionRecord) -> np.ndarray | None:
    """BGR image of the perception with its overlay, or None when its colour image is missing."""
    rgb = p.color()
    if rgb is None:
        return None
    img = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    for i, g in enumerate(p.grasps):
        chosen = p.chosen_grasp is not None and i == p.chosen_grasp
        pts = np.rint(g.corners()).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], True, _bgr("chosen_grasp" if chosen else "grasp"), 2 if chosen else 1, cv2.LINE_AA)
    for det, oid in zip(p.detections, p.object_ids, strict=False):
        target = p.target_id is not None and oid == p.target_id
        colour = _bgr("target" if target else "box")
        x1, y1, x2, y2 = (int(round(v)) for v in det.box_xyxy)
        cv2.rectangle(img, (x1, y1), (x2, y2), colour, 3 if target else 1, cv2.LINE_AA)
        _text(img, f"{oid} {det.label} {det.score:.2f}" + (" TARGET" if target else ""), (x1, y1 - 2), colour)
    _text(img, f"perception {p.seq}  tick {p.tick}  t={p.stamp_ns / 1e9:.3f}s", (4, img.shape[0] - 6),
          (255, 255, 255), 0.5)
    return img


def adjacency_image(p: PerceptionRecord, cell: int = 48) -> np.ndarray | None:
    """The matrix A[i][j] = P(i rests on j) as a heat map with values and ids, or None without one."""
    if p.adjacency is None:
        return None
    a = np.clip(np.nan_to_num(p.adjacency), 0.0, 1.0)
    n = a.shape[0]
    labels = {oid: det.label for oid, det in zip(p.object_ids, p.detections, strict=False)}
    names = [f"{oid}:{labels.get(oid, '')}"[:12] for oid in p.object_ids]
    margin_left, margin_top = 110, 60
    img = np.full((margin_top + n * cell + 10, max(margin_left + n * cell + 10, 340), 3), 255, np.uint8)
    if n:
        heat = cv2.applyColorMap(np.rint(a * 255).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
        img[margin_top:margin_top + n * cell, margin_left:margin_left + n * cell] = cv2.resize(
            heat, (n * cell, n * cell), interpolation=cv2.INTER_NEAREST)
    for i in range(n):
        y = margin_top + i * cell
        target = p.target_id is not None and p.object_ids[i] == p.target_id
        cv2.putText(img, names[i] + (" *" if target else ""), (4, y + cell // 2 + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (0, 128, 0) if target else (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, str(p.object_ids[i]), (margin_left + i * cell + 4, margin_top - 8), cv2.FONT_HERSHEY_SIMPLEX,
                    0.45, (0, 0, 0), 1, cv2.LINE_AA)
        for j in range(n):
            v = a[i, j]
            cv2.putText(img, f"{v:.2f}", (margin_left + j * cell + 6, y + cell // 2 + 4), cv2.FONT_HERSHEY_SIMPLEX,
                        0.4, (0, 0, 0) if v > 0.6 else (255, 255, 255), 1, cv2.LINE_AA)
    cv2.putText(img, "A[i][j] = P(row i rests on column j)", (4, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1,
                cv2.LINE_AA)
    return img


def export_perceptions(log: RunLog, out_dir: str | Path) -> list[Path]:
    """Write perception_<seq>_tick<tick>.png and adjacency_<seq>_tick<tick>.png per perception."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for p in log.perceptions:
        stem = f"{p.seq:03d}_tick{p.tick:06d}"
        for kind, img in (("perception", annotated_image(p)), ("adjacency", adjacency_image(p))):
            if img is None:
                continue
            path = out / f"{kind}_{stem}.png"
            if not cv2.imwrite(str(path), img):
                raise OSError(f"could not write {path}")
            written.append(path)
    return written
