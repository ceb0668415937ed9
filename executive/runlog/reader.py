"""read_log: a run log back into Python, whatever state the file is in.

The file is always read linearly, record by record, instead of through the summary at its end:
that one code path reads a finished log, a log whose writer was killed (no summary, no footer,
maybe half a record at the end) and a log with damaged bytes in the middle. Every chunk's CRC is
checked. A damaged stretch is skipped to the next record that parses (a chunk with a valid CRC,
a metadata record, the data end), with a warning naming its byte offsets; a file that ends early
reports `truncated_at_byte`. Only a file that does not start with the MCAP magic is refused
(`NotMcapError`).

Protobuf messages are decoded with the schemas stored in the file (mcap_protobuf's decoder),
JSON messages with json; the tick, decision and perception topics are then assembled into
records (`TickRecord`, `DecisionRecord`, `PerceptionRecord`).
"""

from __future__ import annotations

import io
import json
import logging
import mmap
import re
import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    DataEnd,
    Footer,
    Message,
    Metadata,
    Schema,
)
from mcap.stream_reader import breakup_chunk
from mcap.well_known import MessageEncoding
from mcap_protobuf.decoder import DecoderFactory

from executive.runlog import foxglove as fx
from executive.runlog import json_messages as jm
from executive.runlog import topics as T
from perception.types import Detection, GraspRect
from robot.types import Intrinsics, RGBDFrame

_log = logging.getLogger(__name__)
MAGIC = b"\x89MCAP0\r\n"
_OPCODES = {int(o) for o in Opcode}
_MAX_RECORD = 1 << 32  # mcap's own record size limit; a longer length field is damage, not a cut-off write
_RESYNC = re.compile(b"[\x06\x0c\x0f]")  # chunk, metadata, data end: the records a damaged stretch is skipped to


class LogReadError(Exception):
    """A run log that cannot be read at all."""


class NotMcapError(LogReadError):
    """The file is not an MCAP file (wrong magic, empty, or a directory)."""


@dataclass
class LoggedMessage:
    """One decoded message: protobuf object for protobuf channels, dict for JSON ones."""

    topic: str
    log_time_ns: int
    schema: str
    data: Any
    offset: int  # byte offset of the record (the chunk) that held it


@dataclass
class TickRecord:
    tick: int
    stamp_ns: int
    root_status: str
    tip: str
    nodes: list[dict[str, Any]]
    blackboard: list[dict[str, Any]] = field(default_factory=list)

    @property
    def time_s(self) -> float:
        return self.stamp_ns / 1e9


@dataclass
class DecisionRecord:
    tick: int
    stamp_ns: int
    kind: str
    chosen: Any
    candidates: list[Any]
    scores: list[Any]
    reasons: Any


@dataclass
class PerceptionRecord:
    """One logged perception, with its images (still encoded; decode with color() / depth_m())."""

    seq: int
    tick: int
    stamp_ns: int
    frame_stamp_s: float
    detections: list[Detection]
    grasps: list[GraspRect]
    object_ids: list[int]
    target_id: int | None
    chosen_grasp: int | None
    adjacency: np.ndarray | None
    intrinsics: Intrinsics | None
    T_base_camera: np.ndarray | None
    color_image: Any = None  # foxglove.CompressedImage
    depth_image: Any = None  # foxglove.RawImage
    annotations: Any = None  # foxglove.ImageAnnotations

    def color(self) -> np.ndarray | None:
        """(H, W, 3) uint8 RGB, or None when the image was not logged or not recovered."""
        return None if self.color_image is None else fx.decode_color(self.color_image)

    def depth_m(self) -> np.ndarray | None:
        """(h, w) float32 metres at the logged depth resolution (see RunLogger depth options)."""
        return None if self.depth_image is None else fx.decode_depth(self.depth_image)

    def frame(self) -> RGBDFrame | None:
        """The frame as the perception saw it (colour JPEG-decoded; depth at full resolution only
        when it was logged undownsampled), or None when parts are missing."""
        rgb, depth = self.color(), self.depth_m()
        if rgb is None or depth is None or self.intrinsics is None or self.T_base_camera is None:
            return None
        return RGBDFrame(rgb, depth, self.intrinsics, self.T_base_camera, self.frame_stamp_s)


