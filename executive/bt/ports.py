"""Typed ports: how a node declares what it reads and writes, as BehaviorTree.CPP does.

A node class lists its ports in `PORTS`:

    PORTS = (
        InputPort("threshold", float, default=0.5, description="adjacency probability cut"),
        InputPort("graph", StackGraph, description="the reasoned scene"),      # a named type
        OutputPort("target", int, description="index of the chosen object"),
    )

In a tree file every port is an attribute. `{key}` binds it to a blackboard entry (`{@key}` to the
entry of the root tree, `{=}` to the entry named like the port); anything else is a literal string,
converted once, when the tree is loaded, to the port's type:

- `bool`: true/false/1/0 (BT.CPP also accepts True/TRUE/False/FALSE)
- `int`: a decimal integer; `float`: a decimal number (not NaN); `str`: as written
- `list[int]`, `list[float]`, `list[str]`: items separated by `;` (BT.CPP's vector convention)
- `any`: no conversion, no check
- a named type (`"StackGraph"`, or a class such as `StackGraph`): an arbitrary Python object that
  can only travel through the blackboard, so it must be bound with `{key}`; given a class, values
  are checked with isinstance when read and written.

Output and inout ports must always be `{key}` bindings. A port is required unless it has a default
(a typed value, a literal string, or a `{key}` default binding, as in BT.CPP); optional ports
without a default read as missing (`Node.has_input` is False) and an unbound optional output
silently drops what is written to it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

DIRECTIONS = ("input", "output", "inout")
RESERVED_ATTRIBUTES = ("name", "ID")


class _NoDefault:
    def __repr__(self) -> str:
        return "NO_DEFAULT"


NO_DEFAULT: Any = _NoDefault()
"""Marker for a port without a default value."""

_KEY_RE = re.compile(r"^\{(@?)([^{}\s@]+|=)\}$")
_PORT_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class KeyRef:
    """A `{key}` binding: the key as written (`root` when written `{@key}`)."""

    key: str
    root: bool = False

    def __str__(self) -> str:
        return "{" + ("@" if self.root else "") + self.key + "}"


def looks_like_key(text: str) -> bool:
    """True when the text is meant as a blackboard binding (`{...}`), valid or not."""
    return len(text) >= 2 and text.startswith("{") and text.endswith("}")


def parse_key(text: str, port_name: str) -> KeyRef | None:
    """The binding in `text`, or None when it is a literal. Raises ValueError for a malformed `{…}`."""
    if not looks_like_key(text):
        return None
    m = _KEY_RE.match(text)
    if m is None:
        raise ValueError(f"malformed blackboard key {text!r} (expected {{name}}, {{@name}} or {{=}})")
    root, key = m.group(1) == "@", m.group(2)
    return KeyRef(port_name if key == "=" else key, root)


def is_valid_port_name(name: str) -> bool:
    """BT.CPP's rule: starts with a letter, not `name`/`ID`, no leading underscore (reserved)."""
    return bool(_PORT_NAME_RE.match(name)) and name not in RESERVED_ATTRIBUTES


# --------------------------------------------------------------------------------------------- types


@dataclass(frozen=True)
class PortType:
    """A port's type: its name (as exported to Groot2), how literals convert and how values check."""

    name: str
    convert: Callable[[str], Any] | None  # None: no literal form (named types)
    check: Callable[[Any], bool]
    scalar: bool = False  # strings found on the blackboard are converted (BT.CPP's convertFromString)

    @property
    def accepts_literals(self) -> bool:
        return self.convert is not None


def parse_bool(text: str) -> bool:
    if text in ("true", "True", "TRUE", "1"):
        return True
    if text in ("false", "False", "FALSE", "0"):
        return False
    raise ValueError(f"expected a bool (true/false/1/0), got {text!r}")


def _to_int(text: str) -> int:
    s = text.strip()
    if not re.fullmatch(r"[+-]?\d+", s):
        raise ValueError(f"expected an integer, got {text!r}")
    return int(s)


def _to_float(text: str) -> float:
    try:
        value = float(text.strip())
    except ValueError:
        raise ValueError(f"expected a number, got {text!r}") from None
    if math.isnan(value):
        raise ValueError(f"expected a number, got {text!r}")
    return value


