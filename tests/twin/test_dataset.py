"""Dataset export: files in the layout, read back through the VMRD and Cornell readers; determinism; CLI errors."""

import argparse
import json

import cv2
import numpy as np
import pytest

from executive.commands import dataset as dataset_cmd
from executive.errors import UsageError
from perception.dataset.cornell import read_cornell_cpos
from perception.dataset.labels import SceneLabel
from perception.dataset.layout import DatasetIndex, ScenePaths
from perception.dataset.vmrd import read_vmrd_grasps, read_vmrd_xml
from twin.dataset import generate
from twin.scene import PileConfig


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds")
    summary = generate(root, 6, 100, PileConfig(objects=(2, 4)), workers=2, progress=False)
    return root, summary


def test_layout_and_round_trip_through_the_readers(dataset):
    root, summary = dataset
    index = DatasetIndex.load(root)
    assert len(index.scene_ids) == 6 and summary["scenes"] == 6
    for sid in index.scene_ids:
        paths = ScenePaths(root, sid)
        label = SceneLabel.load(paths.label)
        rgb = cv2.imread(str(paths.color))
        depth = cv2.imread(str(paths.depth), cv2.IMREAD_UNCHANGED)
        assert rgb.shape == (480, 640, 3) and depth.dtype == np.uint16 and depth.shape == (480, 640)
        assert 300 < np.median(depth[depth > 0]) < 1500  # millimetres to the table
        vmrd = read_vmrd_xml(paths.vmrd_xml)
        assert [o.index for o in vmrd.objects] == [o.index for o in label.objects]
        np.testing.assert_array_equal(vmrd.adjacency(), label.adjacency_array())
        for o, v in zip(label.objects, vmrd.objects, strict=True):
            assert v.name == o.category
            np.testing.assert_allclose(v.box_xyxy, o.box_xyxy, atol=1.0)
        grasps = read_vmrd_grasps(paths.vmrd_grasps)
        expected = [(g, o.index) for o in label.objects for g in o.grasp_rects()]
        assert len(grasps) == len(expected)
        for (g, idx), (e, eidx) in zip(grasps, expected, strict=True):
            assert idx == eidx
            assert abs(g.cx - e.cx) < 0.01 and abs(g.w - e.w) < 0.01
        assert len(read_cornell_cpos(paths.cornell_cpos)) == len(expected)


def test_same_seed_gives_identical_label_files(dataset, tmp_path):
    root, _ = dataset
    generate(tmp_path, 2, 100, PileConfig(objects=(2, 4)), workers=1, progress=False)
    for sid in ("000000", "000001"):
        assert ScenePaths(root, sid).label.read_text() == ScenePaths(tmp_path, sid).label.read_text()
        assert ScenePaths(root, sid).vmrd_xml.read_text() == ScenePaths(tmp_path, sid).vmrd_xml.read_text()


def _args(*argv):
    p = argparse.ArgumentParser()
    dataset_cmd.register(p.add_subparsers())
    return p.parse_args(["dataset", "generate", *argv])


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--objects", "5:2"], "--objects"),
        (["--objects", "0:2"], "--objects"),
        (["--objects", "a:b"], "--objects"),
        (["--scenes", "0"], "--scenes"),
        (["--split", "val"], "--split"),
        (["--categories", "box,teapot"], "--categories"),
        (["--out", "/proc/forbidden/x"], "--out"),
    ],
)
def test_bad_input_names_the_option(argv, option, tmp_path):
    base = {"--out": str(tmp_path / "o"), "--scenes": "1"}
    for k in range(0, len(argv), 2):
        base[argv[k]] = argv[k + 1]
    args = _args(*[x for kv in base.items() for x in kv])
    with pytest.raises(UsageError, match=option):
        args.func(args)


def test_cli_prints_a_json_summary(tmp_path, capsys):
    args = _args("--out", str(tmp_path), "--scenes", "2", "--seed", "7", "--quiet")
    assert args.func(args) == 0
    assert json.loads(capsys.readouterr().out)["scenes"] == 2


@pytest.mark.parametrize(
    "text, message",
    [
        ("[]", "JSON object"),
        ('{"format": "twin-piles/1"}', "missing field"),
        ('{"format": "other"}', "format"),
        ("{", "not JSON"),
    ],
)
def test_a_bad_index_names_the_file_and_the_problem(tmp_path, text, message):
    (tmp_path / "index.json").write_text(text)
    with pytest.raises(ValueError, match=message):
        DatasetIndex.load(tmp_path)
