"""NodeRegistry: what may be registered, and default_registry's handling of executive.nodes."""

from __future__ import annotations

import sys

import pytest

from executive.bt import InputPort, Node, NodeRegistry
from executive.bt import registry as registry_module
from executive.bt.controls import Sequence

from .scripted import MakeThing, test_registry


def test_builtins_are_registered_and_not_custom():
    reg = NodeRegistry()
    for node_id in ("Sequence", "SequenceWithMemory", "ReactiveSequence", "Fallback", "ReactiveFallback", "Parallel",
                    "IfThenElse", "WhileDoElse", "Inverter", "ForceSuccess", "ForceFailure", "RetryUntilSuccessful",
                    "Repeat", "Timeout", "Delay", "KeepRunningUntilFailure", "RunOnce", "AlwaysSuccess",
                    "AlwaysFailure", "Sleep", "SetBlackboard"):
        assert node_id in reg and reg.is_builtin(node_id)
    assert reg.custom() == []
    assert [c.ID for c in test_registry().custom()] == ["IsSet", "MakeThing", "Scripted", "UseThing"]


def test_register_refuses_badly_declared_classes():
    reg = NodeRegistry()
    with pytest.raises(ValueError, match="already registered"):
        reg.register(type("Other", (Node,), {"ID": "Sequence"}))
    with pytest.raises(ValueError, match="must be an identifier"):
        reg.register(type("NoId", (Node,), {}))
    with pytest.raises(ValueError, match="KIND must be one of"):
        reg.register(type("Odd", (Node,), {"ID": "Odd", "KIND": "Thing"}))
    with pytest.raises(TypeError, match="must subclass ControlNode"):
        reg.register(type("FakeControl", (Node,), {"ID": "FakeControl", "KIND": "Control"}))
    with pytest.raises(ValueError, match="names a port twice"):
        reg.register(type("Twice", (Node,), {"ID": "Twice", "PORTS": (InputPort("a"), InputPort("a"))}))
    with pytest.raises(ValueError, match="reserved"):
        reg.register(type("Sub", (Node,), {"ID": "SubTree"}))
    with pytest.raises(TypeError, match="not a node class"):
        reg.register(int)  # type: ignore[arg-type]
    reg.register(Sequence)  # the same class again is fine
    assert reg.register(MakeThing) is MakeThing


def test_default_registry_without_executive_nodes(monkeypatch):
    monkeypatch.setattr(registry_module, "NODES_MODULE", "executive._no_such_nodes_package")
    reg = registry_module.default_registry()
    assert reg.custom() == [] and "Sequence" in reg


def test_default_registry_registers_nodes_and_propagates_their_errors(tmp_path, monkeypatch):
    good = tmp_path / "good_nodes_pkg"
    good.mkdir()
    (good / "__init__.py").write_text("from tests.executive.bt.scripted import MakeThing\nNODES = [MakeThing]\n")
    bad = tmp_path / "bad_nodes_pkg"
    bad.mkdir()
    (bad / "__init__.py").write_text("import a_module_that_is_not_installed\nNODES = []\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry_module, "NODES_MODULE", "good_nodes_pkg")
    assert [c.ID for c in registry_module.default_registry().custom()] == ["MakeThing"]
    monkeypatch.setattr(registry_module, "NODES_MODULE", "bad_nodes_pkg")
    with pytest.raises(ModuleNotFoundError, match="a_module_that_is_not_installed"):
        registry_module.default_registry()
    sys.modules.pop("good_nodes_pkg", None)
