"""Does a pile admit a secure removal order at all?

A dropped pile can hold an object in a pose only the load on it keeps: a book leaning on a plate and
pinned by a second book, a cup pressed onto its side by a book lying across it, a lying can wedged
against a cup. Whichever object goes first, the one below settles once unloaded, and that pick counts
as insecure (`twin.episode.PickMonitor`) under any policy. This module finds out, before an episode,
whether some order of taking uncovered objects away leaves every other object in place (within the
insecure-pick thresholds), so benchmarks can tell the piles where a secure clearing exists from the
ones where it does not.

The search runs in a scratch episode of its own (world, arm at its observe pose, pile): the same seed
builds the same pile there, bit for bit, and the real episode's world is never touched. An object is
"taken away" by moving it out of the scene in one step: the ideal pick, with no finger or drag of its
own. So no secure order here means none for any robot; a secure order here is an upper bound. This
is analysis only; no episode ever moves an object that way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from twin.episode import TwinEpisode, disturbed_too_much, tilt_between
from twin.ground_truth import support_adjacency
from twin.world import DT, World, WorldObject

SETTLE_S = 1.5  # how long the rest of the pile is watched after an object is taken away
AWAY = np.array([10.0, 10.0, -5.0])  # far below and beside the table: out of everyone's reach


@dataclass(frozen=True)
class Disassembly:
    """The outcome: a secure order of object indices, or None when there is none."""

    seed: int
    order: tuple[int, ...] | None

    @property
    def exists(self) -> bool:
        return self.order is not None


def secure_removal_order(seed: int, objects: tuple[int, int] = (3, 5), split: str = "iw-test") -> Disassembly:
    """Search (depth first, over the uncovered objects) for an order that takes the whole pile away
    securely, in a scratch episode built from the seed (the arguments of `TwinEpisode`)."""
    scratch = TwinEpisode(seed, objects=objects, split=split)
    try:
        world = scratch.world
        order = _search(world, list(world.objects), frozenset(), set())
    finally:
        scratch.close()
    return Disassembly(seed, None if order is None else tuple(order))


def _search(world: World, left: list[WorldObject], gone: frozenset[int], dead_ends: set) -> list[int] | None:
    if not left:
        return []
    if gone in dead_ends:
        return None
    covered = support_adjacency(world.client, [o.body for o in left]).any(axis=0)
    for obj, is_covered in zip(left, covered, strict=True):
        if is_covered:
            continue
        kw = {"physicsClientId": world.client}
        mass = pb.getDynamicsInfo(obj.body, -1, **kw)[0]
        state = pb.saveState(**kw)
        try:
            rest = [o for o in left if o is not obj]
            if _take_away_is_secure(world, obj, rest):
                tail = _search(world, rest, gone | {obj.index}, dead_ends)
                if tail is not None:
                    return [obj.index, *tail]
            # Back to the state before this try (the saved state does not hold masses).
            pb.restoreState(state, **kw)
            pb.changeDynamics(obj.body, -1, mass=mass, **kw)
        finally:
            pb.removeState(state, **kw)
    dead_ends.add(gone)
    return None


def _take_away_is_secure(world: World, obj: WorldObject, rest: list[WorldObject]) -> bool:
    start = {o.index: world.pose(o.body) for o in rest}
    kw = {"physicsClientId": world.client}
    pb.resetBasePositionAndOrientation(obj.body, AWAY.tolist(), [0, 0, 0, 1], **kw)
    pb.changeDynamics(obj.body, -1, mass=0.0, **kw)  # parked: it must not fall for ever
    world.wake(rest)  # they lost a neighbour without a contact telling them
    steps = int(round(SETTLE_S / DT))
    for _ in range(0, steps, 12):
        world.step(12)
        for o in rest:
            p0, q0 = start[o.index]
            p, q = world.pose(o.body)
            if disturbed_too_much(float(np.linalg.norm(p - p0)), tilt_between(q0, q)):
                return False
    return True
