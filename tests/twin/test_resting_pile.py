"""An episode's pile stays where it settled while nothing touches it (no solver drift), and still
reacts when something does."""

import numpy as np
import pybullet as pb

from twin.episode import TwinEpisode, tilt_between
from twin.ground_truth import support_adjacency


def _worst_drift(episode, seconds):
    w = episode.world
    start = {o.index: w.pose(o.body) for o in w.objects}
    w.step(int(seconds * 240))
    return max(
        (float(np.linalg.norm(w.pose(o.body)[0] - start[o.index][0])),
         float(np.degrees(tilt_between(start[o.index][1], w.pose(o.body)[1]))))
        for o in w.objects
    )


def test_a_leaning_book_does_not_creep_over_while_the_robot_works_elsewhere():
    # Pile 3,300,057: PyBullet's friction let a leaning book creep ~0.25°/s and topple after ~15 s
    # with nothing touching it, which the safety monitor then blamed on whatever pick was under way.
    episode = TwinEpisode(3_300_057, objects=(3, 6))
    try:
        move, tilt = _worst_drift(episode, 20.0)
        assert move < 0.002 and tilt < 1.0, (move, tilt)
    finally:
        episode.close()


def test_a_sleeping_object_still_falls_when_its_support_is_pulled_away():
    episode = TwinEpisode(3_000_011, objects=(3, 5))  # a book on a book on a plate
    try:
        w = episode.world
        w.step(240 * 3)  # long enough for everything at rest to fall asleep
        a = support_adjacency(w.client, [o.body for o in w.objects])  # a[i, j]: i rests on j
        j = int(np.argmax(a.sum(axis=0)))
        support, riders = w.objects[j], [w.objects[i] for i in np.flatnonzero(a[:, j])]
        assert riders, "the pile has an object resting on another"
        heights = {o.index: w.pose(o.body)[0][2] for o in riders}
        x0 = w.pose(support.body)[0][0]
        # Drag the support sideways along the table, as a push would (a contact with an awake body wakes
        # it; a velocity set from outside does not, hence the wake): what rested on it must follow
        # physics (slide off, drop), not hang asleep in the air.
        w.wake([support])
        for _ in range(240):
            pb.resetBaseVelocity(support.body, [0.4, 0.0, 0.0], [0, 0, 0], physicsClientId=w.client)
            w.step(1)
        w.step(240)
        assert w.pose(support.body)[0][0] > x0 + 0.05, "the push woke the support and moved it"
        assert any(w.pose(o.body)[0][2] < heights[o.index] - 0.005 for o in riders)
    finally:
        episode.close()