@dataclass
class RunLog:
    """Everything read from one log. `complete` is False for a run that never finished its file;
    then `truncated_at_byte` says where the readable data ends. `warnings` names every damaged or
    missing byte range."""

    path: Path
    file_size: int
    complete: bool = False
    truncated_at_byte: int | None = None
    corrupt_ranges: list[tuple[int, int]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    messages: dict[str, list[LoggedMessage]] = field(default_factory=dict)
    ticks: list[TickRecord] = field(default_factory=list)
    decisions: list[DecisionRecord] = field(default_factory=list)
    perceptions: list[PerceptionRecord] = field(default_factory=list)
    final_status: str | None = None

    @property
    def last_tick(self) -> TickRecord | None:
        return self.ticks[-1] if self.ticks else None

    def topic(self, name: str) -> list[LoggedMessage]:
        return self.messages.get(name, [])

    def tick(self, n: int) -> TickRecord:
        for t in self.ticks:
            if t.tick == n:
                return t
        raise KeyError(n)

    def decisions_at(self, n: int) -> list[DecisionRecord]:
        return [d for d in self.decisions if d.tick == n]

    def perception_at(self, n: int) -> PerceptionRecord | None:
        """The latest perception taken at or before tick n."""
        found = None
        for p in self.perceptions:
            if p.tick <= n:
                found = p
        return found

    def blackboard_at(self, n: int) -> dict[str, Any]:
        """Each key's latest logged value (written or read) up to and including tick n."""
        values: dict[str, Any] = {}
        for t in self.ticks:
            if t.tick > n:
                break
            for e in t.blackboard:
                values[e["key"]] = e["value"]
        return values

    @property
    def tree_text(self) -> str | None:
        """The tree file's text, when the runtime stored it as metadata section "tree", key "text"."""
        return self.metadata.get("tree", {}).get("text")


# --- the linear scan ------------------------------------------------------------------------------


class _Damaged(Exception):
    """A record that does not parse; `past_end` when it claims more bytes than the file has."""

    def __init__(self, why: str, past_end: bool = False) -> None:
        super().__init__(why)
        self.past_end = past_end


def _parse(opcode: int, body: bytes) -> Any:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.CHUNK:
        chunk = Chunk.read(stream)
        if stream.count != len(body):
            raise _Damaged(f"chunk record has {len(body) - stream.count} stray bytes")
        return chunk
    if opcode == Opcode.SCHEMA:
        return Schema.read(stream)
    if opcode == Opcode.CHANNEL:
        return Channel.read(stream)
    if opcode == Opcode.METADATA:
        record = Metadata.read(stream)
        if stream.count != len(body):
            raise _Damaged("metadata record length does not match its content")
        return record
    if opcode == Opcode.DATA_END:
        return DataEnd.read(stream)
    if opcode == Opcode.FOOTER:
        return Footer.read(stream)
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(body))
    return None  # header, indexes, statistics, summary offsets, attachments: not needed to replay


def _record_at(buf: Any, pos: int, size: int) -> tuple[int, Any, int]:
    """(opcode, parsed record or None, end offset) of the record at pos, or _Damaged."""
    if size - pos < 9:
        raise _Damaged(f"{size - pos} bytes left, less than a record header", past_end=True)
    opcode = buf[pos]
    (length,) = struct.unpack_from("<Q", buf, pos + 1)
    if opcode not in _OPCODES:
        raise _Damaged(f"unknown record opcode 0x{opcode:02x}")
    end = pos + 9 + length
    if length > _MAX_RECORD:
        raise _Damaged(f"{Opcode(opcode).name} record claims an implausible {length} bytes")
    if end > size:
        raise _Damaged(f"{Opcode(opcode).name} record of {length} bytes runs past the end of the file", past_end=True)
    try:
        record = _parse(opcode, bytes(buf[pos + 9 : end]))
    except _Damaged:
        raise
    except Exception as e:  # any parse failure of damaged bytes (EOF, bad UTF-8, …)
        raise _Damaged(f"{Opcode(opcode).name} record does not parse ({type(e).__name__}: {e})") from None
    return opcode, record, end


def _chunk_records(chunk: Chunk) -> list[Any]:
    try:
        return breakup_chunk(chunk, validate_crc=True)
    except Exception as e:  # zstd errors, CRC mismatch, truncated inner records
        raise _Damaged(f"chunk content is damaged ({type(e).__name__}: {e})") from None


