"""VMRD XML / grasp files and Cornell cpos files: writers and readers round-trip the twin labels."""

import numpy as np
import pytest

from perception.dataset.cornell import read_cornell_cpos, write_cornell_cpos
from perception.dataset.labels import ObjectLabel, SceneLabel
from perception.dataset.layout import DatasetIndex, ScenePaths
from perception.dataset.vmrd import read_vmrd_grasps, read_vmrd_xml, write_vmrd_grasps, write_vmrd_xml
from perception.grasp_convert import angle_diff_deg
from perception.types import GraspRect
from tests.perception.synth_piles import make_dataset


def chain_label() -> SceneLabel:
    """A (index 5) on B (index 2) on C (index 9), and D (index 1) beside them: A→B, B→C only."""
    objs = [
        ObjectLabel(index=5, category="book", box_xyxy=[10, 20, 50, 40], grasps=[[30, 30, 8, 24, 90.0]]),
        ObjectLabel(index=2, category="box", box_xyxy=[5.5, 15, 60, 45.25],
                    grasps=[[30, 30, 8, 40, -45], [20, 30, 8, 40, 0]]),
        ObjectLabel(index=9, category="plate", box_xyxy=[0, 0, 80, 60]),
        ObjectLabel(index=1, category="can", box_xyxy=[100, 10, 120, 40], grasps=[[110, 25, 6, 26, 10]]),
    ]
    a = [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 0], [0, 0, 0, 0]]
    return SceneLabel(scene_id="000007", seed=7, width=640, height=480, objects=objs, adjacency=a,
                      intrinsics={}, T_base_camera=np.eye(4).tolist())


def test_xml_states_father_as_supports_and_round_trips(tmp_path):
    label = chain_label()
    path = tmp_path / "a.xml"
    write_vmrd_xml(path, label, "000007.jpg")
    text = path.read_text()
    assert "<xmin>11</xmin>" in text and "<xmax>50</xmax>" in text  # VOC 1-based inclusive
    ann = read_vmrd_xml(path)
    assert ann.filename == "000007.jpg" and (ann.width, ann.height) == (640, 480)
    assert [o.index for o in ann.objects] == [5, 2, 9, 1]
    assert [o.name for o in ann.objects] == ["book", "box", "plate", "can"]
    a, b, c, d = ann.objects
    assert a.fathers == [2] and a.children == []  # A rests on B
    assert b.fathers == [9] and b.children == [5]
    assert c.fathers == [] and c.children == [2]
    assert d.fathers == [] and d.children == []
    np.testing.assert_array_equal(ann.adjacency(), label.adjacency_array())
    for o, lo in zip(ann.objects, label.objects, strict=True):
        assert o.box_xyxy == pytest.approx(tuple(lo.box_xyxy))


def test_adjacency_honours_a_relation_stated_on_one_side_only(tmp_path):
    path = tmp_path / "one_side.xml"
    path.write_text(
        "<annotation><filename>x.jpg</filename><size><width>10</width><height>10</height></size>"
        "<object><name>a</name><bndbox><xmin>1</xmin><ymin>1</ymin><xmax>5</xmax><ymax>5</ymax></bndbox>"
        "<index>1</index><father/><children><num>2</num></children></object>"
        "<object><name>b</name><bndbox><xmin>2</xmin><ymin>2</ymin><xmax>6</xmax><ymax>6</ymax></bndbox>"
        "<index>2</index><father/><children/></object></annotation>"
    )
    np.testing.assert_array_equal(read_vmrd_xml(path).adjacency(), [[0, 0], [1, 0]])  # 2 rests on 1


