"""Ground-truth grasp rectangles never pinch two objects and never start on a neighbour."""

import numpy as np
import pybullet as pb
import pytest

from robot.gripper_geometry import KG2
from twin import grasps as grasps_module
from twin.camera import CameraModel
from twin.episode import PickMonitor, TwinEpisode
from twin.grasps import contact_tilt_rad, grasps_for_object
from twin.objects import ObjectSpec, Shape
from twin.world import PILE_CENTER, World


@pytest.fixture
def world():
    w = World()
    yield w
    w.close()


def _puck(world, x, y, z, radius=0.030, height=0.022):
    spec = ObjectSpec("plate", 0, Shape("cylinder", radius=radius, height=height, mass=0.08))
    return world.add_object(spec, np.array([x, y, z]), np.array([0, 0, 0, 1.0]))


def test_a_puck_on_an_offset_puck_is_grasped_above_the_lower_one(world):
    cx, cy = PILE_CENTER[0], PILE_CENTER[1]
    _puck(world, cx, cy, 0.011)
    top = _puck(world, cx + 0.012, cy, 0.033, radius=0.027)
    world.settle(1.0)
    grasps = grasps_for_object(
        world.client, top.body, top.spec.shape, CameraModel(), world.table, np.random.default_rng(0)
    )
    assert grasps, "the upper puck still has grasps, high enough to miss the lower one"
    for g in grasps:
        pad_bottom = g.center[2] - KG2.pad_below_ee_m
        assert pad_bottom >= 0.022 + 0.002, f"pads reach {pad_bottom:.3f} m, into the lower puck (top 0.022 m)"


def test_an_object_reaching_into_the_closing_pads_rules_the_grasp_out(world):
    cx, cy = PILE_CENTER[0], PILE_CENTER[1]
    # A 20 mm book flat on a book 14 mm wider across: the lower book is not under the open fingers'
    # footprints (they are 30 mm out) but inside the space the pads sweep while closing.
    lower = ObjectSpec("book", 0, Shape("box", (0.06, 0.027, 0.014), mass=0.2))
    world.add_object(lower, np.array([cx, cy, 0.014]), np.array([0, 0, 0, 1.0]))
    upper = ObjectSpec("book", 1, Shape("box", (0.05, 0.020, 0.010), mass=0.05))
    top = world.add_object(upper, np.array([cx, cy, 0.038]), np.array([0, 0, 0, 1.0]))
    world.settle(1.0)
    grasps = grasps_for_object(
        world.client, top.body, top.spec.shape, CameraModel(), world.table, np.random.default_rng(0)
    )
    assert grasps == [], "the pads would pinch both books"
    # The same book, once the lower one is gone and it lies on the table, is graspable.
    world.remove_object(world.objects[0])
    world.settle(1.0)
    assert grasps_for_object(
        world.client, top.body, top.spec.shape, CameraModel(), world.table, np.random.default_rng(0)
    )


def test_a_neighbour_pushed_during_a_pick_makes_it_insecure(world):
    cx, cy = PILE_CENTER[0], PILE_CENTER[1]
    a = _puck(world, cx, cy, 0.011)
    b = _puck(world, cx + 0.1, cy, 0.011)
    world.settle(0.5)
    monitor = PickMonitor(world, lambda: list(world.objects), finger_links=(), hand_shut=lambda: False)
    monitor.begin()
    world.settle(0.2)
    assert not monitor.end().insecure
    monitor.begin()
    pb.resetBasePositionAndOrientation(b.body, [cx + 0.15, cy, 0.011], [0, 0, 0, 1], physicsClientId=world.client)
    monitor.observe()
    record = monitor.end()
    assert record.insecure and record.disturbed[b.index][0] > 0.04
    assert record.disturbed[a.index][0] < 0.005


def test_a_pick_remembers_the_phase_in_which_each_neighbour_first_went_past_the_rule(world):
    cx, cy = PILE_CENTER[0], PILE_CENTER[1]
    a = _puck(world, cx, cy, 0.011)
    b = _puck(world, cx + 0.1, cy, 0.011)
    world.settle(0.5)
    monitor = PickMonitor(world, lambda: list(world.objects), finger_links=(), hand_shut=lambda: False)
    monitor.begin()
    monitor.observe("Approach")
    pb.resetBasePositionAndOrientation(b.body, [cx + 0.11, cy, 0.011], [0, 0, 0, 1], physicsClientId=world.client)
    monitor.observe("Touch")  # 1 cm: not past the rule yet
    pb.resetBasePositionAndOrientation(b.body, [cx + 0.13, cy, 0.011], [0, 0, 0, 1], physicsClientId=world.client)
    monitor.observe("Grip")
    pb.resetBasePositionAndOrientation(b.body, [cx + 0.2, cy, 0.011], [0, 0, 0, 1], physicsClientId=world.client)
    record = monitor.end("Lift")  # further still, but the first crossing stays the grip's
    assert record.insecure and record.crossed_during == {b.index: "Grip"}
    assert a.index not in record.crossed_during


@pytest.mark.parametrize("pick_lower", [True, False])
def test_a_pick_records_what_rested_on_the_picked_object(world, pick_lower):
    cx, cy = PILE_CENTER[0], PILE_CENTER[1]
    # Without finger links every object counts as pinched and the lowest index is the picked one, so
    # the order of adding picks the lower or the upper puck.
    if pick_lower:
        lower = _puck(world, cx, cy, 0.011)
        upper = _puck(world, cx, cy, 0.033, radius=0.025)
    else:
        upper = _puck(world, cx, cy, 0.033, radius=0.025)
        lower = _puck(world, cx, cy, 0.011)
    world.settle(1.0)
    monitor = PickMonitor(world, lambda: list(world.objects), finger_links=(), hand_shut=lambda: True)
    monitor.begin()
    monitor.observe()
    record = monitor.end()
    assert record.picked_label == "plate"
    if pick_lower:
        assert record.target_index == lower.index and record.resting_on_picked == [upper.index]
    else:
        assert record.target_index == upper.index and record.resting_on_picked == []


