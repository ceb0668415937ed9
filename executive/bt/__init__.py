"""The behaviour-tree runtime: BehaviorTree.CPP v4 tree files on py_trees.

    from executive.bt import default_registry, load_tree, Status
    tree = load_tree("trees/unstack.xml", default_registry(), context, clock)
    while tree.tick() == Status.RUNNING: ...

Modules, one idea each: ports (typed ports, `{key}` bindings), node (the base class of our nodes),
blackboard (scoped blackboards), controls / decorators / leaves (BT.CPP's builtins with BT.CPP's
semantics), registry (node IDs → classes), xmlfile (reading files and includes), loader (checking,
expanding SubTrees, building), validate (problems with file:line), models (the TreeNodesModel),
runtime (a loaded tree: tick, snapshot, blackboard activity).
"""

from py_trees.common import Status

from executive.bt.blackboard import Blackboard, Scope
from executive.bt.errors import Problem, TreeFileError, TreeRuntimeError
from executive.bt.loader import check_file, instantiate_node, load_tree
from executive.bt.models import palette_xml, refresh_model, tree_nodes_model_xml
from executive.bt.node import SKIPPED, Node, NodeConfig
from executive.bt.ports import NO_DEFAULT, InoutPort, InputPort, OutputPort, Port
from executive.bt.registry import NodeRegistry, default_registry
from executive.bt.runtime import RuntimeTree
from executive.bt.validate import validate_file, validate_files

__all__ = [
    "NO_DEFAULT", "SKIPPED", "Blackboard", "InoutPort", "InputPort", "Node", "NodeConfig", "NodeRegistry", "OutputPort",
    "Port", "Problem", "RuntimeTree", "Scope", "Status", "TreeFileError", "TreeRuntimeError", "check_file",
    "default_registry", "instantiate_node", "load_tree", "palette_xml", "refresh_model", "tree_nodes_model_xml",
    "validate_file", "validate_files",
]
