"""Where an episode's objects ended when they are not in the tray: the pile area, the hand, elsewhere on
the table, off the table. The benchmark reports these, since the camera watches only the pile area."""

import numpy as np
import pybullet as pb

from twin.episode import TwinEpisode
from twin.world import DROP_ZONE


def _place(world, obj, position):
    pb.resetBasePositionAndOrientation(obj.body, list(position), [0, 0, 0, 1], physicsClientId=world.client)


def test_objects_not_in_the_tray_are_counted_where_they_are():
    episode = TwinEpisode(3_000_000, objects=(4, 4))
    try:
        w = episode.world
        assert episode.objects_left() == {"pile": 4, "hand": 0, "table": 0, "floor": 0}
        in_tray, on_table, off_table, on_hand = w.objects
        _place(w, in_tray, DROP_ZONE + np.array([0.0, 0.0, 0.05]))
        _place(w, on_table, np.array([0.5, 0.2, 0.1]))
        _place(w, off_table, np.array([0.0, 1.5, -0.5]))
        # Put the last object where a finger is: its contact with the arm is what "hand" means.
        finger = pb.getLinkState(w.arm, episode.backend.gripper.joints[0], physicsClientId=w.client)[0]
        _place(w, on_hand, finger)
        pb.performCollisionDetection(physicsClientId=w.client)
        assert episode.objects_left() == {"pile": 0, "hand": 1, "table": 1, "floor": 1}
        assert episode.removed_count() == 1
    finally:
        episode.close()