def _plausible(buf: Any, pos: int, size: int) -> bool:
    """A cheap pre-check before parsing a resync candidate (most candidates are random bytes)."""
    if size - pos < 9:
        return False
    opcode = buf[pos]
    (length,) = struct.unpack_from("<Q", buf, pos + 1)
    if pos + 9 + length > size:
        return False
    if opcode == Opcode.DATA_END:
        return length == 4
    if opcode == Opcode.CHUNK:
        if length < 40:
            return False
        (clen,) = struct.unpack_from("<I", buf, pos + 9 + 28)
        if clen > 4 or 9 + 32 + clen + 8 > 9 + length:
            return False
        (dlen,) = struct.unpack_from("<Q", buf, pos + 9 + 32 + clen)
        return 32 + clen + 8 + dlen == length and bytes(buf[pos + 41 : pos + 41 + clen]) in (b"", b"zstd", b"lz4")
    return length >= 8  # metadata: parsed exactly below


def _resync(buf: Any, start: int, size: int) -> tuple[int, Any, int, list[Any]] | None:
    """The first valid chunk / metadata / data-end record after start, or None."""
    for m in _RESYNC.finditer(buf, start):
        pos = m.start()
        if not _plausible(buf, pos, size):
            continue
        try:
            opcode, record, end = _record_at(buf, pos, size)
            inner = _chunk_records(record) if opcode == Opcode.CHUNK else []
        except _Damaged:
            continue
        return pos, record, end, inner
    return None


def _scan(buf: Any, size: int, log: RunLog) -> Iterator[tuple[int, Any]]:
    """Yield (offset, record) for every readable record, chunks broken into their records."""
    pos = len(MAGIC)
    while pos < size:
        try:
            opcode, record, end = _record_at(buf, pos, size)
            inner = _chunk_records(record) if opcode == Opcode.CHUNK else None
        except _Damaged as damage:
            found = _resync(buf, pos + 1, size)
            if found is None:
                log.truncated_at_byte = pos
                if damage.past_end:
                    log.warnings.append(f"log ends at byte {pos} of {size}: {damage} (the run did not finish "
                                        "its file; everything up to the last flushed chunk was read)")
                else:
                    log.warnings.append(f"corrupt data at byte {pos} of {size} ({damage}); "
                                        "nothing readable after it")
                return
            new_pos, record, end, inner_list = found
            log.corrupt_ranges.append((pos, new_pos))
            log.warnings.append(f"corrupt data at bytes {pos}-{new_pos} of {size} skipped ({damage})")
            pos, opcode = new_pos, buf[new_pos]
            inner = inner_list if opcode == Opcode.CHUNK else None
        if inner is not None:
            for r in inner:
                yield pos, r
        elif record is not None:
            yield pos, record
        if isinstance(record, Footer):
            if bytes(buf[end : end + len(MAGIC)]) != MAGIC:
                log.warnings.append(f"footer at byte {pos} is not followed by the closing MCAP magic")
            log.complete = True
            return
        pos = end
    log.truncated_at_byte = size
    log.warnings.append(f"log ends at byte {size} without a footer (the run did not finish its file; "
                        "everything up to the last flushed chunk was read)")


# --- decoding -------------------------------------------------------------------------------------


def _decode_json(data: bytes) -> Any:
    return json.loads(data)


def _read_records(path: Path, log: RunLog) -> None:
    with open(path, "rb") as f:
        head = f.read(len(MAGIC))
        if head != MAGIC:
            shown = "an empty file" if not head else f"it starts with {head!r}"
            raise NotMcapError(f"{path}: not an MCAP log ({shown}, expected the MCAP magic {MAGIC!r})")
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            _decode_stream(buf, log)