@pytest.mark.parametrize(
    "body, match",
    [
        ("<annotation><size><width>1</width><height>1</height></size><object><name>a</name></object></annotation>",
         "object 1: missing <bndbox>"),
        ("<annotation><size><width>w</width><height>1</height></size></annotation>", "<width> must be a number"),
        ("<annotation><size><width>4</width><height>4</height></size><object><name>a</name><bndbox><xmin>1</xmin>"
         "<ymin>1</ymin><xmax>2</xmax><ymax>2</ymax></bndbox><index>1</index><father><num>3</num></father>"
         "</object></annotation>", "names index 3"),
        ("<annotation><size>", "not XML"),
        ("<voc/>", "expected <annotation>"),
    ],
)
def test_xml_errors_name_file_and_field(tmp_path, body, match):
    path = tmp_path / "bad.xml"
    path.write_text(body)
    with pytest.raises(ValueError, match=match) as e:
        read_vmrd_xml(path)
    assert str(path) in str(e.value)


def test_missing_xml_file(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        read_vmrd_xml(tmp_path / "none.xml")


def test_grasp_file_round_trip(tmp_path):
    label = chain_label()
    path = tmp_path / "g.txt"
    write_vmrd_grasps(path, label)
    got = read_vmrd_grasps(path)
    want = [(g, o.index) for o in label.objects for g in o.grasp_rects()]
    assert len(got) == len(want) == 4
    for (r, i), (g, j) in zip(got, want, strict=True):
        assert i == j
        assert (r.cx, r.cy, r.h, r.w) == pytest.approx((g.cx, g.cy, g.h, g.w), abs=2e-3)
        assert angle_diff_deg(r.theta_deg, g.theta_deg) < 1e-3
        assert -90 <= r.theta_deg < 90


def test_grasp_file_error_names_line(tmp_path):
    path = tmp_path / "g.txt"
    path.write_text("0 0 10 0 10 5 0 5 1\n0 0 10 0 10 5 0 5\n")
    with pytest.raises(ValueError, match=r"g.txt:2"):
        read_vmrd_grasps(path)


def test_cornell_file_round_trip_and_errors(tmp_path):
    rects = [GraspRect(320, 240, 10, 50, -90), GraspRect(100.5, 80.25, 12, 33, 17.5)]
    path = tmp_path / "pcd0100cpos.txt"
    write_cornell_cpos(path, rects)
    back = read_cornell_cpos(path)
    assert len(back) == 2
    for r, g in zip(back, rects, strict=True):
        assert (r.cx, r.cy, r.h, r.w) == pytest.approx((g.cx, g.cy, g.h, g.w), abs=2e-3)
        assert angle_diff_deg(r.theta_deg, g.theta_deg) < 1e-3
    path.write_text("1 2\n3 4\n5 6\n7 nan\n8 9\n")
    with pytest.raises(ValueError, match="pcd0100cpos.txt"):
        read_cornell_cpos(path)
    with pytest.raises(ValueError, match="cannot read"):
        read_cornell_cpos(tmp_path / "missing.txt")


def test_dataset_in_twin_layout_round_trips_through_all_readers(tmp_path):
    root = make_dataset(tmp_path / "ds", n_scenes=3, seed=4)
    index = DatasetIndex.load(root)
    assert len(index.scene_ids) == 3
    for sid in index.scene_ids:
        paths = ScenePaths(root, sid)
        label = SceneLabel.load(paths.label)
        ann = read_vmrd_xml(paths.vmrd_xml)
        np.testing.assert_array_equal(ann.adjacency(), label.adjacency_array())
        grasps = read_vmrd_grasps(paths.vmrd_grasps)
        cornell = read_cornell_cpos(paths.cornell_cpos)
        flat = [g for o in label.objects for g in o.grasp_rects()]
        assert len(grasps) == len(cornell) == len(flat)
        for (r, _), c, g in zip(grasps, cornell, flat, strict=True):
            assert (r.cx, r.cy, r.w) == pytest.approx((g.cx, g.cy, g.w), abs=2e-3)
            assert (c.cx, c.cy, c.w) == pytest.approx((g.cx, g.cy, g.w), abs=2e-3)
