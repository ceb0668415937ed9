"""Dataset export: seeded twin piles → images, depth, masks and labels in the layout of
perception.dataset.layout (plus VMRD- and Cornell-style files, so readers of those datasets work).

Scene k of a dataset generated with seed S is built from seed S + k: a dataset's seeds are the range
[S, S + N). Keep the ranges of training and test sets apart (see the README). Each scene is built in
a fresh PyBullet client, so its files do not depend on which worker made it or in what order.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from perception.dataset.cornell import write_cornell_cpos
from perception.dataset.layout import DatasetIndex, ScenePaths
from perception.dataset.vmrd import write_vmrd_grasps, write_vmrd_xml
from twin.camera import CameraModel
from twin.objects import CATEGORIES
from twin.randomize import load_textures
from twin.scene import LabelledScene, PileConfig, build_pile, label_scene
from twin.world import World


@dataclass(frozen=True)
class SceneJob:
    out: str
    index: int
    seed: int
    config: PileConfig


def scene_id_for(index: int) -> str:
    return f"{index:06d}"


def make_scene(seed: int, config: PileConfig, camera: CameraModel | None = None) -> tuple[LabelledScene, World]:
    """Build and label one pile in a new world (the caller closes the world)."""
    world = World(with_arm=False)
    textures = load_textures(world.client)
    pile = build_pile(world, seed, config, textures, camera or CameraModel())
    return label_scene(world, pile, scene_id=""), world


def write_scene(root: Path, scene_id: str, scene: LabelledScene) -> dict:
    paths = ScenePaths(root, scene_id)
    paths.make_dirs()
    scene.label.scene_id = scene_id
    r = scene.render
    cv2.imwrite(str(paths.color), cv2.cvtColor(r.color, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 95])
    depth_mm = np.clip(np.round(r.depth_m * 1000.0), 0, 65535).astype(np.uint16)
    cv2.imwrite(str(paths.depth), depth_mm)
    cv2.imwrite(str(paths.mask), scene.mask)
    paths.label.write_text(scene.label.to_json())
    write_vmrd_xml(paths.vmrd_xml, scene.label, paths.color.name)
    write_vmrd_grasps(paths.vmrd_grasps, scene.label)
    write_cornell_cpos(paths.cornell_cpos, [g for o in scene.label.objects for g in o.grasp_rects()])
    a = scene.label.adjacency_array()
    return {
        "objects": len(scene.label.objects),
        "relations": int(a.sum()),
        "chain_depth": chain_depth(a),
        "grasps": sum(len(o.grasps) for o in scene.label.objects),
    }


def chain_depth(adjacency: np.ndarray) -> int:
    """The longest "rests on" chain (edges): A on B on C is 2."""
    n = len(adjacency)
    depth = [0] * n
    for _ in range(n):
        for i in range(n):
            for j in range(n):
                if adjacency[i, j]:
                    depth[i] = max(depth[i], depth[j] + 1)
    return max(depth, default=0)


def _run_job(job: SceneJob) -> tuple[int, dict]:
    scene, world = make_scene(job.seed, job.config)
    try:
        stats = write_scene(Path(job.out), scene_id_for(job.index), scene)
    finally:
        world.close()
    return job.index, stats


def generate(out: Path, scenes: int, seed: int, config: PileConfig, workers: int = 1, progress: bool = True) -> dict:
    """Write `scenes` piles to `out`; returns summary statistics (also stored in index.json)."""
    config.validate()
    out.mkdir(parents=True, exist_ok=True)
    jobs = [SceneJob(str(out), k, seed + k, config) for k in range(scenes)]
    results: dict[int, dict] = {}
    bar = tqdm(total=scenes, desc=f"dataset {config.split}", unit="scene", disable=not progress)
    for index, stats in _map(jobs, workers):
        results[index] = stats
        bar.update(1)
    bar.close()
    stats = [results[k] for k in range(scenes)]
    summary = {
        "scenes": scenes,
        "objects_total": sum(s["objects"] for s in stats),
        "scenes_with_relations": sum(s["relations"] > 0 for s in stats),
        "scenes_with_chain_depth_2": sum(s["chain_depth"] >= 2 for s in stats),
        "grasps_total": sum(s["grasps"] for s in stats),
        "seed_range": [seed, seed + scenes],
    }
    DatasetIndex(
        split=config.split,
        seed=seed,
        objects=config.objects,
        categories=list(CATEGORIES),
        scene_ids=[scene_id_for(k) for k in range(scenes)],
        extra={"summary": summary, "per_scene": stats},
    ).save(out)
    return summary


def _map(jobs: list[SceneJob], workers: int) -> Iterator[tuple[int, dict]]:
    if workers <= 1:
        yield from map(_run_job, jobs)
        return
    # "spawn" keeps every worker's PyBullet state independent of the parent's.
    with mp.get_context("spawn").Pool(workers) as pool:
        yield from pool.imap_unordered(_run_job, jobs, chunksize=4)