def test_of_two_objects_pinched_at_once_the_one_carried_away_is_the_pick(world):
    # Pads that close on the upper puck also touch the lower one it rests on: both count as pinched
    # (no finger links here). The hand carries the upper away; the lower stays where it was, so the pick
    # took the upper, nothing rested on it, and nothing else was disturbed.
    cx, cy = PILE_CENTER[0], PILE_CENTER[1]
    lower = _puck(world, cx, cy, 0.011)
    upper = _puck(world, cx, cy, 0.033, radius=0.025)
    world.settle(1.0)
    monitor = PickMonitor(world, lambda: list(world.objects), finger_links=(), hand_shut=lambda: True)
    monitor.begin()
    monitor.observe()
    pb.resetBasePositionAndOrientation(upper.body, [cx, cy + 0.4, 0.2], [0, 0, 0, 1], physicsClientId=world.client)
    record = monitor.end()
    assert record.target_index == upper.index and record.resting_on_picked == []
    assert not record.insecure and upper.index not in record.disturbed
    # Had the lower one gone with it, the pick would have lifted a stack: insecure.
    monitor.begin()
    monitor.observe()
    pb.resetBasePositionAndOrientation(lower.body, [cx, cy + 0.4, 0.1], [0, 0, 0, 1], physicsClientId=world.client)
    pb.resetBasePositionAndOrientation(upper.body, [cx, cy + 0.45, 0.15], [0, 0, 0, 1], physicsClientId=world.client)
    assert monitor.end().insecure


def test_no_grasp_closes_across_a_steep_lean(monkeypatch):
    # Pile 3,300,016: a book leans 36° across two mugs. Pads closing across its lean squeeze two edges at
    # different heights; in the oracle's run it turned in the hand and fell back onto the mugs.
    episode = TwinEpisode(3_300_016, objects=(3, 6))
    try:
        book = next(o for o in episode.world.objects if o.spec.category == "book")

        def grasps():
            return grasps_for_object(episode.world.client, book.body, book.spec.shape,
                                     episode.backend.camera.model, episode.world.table, np.random.default_rng(0))

        assert grasps() == []
        # The oracle's option: rectangles across the leaning faces, as wide as the book is thick there plus
        # the clearance, for a leaning grasp that checks its own fit (never in the training labels).
        leaning_rects = grasps_for_object(episode.world.client, book.body, book.spec.shape,
                                          episode.backend.camera.model, episode.world.table,
                                          np.random.default_rng(0), max_lean_rad=np.deg2rad(40.0))
        assert leaning_rects
        half = book.spec.shape.obb_half_extents()
        assert {round(g.width_m, 4) for g in leaning_rects} == {round(2 * float(half[1]), 4)}  # its 51 mm side
        assert grasps_for_object(episode.world.client, book.body, book.spec.shape, episode.backend.camera.model,
                                 episode.world.table, np.random.default_rng(0), max_lean_rad=np.deg2rad(30.0)) == []
        monkeypatch.setattr(grasps_module, "MAX_CONTACT_TILT_RAD", np.deg2rad(90.0))
        leaning = grasps()  # without the rule: grasps whose pads meet faces leaning > 30°
        rot = np.asarray(pb.getMatrixFromQuaternion(episode.world.pose(book.body)[1])).reshape(3, 3)
        assert leaning and all(contact_tilt_rad(book.spec.shape, rot, g.closing_axis) > np.deg2rad(30) for g in leaning)
    finally:
        episode.close()


@pytest.mark.parametrize("axis_z", [0.0, 1e-3, -0.02])
def test_pads_closing_along_a_lying_cylinder_press_on_its_upright_ends(axis_z):
    # A mug that settled on its side has an axis a hair off horizontal; u minus its axis component is
    # then a tiny vector that may point straight up, which once read as a 90° lean and left every
    # lying mug of the 100-pile benchmark without a grasp.
    a = np.array([np.sqrt(1 - axis_z**2), 0.0, axis_z])
    side = np.cross(a, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    rot = np.column_stack([np.cross(side, a), side, a])
    mug = Shape("mug", radius=0.027, height=0.06, mass=0.1)
    along = np.array([1.0, 0.0, 0.0])
    across = np.array([0.0, 1.0, 0.0])
    assert contact_tilt_rad(mug, rot, along) == pytest.approx(abs(np.arcsin(axis_z)), abs=1e-6)
    assert contact_tilt_rad(mug, rot, across) < np.deg2rad(1.0)


def test_pads_on_a_tilted_cylinders_side_wall_lean_with_it():
    tilt = np.deg2rad(30.0)
    a = np.array([np.sin(tilt), 0.0, np.cos(tilt)])  # leaning 30° from upright towards +x
    rot = np.column_stack([np.array([np.cos(tilt), 0.0, -np.sin(tilt)]), np.array([0.0, 1.0, 0.0]), a])
    can = Shape("cylinder", radius=0.03, height=0.1, mass=0.2)
    assert contact_tilt_rad(can, rot, np.array([1.0, 0.0, 0.0])) == pytest.approx(tilt, abs=1e-6)
    assert contact_tilt_rad(can, rot, np.array([0.0, 1.0, 0.0])) == pytest.approx(0.0, abs=1e-6)
