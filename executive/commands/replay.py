"""`executive replay LOG`: explain a logged run offline.

    executive replay runs/run-….mcap                 the timeline: tick, time, root status, the tree's tip,
                                                    decisions and outcomes
    executive replay LOG --tick N                    one tick: the tree with statuses, blackboard, adjacency
    executive replay LOG --export DIR                annotated PNGs of every perception and its adjacency matrix
    executive replay LOG --json                      the timeline (or, with --tick, the tick) as JSON lines
    executive replay LOG --tree OTHER.xml            counterfactual: the logged perception through another tree
    executive replay LOG --insecure                  each insecure pick of a twin run: what it disturbed, how far,
                                                    and during which node it went past the rule

A log whose run was killed or whose bytes are damaged is read as far as it goes, with a warning
on stderr naming the byte offset where it ends; a file that is not an MCAP log is refused (exit 2).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path
from typing import Any, TextIO

from executive.errors import UsageError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("replay", help="explain a logged run (timeline, one tick, images, counterfactual)",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("log", metavar="LOG", help="the run's MCAP log")
    parser.add_argument("--tick", type=int, metavar="N", help="show tick N: the tree, the blackboard, the adjacency")
    parser.add_argument("--export", metavar="DIR", help="write annotated PNGs of every perception to DIR")
    parser.add_argument("--json", action="store_true", help="print JSON lines instead of text")
    parser.add_argument("--tree", metavar="OTHER.xml", help="re-decide the logged perceptions with another tree")
    parser.add_argument("--insecure", action="store_true",
                        help="each insecure pick: the objects it disturbed and during which node (twin runs)")
    parser.set_defaults(func=run)


def _load(path: str) -> Any:
    from executive.runlog.reader import NotMcapError, read_log

    try:
        return read_log(path)
    except FileNotFoundError:
        raise UsageError(f"{path}: no such log file") from None
    except NotMcapError as e:
        raise UsageError(str(e)) from None
    except PermissionError:
        raise UsageError(f"{path}: permission denied") from None


def _warn(log: Any, err: TextIO) -> None:
    for w in log.warnings:
        print(f"warning: {log.path}: {w}", file=err)
    if not log.complete:
        last = log.last_tick
        where = "no tick was recovered" if last is None else f"the last tick read is {last.tick} (t={last.time_s:.3f}s)"
        ends = log.truncated_at_byte if log.truncated_at_byte is not None else log.file_size
        print(f"warning: {log.path}: the log is truncated at byte {ends} of {log.file_size}; {where}", file=err)


def _counterfactual(log: Any, tree: str) -> int:
    try:
        module = importlib.import_module("executive.runlog.counterfactual")
    except ModuleNotFoundError as e:
        if e.name != "executive.runlog.counterfactual":
            raise
        raise UsageError("--tree: counterfactual replay is not available yet "
                         "(executive/runlog/counterfactual.py is missing)") from None
    tree_path = Path(tree)
    if not tree_path.is_file():
        raise UsageError(f"--tree: {tree}: no such tree file")
    result = module.counterfactual(log, tree_path)
    return result if isinstance(result, int) else 0


def _json_lines(rows: list, out: TextIO) -> None:
    for row in rows:
        out.write(json.dumps(row, separators=(",", ":")) + "\n")


def _print_timeline(log: Any, as_json: bool, out: TextIO) -> None:
    from executive.runlog.timeline import build_timeline, format_entry

    entries = build_timeline(log)
    if as_json:
        _json_lines(entries, out)
        return
    meta = log.metadata.get("tree", {})
    print(f"log {log.path}: {len(log.ticks)} ticks, {len(log.decisions)} decisions, {len(log.perceptions)} "
          f"perceptions, final status {log.final_status or '(none: the run did not finish its log)'}"
          + (f", tree {meta['file']}" if "file" in meta else ""), file=out)
    print(f"{'tick':>11}  {'time':>10}  {'root':<8}  tip  | decisions; outcomes", file=out)
    for e in entries:
        print(format_entry(e), file=out)


def _print_insecure(log: Any, as_json: bool, out: TextIO) -> None:
    from executive.runlog.disturbances import format_insecure, insecure_picks

    picks = insecure_picks(log)
    if as_json:
        _json_lines(picks, out)
        return
    print(f"log {log.path}: {len(picks)} insecure pick{'' if len(picks) == 1 else 's'}", file=out)
    for p in picks:
        print(format_insecure(p), file=out)


def _print_tick(log: Any, n: int, as_json: bool, out: TextIO) -> None:
    from executive.runlog.timeline import draw_tree, format_adjacency

    try:
        t = log.tick(n)
    except KeyError:
        if not log.ticks:
            raise UsageError(f"--tick {n}: the log holds no ticks") from None
        raise UsageError(f"--tick {n}: not in the log (ticks {log.ticks[0].tick}..{log.ticks[-1].tick})") from None
    decisions = log.decisions_at(n)
    p = log.perception_at(n)
    if as_json:
        record = {"tick": t.tick, "time_s": t.time_s, "root_status": t.root_status, "tip": t.tip, "nodes": t.nodes,
                  "blackboard": t.blackboard, "blackboard_state": log.blackboard_at(n),
                  "decisions": [{"kind": d.kind, "chosen": d.chosen, "candidates": d.candidates, "scores": d.scores,
                                 "reasons": d.reasons} for d in decisions]}
        if p is not None and p.adjacency is not None:
            record["adjacency"] = {"perception": p.seq, "object_ids": p.object_ids, "matrix": p.adjacency.tolist(),
                                   "target_id": p.target_id}
        out.write(json.dumps(record, separators=(",", ":")) + "\n")
        return
    print(f"tick {t.tick}  t={t.time_s:.3f}s  root {t.root_status}  tip {t.tip or '-'}", file=out)
    print("\ntree:", file=out)
    print(draw_tree(t.nodes, t.tip) or "  (no node visited)", file=out)
    print("\nblackboard at this tick:", file=out)
    if not t.blackboard:
        print("  (no key read or written)", file=out)
    for e in t.blackboard:
        client = f" by {e['client']}" if e.get("client") else ""
        print(f"  {e['access']:<5} {e['key']}{client} = {json.dumps(e['value'])}", file=out)
    state = log.blackboard_at(n)
    others = {k: v for k, v in state.items() if k not in {e["key"] for e in t.blackboard}}
    if others:
        print("blackboard values logged earlier:", file=out)
        for k, v in others.items():
            print(f"  {k} = {json.dumps(v)}", file=out)
    if decisions:
        print("\ndecisions:", file=out)
    for d in decisions:
        print(f"  {d.kind}: chose {json.dumps(d.chosen)}", file=out)
        for i, c in enumerate(d.candidates):
            score = d.scores[i] if i < len(d.scores) else None
            reason = d.reasons[i] if isinstance(d.reasons, list) and i < len(d.reasons) else (
                d.reasons.get(str(c)) if isinstance(d.reasons, dict) and isinstance(c, (int, str)) else None)
            print(f"    {json.dumps(c)}  score {score}" + (f"  {reason}" if reason is not None else ""), file=out)
        if isinstance(d.reasons, str):
            print(f"    reason: {d.reasons}", file=out)
    if p is None:
        print("\nno perception up to this tick", file=out)
    elif p.adjacency is None:
        print(f"\nperception {p.seq} (tick {p.tick}): no adjacency matrix logged", file=out)
    else:
        print(f"\nadjacency of perception {p.seq} (tick {p.tick}); A[i][j] = P(i rests on j), * = target:", file=out)
        print(format_adjacency(p.object_ids, [d.label for d in p.detections], p.adjacency, p.target_id), file=out)


def run(args: argparse.Namespace, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """The command: exit 0 when the log was read (even a truncated one), 2 for bad input."""
    out = out or sys.stdout
    err = err or sys.stderr
    log = _load(args.log)
    _warn(log, err)
    if getattr(args, "tree", None):
        return _counterfactual(log, args.tree)
    if getattr(args, "export", None):
        from executive.runlog.render import export_perceptions

        try:
            written = export_perceptions(log, args.export)
        except OSError as e:
            raise UsageError(f"--export {args.export}: {e}") from None
        print(f"wrote {len(written)} images to {args.export}", file=err if args.json else out)
        if getattr(args, "tick", None) is None and not getattr(args, "json", False):
            return 0
    if getattr(args, "insecure", False):
        _print_insecure(log, bool(args.json), out)
    elif getattr(args, "tick", None) is not None:
        _print_tick(log, args.tick, bool(args.json), out)
    else:
        _print_timeline(log, bool(args.json), out)
    return 0
