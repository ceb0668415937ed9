"""Write → read round trip of every topic, decoded with the Foxglove schemas stored in the file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.PointsAnnotation_pb2 import PointsAnnotation
from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from executive.runlog import TOPICS, RunLogger, read_log
from executive.runlog import topics as T
from executive.runlog.foxglove import COLOURS, decode_depth
from robot.types import Pose
from tests.executive.runlog.jsonschema_check import errors
from tests.executive.runlog.synthetic import (
    ADJACENCY,
    DETECTIONS,
    GRASPS,
    JOINTS,
    TREE_XML,
    K,
    make_frame,
    write_synthetic_log,
)


class JsonDecoderFactory(McapDecoderFactory):
    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    written = write_synthetic_log(path)
    return path, read_log(path), written


def test_every_topic_is_written_and_decodes_with_its_declared_schema(synthetic):
    path, log, _ = synthetic
    assert log.complete and log.warnings == [] and log.truncated_at_byte is None
    for topic in TOPICS:
        messages = log.topic(topic.name)
        assert messages, f"no message on {topic.name}"
        for m in messages:
            assert m.schema == topic.schema
            if topic.encoding == "protobuf":
                assert type(m.data).DESCRIPTOR.full_name == topic.schema
            else:
                assert isinstance(m.data, dict)


def test_an_independent_mcap_reader_decodes_every_channel_and_json_matches_its_schema(synthetic):
    """The standard mcap reader (summary, indexes) with mcap_protobuf's decoder, as Foxglove would."""
    path, log, _ = synthetic
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == {t.name for t in TOPICS}
        for topic in TOPICS:
            schema = summary.schemas[channels[topic.name].schema_id]
            assert schema.name == topic.schema
            assert schema.encoding == ("protobuf" if topic.encoding == "protobuf" else "jsonschema")
            assert channels[topic.name].message_encoding == topic.encoding
        counts = {}
        for schema, channel, _message, decoded in reader.iter_decoded_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if schema.encoding == "jsonschema":
                problems = errors(decoded, json.loads(schema.data))
                assert problems == [], f"{channel.topic}: {problems}"
            else:
                assert type(decoded).DESCRIPTOR.full_name == schema.name
        assert counts == {t: len(ms) for t, ms in log.messages.items()}
        assert summary.statistics.message_count == sum(counts.values())


def test_metadata_sections_and_environment(synthetic):
    _, log, _ = synthetic
    assert log.tree_text == TREE_XML
    assert log.metadata["tree"]["file"] == "trees/unstack.xml"
    assert log.metadata["seeds"] == {"scene": "7", "net": "1"}
    assert json.loads(log.metadata["config"]["speed"]) == 0.5
    env = log.metadata["environment"]
    assert env["package.mcap"].startswith("1.") and "git_revision" in env and env["python"].count(".") == 2
    assert isinstance(env["cpu"], str) and env["cpu"]  # decisions can differ from one processor to another
    assert log.metadata["result"]["status"] == "SUCCESS" and log.metadata["result"]["ticks"] == "10"
    assert log.final_status == "SUCCESS"


def test_ticks_blackboard_and_decisions(synthetic):
    _, log, _ = synthetic
    assert [t.tick for t in log.ticks] == list(range(10))
    t3 = log.tick(3)
    assert t3.stamp_ns == 400_000_000 and t3.root_status == "RUNNING" and t3.tip == "Pick"
    assert [n["name"] for n in t3.nodes] == ["root", "PileCleared", "Unstack", "SelectTarget", "Pick"]
    assert t3.nodes[4] | {} == {"uid": 5, "parent_uid": 3, "name": "Pick", "node_id": "PickObject", "status": "RUNNING",
                                "message": "step 3", "duration_s": 1e-3, "kind": "action"}
    assert log.tick(9).tip == "Pick" and log.tick(9).root_status == "SUCCESS"  # no RUNNING node: last visited leaf
    bb = {e["key"]: e for e in log.tick(1).blackboard}
    assert bb["target_id"] == {"key": "target_id", "access": "write", "value": 2, "client": "Pick"}
    assert bb["depth"]["value"]["type"] == "ndarray" and bb["depth"]["value"]["shape"] == [K.height, K.width]
    assert log.tick(0).blackboard == [] and log.blackboard_at(5)["target_id"] == 2
    target, grasp = log.decisions
    assert (target.tick, target.kind, target.chosen, target.candidates, target.scores) == (
        1, "target", 2, [0, 1, 2], [0.0, 0.0, 0.9])
    assert target.reasons[2] == "nothing on it"
    assert (grasp.kind, grasp.chosen, grasp.reasons) == ("grasp", 1, "nearest rectangle to the box centre, K > 0.5")


