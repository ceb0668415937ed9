"""What happened in a run, read from its tick snapshots: the tree's tip, outcomes, the timeline,
and the tree of one tick drawn as text.

A snapshot is the list of nodes visited in one tick, in visit order, each a dict with `uid`,
`parent_uid` (None for the root), `name`, `node_id`, `status`, `message`, `duration_s` and,
optionally, `kind` ("action", "condition", "control", "decorator", "subtree").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from executive.runlog.reader import RunLog

Node = Mapping[str, Any]
FINISHED = ("SUCCESS", "FAILURE")


def children_of(nodes: Sequence[Node]) -> dict[Any, list[Node]]:
    """parent uid → visited children in visit order (roots under the key None)."""
    uids = {n["uid"] for n in nodes}
    out: dict[Any, list[Node]] = {}
    for n in nodes:
        parent = n.get("parent_uid")
        out.setdefault(parent if parent in uids else None, []).append(n)
    return out


def _depths(nodes: Sequence[Node]) -> dict[Any, int]:
    by_uid = {n["uid"]: n for n in nodes}
    depth: dict[Any, int] = {}
    for n in nodes:
        chain, cur = [], n
        while cur is not None and cur["uid"] not in depth and len(chain) <= len(nodes):
            chain.append(cur["uid"])
            cur = by_uid.get(cur.get("parent_uid"))
        base = -1 if cur is None or cur["uid"] not in depth else depth[cur["uid"]]
        for i, uid in enumerate(reversed(chain)):
            depth[uid] = base + 1 + i
    return depth


def leaves(nodes: Sequence[Node]) -> list[Node]:
    """Visited nodes none of whose children were visited (actions and conditions, mostly)."""
    parents = {n.get("parent_uid") for n in nodes}
    return [n for n in nodes if n["uid"] not in parents]


def tree_tip(nodes: Sequence[Node]) -> str:
    """Where the tree is: the deepest RUNNING node, else the last visited leaf ("" for an empty tick)."""
    if not nodes:
        return ""
    depth = _depths(nodes)
    running = [n for n in nodes if n.get("status") == "RUNNING"]
    if running:
        return str(max(running, key=lambda n: depth[n["uid"]])["name"])
    return str(leaves(nodes)[-1]["name"])


def outcomes(nodes: Sequence[Node], previous: Mapping[Any, str]) -> list[str]:
    """Leaves that finished this tick and are news: their status changed since they were last
    visited, or (for non-conditions) they were not visited in the previous tick."""
    out = []
    for n in leaves(nodes):
        status = n.get("status")
        if status not in FINISHED:
            continue
        before = previous.get(n["uid"])
        if before != status and (before is not None or n.get("kind") != "condition"):
            out.append(f"{n['name']}: {status}")
    return out


def build_timeline(log: RunLog) -> list[dict[str, Any]]:
    """The run as spans of ticks: a span starts where the tip or root status changes, a decision
    is taken or an outcome happens, and runs through the quiet ticks after it."""
    decisions_by_tick: dict[int, list[dict[str, Any]]] = {}
    for d in log.decisions:
        decisions_by_tick.setdefault(d.tick, []).append({"kind": d.kind, "chosen": d.chosen})
    entries: list[dict[str, Any]] = []
    last_status: dict[Any, str] = {}
    previous_tick_status: dict[Any, str] = {}
    for t in log.ticks:
        done = outcomes(t.nodes, _lookup(t.nodes, last_status, previous_tick_status))
        decisions = decisions_by_tick.get(t.tick, [])
        prev = entries[-1] if entries else None
        quiet = prev is not None and not done and not decisions and prev["tip"] == t.tip \
            and prev["root_status"] == t.root_status
        if quiet:
            prev["last_tick"] = t.tick
            prev["end_time_s"] = t.time_s
        else:
            entries.append({"tick": t.tick, "last_tick": t.tick, "time_s": t.time_s, "end_time_s": t.time_s,
                            "root_status": t.root_status, "tip": t.tip, "decisions": decisions, "outcomes": done})
        previous_tick_status = {n["uid"]: n.get("status") for n in t.nodes}
        last_status.update(previous_tick_status)
    # Decisions of a tick whose snapshot is missing (the run died mid-tick, a chunk was lost).
    logged = {t.tick for t in log.ticks}
    for tick in sorted(set(decisions_by_tick) - logged):
        time_s = min(d.stamp_ns for d in log.decisions if d.tick == tick) / 1e9
        entries.append({"tick": tick, "last_tick": tick, "time_s": time_s, "end_time_s": time_s,
                        "root_status": "?", "tip": "", "decisions": decisions_by_tick[tick], "outcomes": []})
    entries.sort(key=lambda e: e["tick"])
    return entries


def _lookup(nodes: Sequence[Node], last_status: Mapping[Any, str], previous_tick: Mapping[Any, str]) -> dict[Any, str]:
    """Each node's status to compare with: conditions their last visit, other nodes the previous tick."""
    out = {}
    for n in nodes:
        source = last_status if n.get("kind") == "condition" else previous_tick
        if n["uid"] in source:
            out[n["uid"]] = source[n["uid"]]
    return out


