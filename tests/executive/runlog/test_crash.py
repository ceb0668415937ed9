"""kill -9 during a run: the log reads up to its last flushed tick and says where it ends."""

from __future__ import annotations

import argparse
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from executive.commands import replay
from executive.runlog import read_log

ROOT = Path(__file__).resolve().parents[3]


def _start(path: Path, mode: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "tests.executive.runlog.crash_child", str(path), mode],
                            cwd=ROOT, stdout=subprocess.PIPE, text=True)


def _wait_for(proc: subprocess.Popen, line: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        got = proc.stdout.readline()
        if got.strip() == line:
            return
        if not got and proc.poll() is not None:
            raise AssertionError(f"child exited with {proc.returncode} before printing {line!r}")
    raise AssertionError(f"child did not print {line!r}")


def _kill(proc: subprocess.Popen) -> str:
    os.kill(proc.pid, signal.SIGKILL)
    rest, _ = proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    return rest


def _replay(path: Path) -> tuple[str, str]:
    out, err = io.StringIO(), io.StringIO()
    args = argparse.Namespace(log=str(path), tick=None, export=None, json=False, tree=None)
    assert replay.run(args, out=out, err=err) == 0
    return out.getvalue(), err.getvalue()


def test_root_status_changes_are_flushed_and_the_unflushed_tail_is_lost(tmp_path):
    path = tmp_path / "status.mcap"
    proc = _start(path, "status")
    _wait_for(proc, "flushed 31")
    _wait_for(proc, "unflushed 35")
    _kill(proc)
    log = read_log(path)
    assert not log.complete and log.final_status is None
    assert [t.tick for t in log.ticks] == list(range(32))  # ticks 32..35 were still in the open chunk
    assert log.truncated_at_byte == path.stat().st_size
    assert log.tick(31).blackboard == [{"key": "i", "access": "write", "value": 31}]
    assert log.tree_text == "<root/>"
    out, err = _replay(path)
    assert f"truncated at byte {path.stat().st_size}" in err and "the last tick read is 31 (t=0.310s)" in err
    assert "31" in out


def test_an_idle_process_has_its_last_ticks_on_disk_within_a_second(tmp_path):
    path = tmp_path / "idle.mcap"
    proc = _start(path, "idle")
    _wait_for(proc, "wrote 19")
    time.sleep(2.5)  # the background flush (every ≤ 1 s of wall time) must have run
    _kill(proc)
    log = read_log(path)
    assert not log.complete and [t.tick for t in log.ticks] == list(range(20))


def test_kill_during_busy_writing_reads_every_flushed_tick(tmp_path):
    path = tmp_path / "busy.mcap"
    proc = _start(path, "busy")
    _wait_for(proc, "ready")
    time.sleep(3.0)
    killed_at = time.time()
    rest = _kill(proc)
    printed = {int(i): float(t) for i, t in (line.split() for line in rest.splitlines() if line.strip())}
    log = read_log(path)
    ticks = [t.tick for t in log.ticks]
    assert not log.complete and ticks == list(range(len(ticks)))  # contiguous up to the last flushed tick
    must_have = [i for i, t in printed.items() if t <= killed_at - 2.0]  # written more than 2 s before the kill
    assert must_have and ticks[-1] >= max(must_have)
    assert all(p.tick <= ticks[-1] + 1 for p in log.perceptions) and log.perceptions[0].color() is not None
    _, err = _replay(path)
    assert "truncated at byte" in err and f"the last tick read is {ticks[-1]}" in err