def test_perception_record_is_exact_and_images_decode(synthetic):
    _, log, written = synthetic
    frame = written["frame"]
    (p,) = log.perceptions
    assert (p.seq, p.tick, p.stamp_ns, p.target_id, p.chosen_grasp) == (0, 1, 200_000_000, 2, 1)
    assert p.detections == DETECTIONS and p.grasps == GRASPS and p.object_ids == [0, 1, 2]
    np.testing.assert_array_equal(p.adjacency, ADJACENCY)
    assert p.intrinsics == K
    np.testing.assert_array_equal(p.T_base_camera, frame.T_base_camera)
    assert p.color_image.format == "jpeg" and p.color_image.frame_id == T.FRAME_CAMERA
    rgb = p.color()
    assert rgb.shape == frame.color.shape and np.abs(rgb.astype(int) - frame.color).mean() < 3  # JPEG, smooth image
    assert p.depth_image.encoding == "16UC1" and p.depth_image.step == K.width * 2
    depth = p.depth_m()
    assert depth[0, 0] == 0.0 and np.abs(depth - frame.depth_m).max() <= 0.0005 + 1e-6  # millimetres
    rebuilt = p.frame()
    assert rebuilt is not None and rebuilt.intrinsics == K and rebuilt.stamp == frame.stamp
    adjacency_msg = log.topic(T.ADJACENCY)[0].data
    assert adjacency_msg["object_ids"] == [0, 1, 2] and adjacency_msg["labels"] == ["box", "can", "cup"]


def test_calibration_annotations_and_transforms(synthetic):
    _, log, written = synthetic
    cal = log.topic(T.COLOR_CALIBRATION)[0].data
    assert (cal.width, cal.height, cal.frame_id) == (K.width, K.height, T.FRAME_CAMERA)
    assert list(cal.K) == [150.0, 0, 80.0, 0, 150.0, 60.0, 0, 0, 1] and list(cal.P)[:4] == [150.0, 0, 80.0, 0]
    ann = log.topic(T.ANNOTATIONS)[0].data
    assert len(ann.points) == len(DETECTIONS) + len(GRASPS) and len(ann.texts) == len(DETECTIONS)
    assert all(a.type == PointsAnnotation.LINE_LOOP for a in ann.points)
    target_box = ann.points[2]
    assert [(q.x, q.y) for q in target_box.points] == [(90, 10), (150, 10), (150, 60), (90, 60)]
    assert (target_box.outline_color.g, target_box.thickness) == (pytest.approx(COLOURS["target"][1]), 4.0)
    assert "TARGET" in ann.texts[2].text and "TARGET" not in ann.texts[0].text
    chosen = ann.points[len(DETECTIONS) + 1]
    np.testing.assert_allclose([(q.x, q.y) for q in chosen.points], GRASPS[1].corners(), atol=1e-9)
    assert chosen.outline_color.r == pytest.approx(COLOURS["chosen_grasp"][0])
    tf_msgs = [m.data for m in log.topic(T.TF)]
    at_perception = [m.data for m in log.topic(T.TF) if len(m.data.transforms) == 1]  # the perception's own
    assert len(tf_msgs) == 11 and [t.child_frame_id for t in at_perception[0].transforms] == [T.FRAME_CAMERA]
    assert at_perception[0].transforms[0].timestamp.ToNanoseconds() == 200_000_000
    cam, ee = tf_msgs[-1].transforms
    assert (cam.parent_frame_id, cam.child_frame_id, ee.child_frame_id) == (T.FRAME_BASE, T.FRAME_CAMERA,
                                                                              T.FRAME_END_EFFECTOR)
    q = [cam.rotation.x, cam.rotation.y, cam.rotation.z, cam.rotation.w]
    np.testing.assert_allclose(Pose(np.zeros(3), np.array(q)).matrix()[:3, :3], written["frame"].T_base_camera[:3, :3],
                               atol=1e-12)
    assert (ee.translation.x, ee.translation.z) == (0.4, pytest.approx(0.3 - 0.09))
    assert ee.timestamp.ToNanoseconds() == 1_000_000_000


def test_joint_states_gripper_scene_trajectory_and_log(synthetic):
    _, log, _ = synthetic
    js = log.topic(T.JOINT_STATES)
    assert len(js) == 10
    last = js[-1].data
    assert [j.name for j in last.joints] == JOINTS
    np.testing.assert_allclose([j.position for j in last.joints], np.linspace(0, 0.5, 6) + 0.09)
    assert all(j.velocity == pytest.approx(0.1) for j in last.joints)
    grip = [m.data for m in log.topic(T.GRIPPER)]
    assert grip[6] == {"positions": [0.06, 0.06], "holding": True} and grip[0]["holding"] is False
    scenes = [m.data for m in log.topic(T.SCENE_OBJECTS)]
    first = {e.id: e for e in scenes[0].entities}
    assert set(first) == {"box_0", "can_1", "ball_2"}
    assert len(first["box_0"].cubes) == 1 and len(first["can_1"].cylinders) == 1 and len(first["ball_2"].spheres) == 1
    assert first["box_0"].cubes[0].color.r == 1.0 and first["box_0"].texts[0].text == "box"
    assert first["can_1"].cylinders[0].pose.position.y == pytest.approx(0.1)
    assert [d.id for d in scenes[-1].deletions] == ["ball_2"]  # the picked object leaves the 3-D scene
    assert scenes[-1].deletions[0].type == SceneEntityDeletion.MATCHING_ID and scenes[-2].deletions == []
    (traj,) = [m.data for m in log.topic(T.TRAJECTORY)]
    line = traj.entities[0].lines[0]
    assert traj.entities[0].frame_id == T.FRAME_BASE and [(p.x, p.y, p.z) for p in line.points][-1] == (0.5, 0.1, 0.05)
    (line_msg,) = [m.data for m in log.topic(T.LOG)]
    assert (line_msg.level, line_msg.message, line_msg.name) == (Log.WARNING, "gripper slipped, retrying", "executive")