def _decode_stream(buf: Any, log: RunLog) -> None:
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Callable[[bytes], Any] | None] = {}
    factory = DecoderFactory()
    undecodable: dict[str, int] = {}
    for offset, record in _scan(buf, log.file_size, log):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Metadata):
            log.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                undecodable["(unknown channel)"] = undecodable.get("(unknown channel)", 0) + 1
                continue
            if channel.id not in decoders:
                schema = schemas.get(channel.schema_id)
                if channel.message_encoding == MessageEncoding.JSON:
                    decoders[channel.id] = _decode_json
                else:
                    try:
                        decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                    except Exception:  # a damaged schema: the topic's messages stay undecoded
                        decoders[channel.id] = None
            decoder = decoders[channel.id]
            schema_name = schemas[channel.schema_id].name if channel.schema_id in schemas else ""
            try:
                data = decoder(record.data) if decoder is not None else None
            except Exception:
                data = None
            if data is None:
                undecodable[channel.topic] = undecodable.get(channel.topic, 0) + 1
                continue
            log.messages.setdefault(channel.topic, []).append(
                LoggedMessage(channel.topic, record.log_time, schema_name, data, offset))
    for topic, count in undecodable.items():
        log.warnings.append(f"{count} message(s) on {topic} could not be decoded and were skipped")


# --- assembling records ---------------------------------------------------------------------------


def _assemble(log: RunLog) -> None:
    blackboard: dict[int, list[dict[str, Any]]] = {}
    for m in log.topic(T.BLACKBOARD):
        blackboard.setdefault(int(m.data["tick"]), []).extend(m.data.get("entries", []))
    for m in log.topic(T.TICK):
        d = m.data
        log.ticks.append(TickRecord(int(d["tick"]), m.log_time_ns, d["root_status"], d.get("tip", ""), d["nodes"],
                                    blackboard.get(int(d["tick"]), [])))
    for m in log.topic(T.DECISION):
        d = m.data
        log.decisions.append(DecisionRecord(int(d["tick"]), m.log_time_ns, d["kind"], d["chosen"], d["candidates"],
                                            d["scores"], d["reasons"]))
    for m in log.topic(T.RUN_STATUS):
        if m.data.get("event") == "end":
            log.final_status = m.data.get("status")

    # Images share their perception's log time; several perceptions at one time pair up in order.
    by_time: dict[str, dict[int, list[Any]]] = {}
    for topic in (T.COLOR_IMAGE, T.DEPTH_IMAGE, T.ANNOTATIONS):
        slots: dict[int, list[Any]] = {}
        for m in log.topic(topic):
            slots.setdefault(m.log_time_ns, []).append(m.data)
        by_time[topic] = slots
    adjacency = {int(m.data["seq"]): m.data for m in log.topic(T.ADJACENCY)}
    seen_at: dict[int, int] = {}
    for m in log.topic(T.DETECTIONS):
        d = m.data
        k = seen_at.get(m.log_time_ns, 0)
        seen_at[m.log_time_ns] = k + 1

        def pick(topic: str, stamp: int = m.log_time_ns, k: int = k) -> Any:
            items = by_time[topic].get(stamp, [])
            return items[k] if k < len(items) else None

        adj = adjacency.get(int(d["seq"]))
        T_cam = d.get("T_base_camera")
        log.perceptions.append(PerceptionRecord(
            seq=int(d["seq"]), tick=int(d["tick"]), stamp_ns=m.log_time_ns,
            frame_stamp_s=float(d.get("frame_stamp_s", m.log_time_ns / 1e9)),
            detections=jm.parse_detections(d), grasps=jm.parse_grasps(d), object_ids=list(d["object_ids"]),
            target_id=d["target_id"], chosen_grasp=d["chosen_grasp"],
            adjacency=None if adj is None else np.asarray(adj["matrix"], dtype=np.float64).reshape(
                len(adj["object_ids"]), len(adj["object_ids"])),
            intrinsics=jm.parse_intrinsics(d), T_base_camera=None if T_cam is None else np.asarray(T_cam),
            color_image=pick(T.COLOR_IMAGE), depth_image=pick(T.DEPTH_IMAGE), annotations=pick(T.ANNOTATIONS)))


def read_log(path: str | Path) -> RunLog:
    """Read a run log as far as it goes (see the module docstring). Raises NotMcapError for a file
    that is not MCAP and FileNotFoundError for a missing one."""
    path = Path(path)
    if path.is_dir():
        raise NotMcapError(f"{path}: is a directory, not an MCAP log")
    log = RunLog(path=path, file_size=path.stat().st_size)
    _read_records(path, log)
    try:
        _assemble(log)
    except (KeyError, TypeError, ValueError) as e:
        log.warnings.append(f"a tick/decision/perception message lacks an expected field ({type(e).__name__}: {e})")
    for w in log.warnings:
        _log.warning("%s: %s", path, w)
    return log
