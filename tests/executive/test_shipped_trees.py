"""Every tree file we ship loads with the real node registry, and its <TreeNodesModel> block is current
(so Groot2 shows the ports the code really has)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from executive.bt.models import refresh_model
from executive.bt.registry import default_registry
from executive.bt.validate import validate_file

TREES = Path(__file__).resolve().parents[2] / "trees"
SHIPPED = sorted(TREES.glob("*.xml"))


def test_the_policies_are_there():
    names = {p.name for p in SHIPPED}
    assert {"unstack.xml", "unstack_oracle.xml", "unstack_topmost.xml", "unstack_topmost_learned.xml",
            "pick.xml"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_tree_has_no_problems(path):
    assert validate_file(str(path), default_registry()) == []


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_tree_model_block_is_current(path, tmp_path):
    copy = tmp_path / path.name
    shutil.copy(path, copy)
    assert refresh_model(str(copy), default_registry()) is False, f"run: executive trees models --write {path}"
    assert copy.read_text() == path.read_text()