def _short(value: Any, limit: int = 60) -> str:
    text = value if isinstance(value, str) else repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def format_entry(entry: Mapping[str, Any]) -> str:
    ticks = str(entry["tick"]) if entry["last_tick"] == entry["tick"] else f"{entry['tick']}-{entry['last_tick']}"
    parts = [f"{ticks:>11}", f"{entry['time_s']:9.3f}s", f"{entry['root_status']:<8}", entry["tip"] or "-"]
    for d in entry["decisions"]:
        parts.append(f"decide {d['kind']} -> {_short(d['chosen'])}")
    for o in entry["outcomes"]:
        parts.append(o)
    return "  ".join(parts[:4]) + ("  | " + "; ".join(parts[4:]) if len(parts) > 4 else "")


def draw_tree(nodes: Sequence[Node], tip: str | None = None) -> str:
    """The visited nodes as an indented ASCII tree with status, time spent and feedback message."""
    kids = children_of(nodes)
    lines: list[str] = []

    def label(n: Node) -> str:
        text = f"{n['name']}"
        if n.get("node_id") and n.get("node_id") != n["name"]:
            text += f" ({n['node_id']})"
        text += f" [{n.get('status', '?')}]"
        duration = n.get("duration_s")
        if isinstance(duration, (int, float)):
            text += f" {duration * 1e3:.2f} ms"
        if n.get("message"):
            text += f'  "{n["message"]}"'
        if tip is not None and n["name"] == tip and n.get("status") == "RUNNING":
            text += "  <- tip"
        return text

    def walk(n: Node, prefix: str, last: bool, is_root: bool) -> None:
        lines.append(label(n) if is_root else f"{prefix}{'`-- ' if last else '|-- '}{label(n)}")
        child_prefix = "" if is_root else prefix + ("    " if last else "|   ")
        children = kids.get(n["uid"], [])
        for i, c in enumerate(children):
            walk(c, child_prefix, i == len(children) - 1, False)

    for root in kids.get(None, []):
        walk(root, "", True, True)
    return "\n".join(lines)


def format_adjacency(object_ids: Sequence[int], labels: Sequence[str], matrix: Any, target_id: int | None) -> str:
    """A[i][j] = P(i rests on j) as a table with object ids (and labels) on both axes."""
    n = len(object_ids)
    names = [f"{oid}:{labels[i]}" if i < len(labels) else str(oid) for i, oid in enumerate(object_ids)]
    width = max([6, *(len(s) for s in names)])
    head = " " * width + " " + " ".join(f"{oid:>5}" for oid in object_ids)
    rows = [head]
    for i in range(n):
        mark = "*" if target_id is not None and object_ids[i] == target_id else " "
        cells = " ".join(f"{float(matrix[i][j]):5.2f}" for j in range(n))
        rows.append(f"{names[i]:>{width}}{mark}{cells}")
    return "\n".join(rows)