def test_lossless_options_png_colour_and_32fc1_depth_and_downsampling(tmp_path):
    frame = make_frame(seed=3)
    with RunLogger(tmp_path / "a.mcap", {}, color_format="png", depth_encoding="32FC1") as log:
        log.perception(5, frame, [], [], None, [], None)
    with RunLogger(tmp_path / "b.mcap", {}, depth_downsample=4) as log:
        log.perception(5, frame, [], [], None, [], None)
    (a,) = read_log(tmp_path / "a.mcap").perceptions
    np.testing.assert_array_equal(a.color(), frame.color)
    np.testing.assert_array_equal(a.depth_m(), frame.depth_m)
    assert a.adjacency is None and a.detections == []
    b_log = read_log(tmp_path / "b.mcap")
    depth = b_log.perceptions[0].depth_image
    assert (depth.width, depth.height) == (K.width // 4, K.height // 4)
    np.testing.assert_allclose(decode_depth(depth), np.round(frame.depth_m[::4, ::4] * 1000) / 1000, atol=1e-6)
    cal = b_log.topic(T.DEPTH_CALIBRATION)[0].data
    assert (cal.width, cal.K[0]) == (K.width // 4, pytest.approx(K.fx / 4))


def test_writer_rejects_inconsistent_input(tmp_path):
    with RunLogger(tmp_path / "c.mcap", {}) as log:
        with pytest.raises(ValueError, match="adjacency"):
            log.perception(1, None, DETECTIONS, [], np.zeros((2, 2)), None, None)
        with pytest.raises(ValueError, match="no 'status'"):
            log.tick(0, 1, [{"uid": 1, "name": "root"}], [], "RUNNING")
        with pytest.raises(ValueError, match="log level"):
            log.log(1, "loud", "x")
        with pytest.raises(ValueError, match="shape"):
            log.scene_objects(1, [{"id": 1, "shape": "cone", "size": [1, 1, 1], "position": [0, 0, 0]}])
    with pytest.raises(TypeError, match="metadata section 'seeds'"):
        RunLogger(tmp_path / "d.mcap", {"seeds": 3})


def test_context_manager_records_an_exception_as_the_final_status(tmp_path):
    path = tmp_path / "e.mcap"
    with pytest.raises(RuntimeError, match="boom"):
        with RunLogger(path, {}) as log:
            log.tick(0, 10, [{"uid": 1, "name": "root", "status": "RUNNING"}], [], "RUNNING")
            raise RuntimeError("boom")
    read = read_log(path)
    assert read.complete and read.final_status == "ERROR: RuntimeError: boom"
    assert read.topic(T.LOG)[-1].data.level == Log.FATAL and "boom" in read.topic(T.LOG)[-1].data.message


def test_ctrl_c_finishes_the_file_with_status_interrupted(tmp_path):
    path = tmp_path / "f.mcap"
    with pytest.raises(KeyboardInterrupt):
        with RunLogger(path, {}) as log:
            log.tick(0, 10, [{"uid": 1, "name": "root", "status": "RUNNING"}], [], "RUNNING")
            raise KeyboardInterrupt
    read = read_log(path)
    assert read.complete and read.final_status == "INTERRUPTED" and [t.tick for t in read.ticks] == [0]


def test_the_same_run_gives_the_same_log_up_to_wall_clock_stamps(tmp_path):
    """Determinism: every message is byte-identical except the wall-clock time in /run/status."""
    logs = []
    for name in ("a.mcap", "b.mcap"):
        write_synthetic_log(tmp_path / name)
        logs.append(read_log(tmp_path / name))
    a, b = logs
    assert a.messages.keys() == b.messages.keys()
    for topic in a.messages:
        for ma, mb in zip(a.messages[topic], b.messages[topic], strict=True):
            assert ma.log_time_ns == mb.log_time_ns
            if topic == T.RUN_STATUS:
                ma.data.pop("wall_time_ns"), mb.data.pop("wall_time_ns")
            if not isinstance(ma.data, dict):
                assert ma.data.SerializeToString() == mb.data.SerializeToString(), topic
            else:
                assert ma.data == mb.data, topic
