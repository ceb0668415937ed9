"""`executive trees validate|models`, called through the command functions (no full CLI import)."""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET

import pytest

from executive.commands import trees
from executive.errors import UsageError

from .scripted import test_registry, write
from .test_validate import BROKEN


def test_validate_exit_codes_and_messages(tmp_path, capsys):
    good = write(tmp_path, "<AlwaysSuccess/>")
    assert trees.validate_command(argparse.Namespace(files=[str(good)]), test_registry()) == 0
    assert capsys.readouterr().out == f"{good}: ok\n"
    bad = BROKEN / "missing_required_port.xml"
    assert trees.validate_command(argparse.Namespace(files=[str(good), str(bad)]), test_registry()) == 2
    lines = capsys.readouterr().out.splitlines()
    assert lines == [
        f"{good}: ok",
        f"{bad}:3: RetryUntilSuccessful is missing required port 'num_attempts' (int)",
        f"{bad}:4: Timeout is missing required port 'msec' (int)",
    ]


def test_models_prints_the_palette_and_writes_files(tmp_path, capsys):
    assert trees.models_command(argparse.Namespace(write=None), test_registry()) == 0
    root = ET.fromstring(capsys.readouterr().out)
    assert {e.get("ID") for e in root.find("TreeNodesModel")} == {"IsSet", "MakeThing", "Scripted", "UseThing"}
    path = write(tmp_path, "<AlwaysSuccess/>")
    assert trees.models_command(argparse.Namespace(write=[str(path)]), test_registry()) == 0
    assert capsys.readouterr().out == f"{path}: model refreshed\n"
    assert ET.parse(path).getroot().find("TreeNodesModel") is not None
    with pytest.raises(UsageError, match="cannot update the file"):
        trees.models_command(argparse.Namespace(write=[str(tmp_path / "absent.xml")]), test_registry())


def test_register_adds_the_subcommands():
    parser = argparse.ArgumentParser()
    trees.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["trees", "validate", "a.xml", "b.xml"])
    assert args.func is trees.validate_command and args.files == ["a.xml", "b.xml"]
    args = parser.parse_args(["trees", "models"])
    assert args.func is trees.models_command and args.write is None