def _list_of(item: Callable[[str], Any]) -> Callable[[str], list]:
    def convert(text: str) -> list:
        if text.strip() == "":
            return []
        try:
            return [item(part) for part in text.split(";")]
        except ValueError as e:
            raise ValueError(f"in the ';'-separated list {text!r}: {e}") from None

    return convert


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_float(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


_SCALARS: dict[str, PortType] = {
    "bool": PortType("bool", parse_bool, lambda v: isinstance(v, bool), scalar=True),
    "int": PortType("int", _to_int, _is_int, scalar=True),
    "float": PortType("float", _to_float, _is_float, scalar=True),
    "str": PortType("str", str, lambda v: isinstance(v, str), scalar=True),
    "any": PortType("any", str, lambda v: True),
    "list[int]": PortType("list[int]", _list_of(_to_int),
                          lambda v: isinstance(v, list | tuple) and all(map(_is_int, v)), scalar=True),
    "list[float]": PortType("list[float]", _list_of(_to_float),
                            lambda v: isinstance(v, list | tuple) and all(map(_is_float, v)), scalar=True),
    "list[str]": PortType("list[str]", _list_of(str),
                          lambda v: isinstance(v, list | tuple) and all(isinstance(x, str) for x in v), scalar=True),
}
_PY_SCALARS = {bool: "bool", int: "int", float: "float", str: "str"}


def port_type(spec: str | type) -> PortType:
    """The PortType for a type spec: bool/int/float/str (or their names), "any", "list[…]", or a named type."""
    if isinstance(spec, type):
        if spec in _PY_SCALARS:
            return _SCALARS[_PY_SCALARS[spec]]
        cls = spec
        return PortType(cls.__name__, None, lambda v: v is None or isinstance(v, cls))
    if not isinstance(spec, str) or not spec:
        raise TypeError(f"a port type is a type or a non-empty type name, not {spec!r}")
    if spec in _SCALARS:
        return _SCALARS[spec]
    return PortType(spec, None, lambda v: True)


def format_literal(value: Any) -> str:
    """A typed value written back as BT.CPP literal text (for defaults in the TreeNodesModel)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return ";".join(format_literal(v) for v in value)
    return str(value)


# --------------------------------------------------------------------------------------------- ports


@dataclass(frozen=True)
class Port:
    """One port of a node: name, direction, type, default, whether it must be given, and what it is."""

    name: str
    direction: str = "input"
    type: str | type = "str"
    default: Any = NO_DEFAULT
    required: bool | None = None  # None: required exactly when there is no default
    description: str = ""
    ptype: PortType = field(init=False, repr=False, compare=False)
    default_key: KeyRef | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not is_valid_port_name(self.name):
            raise ValueError(f"invalid port name {self.name!r}: it must start with a letter, use letters, "
                             "digits and '_', and not be 'name' or 'ID'")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"port {self.name!r}: direction must be one of {DIRECTIONS}, not {self.direction!r}")
        object.__setattr__(self, "ptype", port_type(self.type))
        key, default = None, self.default
        if isinstance(default, str) and looks_like_key(default):
            key = parse_key(default, self.name)
        elif default is not NO_DEFAULT:
            if self.direction == "output":
                raise ValueError(f"output port {self.name!r}: a default must be a {{key}} binding")
            if isinstance(default, str) and self.ptype.accepts_literals and self.ptype.name != "str":
                default = convert_literal(self, default)
            elif not self.ptype.check(default):
                raise ValueError(f"port {self.name!r}: default {default!r} does not fit type {self.ptype.name}")
        object.__setattr__(self, "default", default)
        object.__setattr__(self, "default_key", key)
        if self.required is None:
            object.__setattr__(self, "required", self.default is NO_DEFAULT)

    @property
    def type_name(self) -> str:
        return self.ptype.name

    @property
    def has_default(self) -> bool:
        return self.default is not NO_DEFAULT

    @property
    def reads(self) -> bool:
        return self.direction in ("input", "inout")

    @property
    def writes(self) -> bool:
        return self.direction in ("output", "inout")

    def default_text(self) -> str | None:
        """The default as it appears in a tree file / the TreeNodesModel, or None."""
        if self.default_key is not None:
            return str(self.default_key)
        return None if self.default is NO_DEFAULT else format_literal(self.default)


def InputPort(name: str, type: str | type = "str", default: Any = NO_DEFAULT, description: str = "",
              required: bool | None = None) -> Port:
    """A port the node reads (a literal or a `{key}`)."""
    return Port(name, "input", type, default, required, description)


def OutputPort(name: str, type: str | type = "str", description: str = "", default: Any = NO_DEFAULT,
               required: bool | None = None) -> Port:
    """A port the node writes: always a `{key}` (default: a `{key}` used when the file names none)."""
    return Port(name, "output", type, default, required, description)


def InoutPort(name: str, type: str | type = "str", description: str = "", default: Any = NO_DEFAULT,
              required: bool | None = None) -> Port:
    """A port the node reads and writes: always a `{key}`."""
    return Port(name, "inout", type, default, required, description)


def convert_literal(port: Port, text: str) -> Any:
    """Convert a literal attribute value to the port's type; ValueError with a message naming the port."""
    if not port.ptype.accepts_literals:
        raise ValueError(f"port '{port.name}' has type {port.type_name}, which has no literal form: "
                         f"bind it to a blackboard entry with {{key}}, not {text!r}")
    try:
        return port.ptype.convert(text)
    except ValueError as e:
        raise ValueError(f"port '{port.name}' ({port.type_name}): {e}") from None


def coerce_value(port: Port, value: Any) -> Any:
    """A blackboard value as the port's type: strings convert for scalar types (SetBlackboard writes
    strings, as in BT.CPP); ints widen to float. Raises ValueError when the value does not fit."""
    ptype = port.ptype
    if isinstance(value, str) and ptype.scalar and ptype.name != "str":
        return ptype.convert(value)
    if ptype.name == "float" and _is_int(value):
        return float(value)
    if not ptype.check(value):
        raise ValueError(f"expected {ptype.name}, found {type(value).__name__} {_short(value)}")
    return value


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
