"""Damaged and foreign files: read as far as they go with a warning naming the byte offset;
a file that is not MCAP is refused with a clear error (exit 2 through the CLI)."""

from __future__ import annotations

import argparse
import io
import shutil

import pytest
from mcap.reader import make_reader

from executive.commands import replay
from executive.errors import UsageError
from executive.runlog import NotMcapError, RunLogger, read_log


def _write_chunked(path, ticks=30):
    """One chunk per tick (a flush after each), so damage hits a known tick."""
    with RunLogger(path, {"tree": {"text": "<root/>"}}, background_flush=False) as log:
        for i in range(ticks):
            log.tick(i, (i + 1) * 1000, [{"uid": 1, "name": "root", "status": "RUNNING", "message": "x" * 50}],
                     [{"key": "k", "access": "write", "value": list(range(i % 7))}], "RUNNING")
            log.flush()
        log.close("SUCCESS")
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)


def _args(path, **kw):
    return argparse.Namespace(**{"log": str(path), "tick": None, "export": None, "json": False, "tree": None, **kw})


@pytest.fixture
def chunked(tmp_path):
    path = tmp_path / "run.mcap"
    chunks = _write_chunked(path)
    assert len(chunks) == 32  # the start chunk, one per tick, the end status
    return path, chunks


def _tick_of_chunk(k):
    return k - 1  # chunk 0 holds the schemas, channels and the start status


def test_overwritten_bytes_inside_a_chunk_skip_that_chunk_only(chunked, tmp_path):
    path, chunks = chunked
    damaged = tmp_path / "damaged.mcap"
    shutil.copy(path, damaged)
    c = chunks[10]
    data = bytearray(damaged.read_bytes())
    middle = c.chunk_start_offset + c.chunk_length // 2 + 20
    data[middle : middle + 16] = b"\xde\xad\xbe\xef" * 4
    damaged.write_bytes(bytes(data))
    log = read_log(damaged)
    ticks = [t.tick for t in log.ticks]
    assert ticks == [t for t in range(30) if t != _tick_of_chunk(10)]
    assert log.complete and log.final_status == "SUCCESS"
    assert log.corrupt_ranges == [(c.chunk_start_offset, chunks[11].chunk_start_offset)]
    assert any(f"corrupt data at bytes {c.chunk_start_offset}-" in w for w in log.warnings)


def test_overwritten_record_header_is_skipped_to_the_next_chunk(chunked, tmp_path):
    path, chunks = chunked
    damaged = tmp_path / "header.mcap"
    data = bytearray(path.read_bytes())
    c = chunks[5]
    data[c.chunk_start_offset : c.chunk_start_offset + 9] = b"\xff" * 9  # opcode and length gone
    damaged.write_bytes(bytes(data))
    log = read_log(damaged)
    assert _tick_of_chunk(5) not in [t.tick for t in log.ticks] and len(log.ticks) == 29
    assert log.corrupt_ranges[0][0] == c.chunk_start_offset
    assert log.corrupt_ranges[0][1] > c.chunk_start_offset and log.complete


def test_a_file_cut_inside_a_chunk_ends_at_that_chunk(chunked, tmp_path):
    path, chunks = chunked
    cut = tmp_path / "cut.mcap"
    c = chunks[20]
    cut.write_bytes(path.read_bytes()[: c.chunk_start_offset + c.chunk_length - 7])
    log = read_log(cut)
    assert not log.complete and log.truncated_at_byte == c.chunk_start_offset
    assert [t.tick for t in log.ticks] == list(range(_tick_of_chunk(20)))
    assert any(f"log ends at byte {c.chunk_start_offset}" in w for w in log.warnings)
    out, err = io.StringIO(), io.StringIO()
    assert replay.run(_args(cut), out=out, err=err) == 0
    assert f"truncated at byte {c.chunk_start_offset}" in err.getvalue()
    assert f"the last tick read is {_tick_of_chunk(20) - 1}" in err.getvalue()


def test_garbage_after_the_last_good_chunk_is_reported_as_corrupt(chunked, tmp_path):
    path, chunks = chunked
    bad = tmp_path / "tail.mcap"
    c = chunks[25]
    bad.write_bytes(path.read_bytes()[: c.chunk_start_offset] + bytes(range(7, 250)) * 40)
    log = read_log(bad)
    assert not log.complete and log.truncated_at_byte == c.chunk_start_offset
    assert len(log.ticks) == _tick_of_chunk(25)
    assert any(w.startswith(f"corrupt data at byte {c.chunk_start_offset}") for w in log.warnings)


def test_header_only_log_reads_as_empty_and_truncated(tmp_path):
    path = tmp_path / "short.mcap"
    RunLogger(path, {}, background_flush=False)  # never closed: only metadata and the start chunk
    log = read_log(path)
    assert not log.complete and log.ticks == [] and "environment" in log.metadata
    _, err = io.StringIO(), io.StringIO()
    assert replay.run(_args(path), out=io.StringIO(), err=err) == 0
    assert "no tick was recovered" in err.getvalue()


@pytest.mark.parametrize("content", [b"", b"hello, this is not a log\n", b"\x89PNG\r\n\x1a\n" + bytes(100)])
def test_a_file_that_is_not_mcap_is_refused(tmp_path, content):
    path = tmp_path / "not.mcap"
    path.write_bytes(content)
    with pytest.raises(NotMcapError, match="not an MCAP log"):
        read_log(path)
    with pytest.raises(UsageError, match=f"{path}: not an MCAP log"):
        replay.run(_args(path), out=io.StringIO(), err=io.StringIO())


def test_missing_file_and_directory_are_usage_errors(tmp_path):
    with pytest.raises(UsageError, match="no such log file"):
        replay.run(_args(tmp_path / "absent.mcap"))
    with pytest.raises(UsageError, match="is a directory"):
        replay.run(_args(tmp_path))


def test_the_cli_exits_2_for_a_file_that_is_not_mcap(tmp_path, capsys, monkeypatch):
    from executive import cli

    monkeypatch.setattr(cli, "COMMANDS", ["replay"])  # the other commands are written elsewhere
    path = tmp_path / "x.txt"
    path.write_text("plain text")
    assert cli.main(["replay", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("executive replay: error: ") and "not an MCAP log" in err and err.count("\n") == 1
