"""Read marker and pose samples from an MCAP log, per message family, tolerating damaged files.

The file is walked record by record from the start (as a streaming reader does: no summary, no seeking),
so a truncated log keeps every complete message before the cut, including those of a chunk cut short (its
compressed stream is decompressed as far as it goes). Chunk CRCs are checked; a chunk that fails is dropped
and reported with its byte offset. Channels whose schema is not a known family are listed and skipped.

Families: ``mocap4r2_msgs/msg/Markers`` and ``mocap_msgs/msg/Markers`` (fast compiled decoder,
:mod:`pipeline.io.markers_cdr`, checked against mcap_ros2 on each channel's first message), their
``RigidBodies``, ``geometry_msgs/msg/PoseStamped`` and ``TransformStamped``, ``tf2_msgs/msg/TFMessage``
(mcap_ros2), and ``foxglove.FrameTransform``, ``FrameTransforms``, ``PoseInFrame``, ``PosesInFrame`` (JSON).

A sample's time is its header stamp when every stamp on its channel is set (non-zero), else the log time.
"""

from __future__ import annotations

import hashlib
import json
import mmap
import os
import struct
import sys
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import lz4.frame
import numba
import numpy as np
import zstandard
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory
from tqdm import tqdm

from pipeline.errors import InputError
from pipeline.io.inputs import record_read
from pipeline.io.markers_cdr import decode_markers

MAGIC = b"\x89MCAP0\r\n"
OPCODES = {
    0x01: "Header",
    0x02: "Footer",
    0x03: "Schema",
    0x04: "Channel",
    0x05: "Message",
    0x06: "Chunk",
    0x07: "MessageIndex",
    0x08: "ChunkIndex",
    0x09: "Attachment",
    0x0A: "AttachmentIndex",
    0x0B: "Statistics",
    0x0C: "Metadata",
    0x0D: "MetadataIndex",
    0x0E: "SummaryOffset",
    0x0F: "DataEnd",
}
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _METADATA, _DATA_END, _FOOTER = 0x03, 0x04, 0x05, 0x06, 0x0C, 0x0F, 0x02
MARKERS_SCHEMAS = ("mocap4r2_msgs/Markers", "mocap_msgs/Markers")
POSE_KINDS = ("rigid_body", "frame", "topic")  # how a pose names its body: rigid_body_name, child frame, topic
_BATCH_BYTES = 64 << 20
#: the most a chunk may decompress to: a chunk states its size, and one stating more (or inflating past what it
#: states, as a decompression bomb does) is refused before that memory is taken; writers use chunks of ~1-8 MB
MAX_CHUNK_BYTES = 256 << 20
_INFLATE_STEP = 1 << 20
_PROGRESS_MIN_BYTES = 32 << 20

_u16 = struct.Struct("<H").unpack_from
_u32 = struct.Struct("<I").unpack_from
_u64 = struct.Struct("<Q").unpack_from
_message_head = struct.Struct("<HIQ").unpack_from  # channel id, sequence, log time


class JsonDecoderFactory(McapDecoderFactory):
    """Decodes ``json``-encoded messages (mcap ships no JSON decoder)."""

    def decoder_for(self, message_encoding: str, schema: Schema | None) -> Callable[[bytes], object] | None:
        return json.loads if message_encoding == "json" else None


def _family(schema_name: str) -> str:
    """``pkg/msg/Type`` and ``pkg/Type`` name the same ROS type."""
    return schema_name.replace("/msg/", "/")


class _Short(Exception):
    """A record ends before one of its fields does (the field is named for the error message)."""

    def __init__(self, field: str) -> None:
        super().__init__(field)
        self.field = field


def _need(end: int, pos: int, size: int, field: str) -> None:
    if pos + size > end:
        raise _Short(field)


def _uint(unpack, size: int, buf, pos: int, end: int, field: str) -> int:
    _need(end, pos, size, field)
    return unpack(buf, pos)[0]


def _string(buf, pos: int, end: int, field: str) -> tuple[str, int]:
    n = _uint(_u32, 4, buf, pos, end, field)
    _need(end, pos + 4, n, field)
    return bytes(buf[pos + 4 : pos + 4 + n]).decode("utf-8", errors="replace"), pos + 4 + n


def _string_map(buf, pos: int, end: int, field: str) -> dict[str, str]:
    n = _uint(_u32, 4, buf, pos, end, field)
    _need(end, pos + 4, n, field)
    pos, stop, out = pos + 4, pos + 4 + n, {}
    while pos < stop:
        key, pos = _string(buf, pos, stop, f"{field} key")
        out[key], pos = _string(buf, pos, stop, f"{field} value")
    return out


@dataclass
class MarkerSamples:
    """Marker observations: one row per marker per message, timed through the message they came in."""

    message_time: np.ndarray  # (n_msg,) int64, absolute (header stamp or log time) of each Markers message
    message: np.ndarray  # (N,) int64 into ``message_time``
    name: np.ndarray  # (N,) int64 into ``names``
    xyz: np.ndarray  # (N, 3) float64
    names: list[str]  # marker_name as on the wire, one entry per (topic, name)
    name_topic: list[str]  # the topic each entry of ``names`` was seen on


@dataclass
class PoseSamples:
    """Flat pose observations; ``kind`` says whether ``name`` is a rigid-body name, a frame or the topic."""

    time_ns: np.ndarray  # (N,) int64
    kind: np.ndarray  # (N,) int64 into POSE_KINDS
    topic: np.ndarray  # (N,) int64 into ``topics``
    name: np.ndarray  # (N,) int64 into ``names``
    position: np.ndarray  # (N, 3)
    quaternion: np.ndarray  # (N, 4) x, y, z, w
    topics: list[str]
    names: list[str]


@dataclass
class LogContent:
    path: Path
    markers: MarkerSamples
    poses: PoseSamples
    metadata: dict[str, dict[str, str]]
    report: dict


@dataclass
class _Channel:
    topic: str
    encoding: str
    schema_id: int
    family: str | None = None
    decoder: Callable | None = None
    fast: bool = False
    checked: bool = False
    messages: int = 0
    log_time: list = field(default_factory=list)  # per decoded message: ints, or arrays (fast markers)
    stamp: list = field(default_factory=list)  # per message (markers) or per pose (poses), as log_time
    # fast markers waiting for the batch flush: offsets into the pending buffer
    pending: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    # marker observations: message index within the channel, name index, position
    obs_message: list[np.ndarray] = field(default_factory=list)
    obs_name: list[np.ndarray] = field(default_factory=list)
    obs_xyz: list[np.ndarray] = field(default_factory=list)
    names: dict[str, int] = field(default_factory=dict)
    decoded: int = 0  # messages decoded so far (the next message index)
    pose_rows: list[tuple] = field(default_factory=list)  # (message, stamp, kind, name, x, y, z, qx, qy, qz, qw)


@numba.njit(cache=True)
def _scan_records(buf, start, end):
    """Opcodes and body spans of the complete records in ``buf[start:end]``, and where the walk stopped."""
    cap = max(16, (end - start) // 9)
    ops = np.empty(cap, np.uint8)
    body = np.empty(cap, np.int64)
    stop = np.empty(cap, np.int64)
    n = 0
    p = start
    while p + 9 <= end:
        length = np.int64(0)
        for i in range(8):
            length |= np.int64(buf[p + 1 + i]) << (8 * i)
        if length < 0 or p + 9 + length > end:
            break
        ops[n] = buf[p]
        body[n] = p + 9
        stop[n] = p + 9 + length
        n += 1
        p += 9 + length
    return ops[:n], body[:n], stop[:n], p


def _stamp_ns(stamp) -> int:
    if isinstance(stamp, dict):
        return int(stamp.get("sec", 0)) * 1_000_000_000 + int(stamp.get("nsec", 0))
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _pose_values(p, q) -> tuple[float, ...]:
    if isinstance(p, dict):
        return (*(float(p.get(k, np.nan)) for k in "xyz"), *(float(q.get(k, np.nan)) for k in "xyzw"))
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def _poses_of(family: str, topic: str, msg) -> Iterator[tuple[int, str, str, tuple]]:
    """(stamp, kind, name, (x, y, z, qx, qy, qz, qw)) of each pose in a decoded message."""
    if family.endswith("/RigidBodies"):
        stamp = _stamp_ns(msg.header.stamp)
        for rb in msg.rigidbodies:
            yield stamp, "rigid_body", rb.rigid_body_name, _pose_values(rb.pose.position, rb.pose.orientation)
    elif family == "geometry_msgs/PoseStamped":
        yield _stamp_ns(msg.header.stamp), "topic", topic, _pose_values(msg.pose.position, msg.pose.orientation)
    elif family == "geometry_msgs/TransformStamped":
        t = msg.transform
        yield _stamp_ns(msg.header.stamp), "frame", msg.child_frame_id, _pose_values(t.translation, t.rotation)
    elif family == "tf2_msgs/TFMessage":
        for tr in msg.transforms:
            t = tr.transform
            yield _stamp_ns(tr.header.stamp), "frame", tr.child_frame_id, _pose_values(t.translation, t.rotation)
    elif family == "foxglove.FrameTransform":
        yield (
            _stamp_ns(msg.get("timestamp", {})),
            "frame",
            msg["child_frame_id"],
            _pose_values(msg["translation"], msg["rotation"]),
        )
    elif family == "foxglove.FrameTransforms":
        for tr in msg.get("transforms", []):
            yield from _poses_of("foxglove.FrameTransform", topic, tr)
    elif family == "foxglove.PoseInFrame":
        pose = msg["pose"]
        yield _stamp_ns(msg.get("timestamp", {})), "topic", topic, _pose_values(pose["position"], pose["orientation"])
    elif family == "foxglove.PosesInFrame":
        poses = msg.get("poses", [])
        if poses:  # a body per topic: its pose is the first (multi-pose messages are paths, not bodies)
            yield (
                _stamp_ns(msg.get("timestamp", {})),
                "topic",
                topic,
                _pose_values(poses[0]["position"], poses[0]["orientation"]),
            )


POSE_FAMILIES = (
    "mocap4r2_msgs/RigidBodies",
    "mocap_msgs/RigidBodies",
    "geometry_msgs/PoseStamped",
    "geometry_msgs/TransformStamped",
    "tf2_msgs/TFMessage",
    "foxglove.FrameTransform",
    "foxglove.FrameTransforms",
    "foxglove.PoseInFrame",
    "foxglove.PosesInFrame",
)


def _generic_markers(msg) -> tuple[int, list[str], np.ndarray]:
    """Stamp, names and positions of a Markers message decoded by mcap_ros2 (any layout variant)."""
    names, xyz = [], []
    for m in msg.markers:
        name = getattr(m, "marker_name", "") or str(getattr(m, "marker_index", getattr(m, "index", "")))
        names.append(name)
        xyz.append((m.translation.x, m.translation.y, m.translation.z))
    return _stamp_ns(msg.header.stamp), names, np.array(xyz, dtype=float).reshape(-1, 3)


class _LogReader:
    def __init__(self, path: Path, progress: bool) -> None:
        self.path = path
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, _Channel] = {}
        self.metadata: dict[str, dict[str, str]] = {}
        self.pending: list[bytes] = []
        self.pending_bytes = 0
        self.ros2 = Ros2DecoderFactory()
        self.json = JsonDecoderFactory()
        self.crc_errors: list[dict] = []
        self.undecodable: dict[str, int] = {}
        self.orphans = 0
        self.infinite: dict[str, int] = {}  # per topic, samples holding ±inf, read as not seen
        self.truncated: dict | None = None
        self.record_bytes = 0  # over the chunk records walked so far
        self.record_count = 0
        self.warnings: list[str] = []
        self.progress = progress

    # -- records --------------------------------------------------------------------------------------------

    def _schema(self, buf, s: int, e: int) -> None:
        sid = _uint(_u16, 2, buf, s, e, "id")
        name, p = _string(buf, s + 2, e, "name")
        encoding, p = _string(buf, p, e, "encoding")
        n = _uint(_u32, 4, buf, p, e, "data length")
        _need(e, p + 4, n, "data")
        self.schemas[sid] = Schema(id=sid, name=name, encoding=encoding, data=bytes(buf[p + 4 : p + 4 + n]))

    def _channel(self, buf, s: int, e: int) -> None:
        _need(e, s, 4, "id")
        cid, sid = struct.unpack_from("<HH", buf, s)
        topic, p = _string(buf, s + 4, e, "topic")
        encoding, _ = _string(buf, p, e, "message_encoding")
        if cid in self.channels:
            return
        ch = _Channel(topic, encoding, sid)
        schema = self.schemas.get(sid)
        family = _family(schema.name) if schema else None
        try:
            if family in MARKERS_SCHEMAS or family in POSE_FAMILIES:
                factory = self.json if encoding == "json" else self.ros2
                ch.decoder = factory.decoder_for(encoding, schema)
        except Exception as exc:  # noqa: BLE001 - a broken schema makes its channel unreadable, not the log
            self.warnings.append(f"{self.path}: topic {topic}: schema {schema.name!r} cannot be parsed ({exc})")
        if ch.decoder is not None:
            ch.family = family
            ch.fast = family in MARKERS_SCHEMAS
        self.channels[cid] = ch

    def _message(self, buf, s: int, e: int) -> None:
        """A Message record at ``buf[s:e]`` outside any chunk."""
        _need(e, s, 22, "header (channel_id, sequence, log_time, publish_time)")
        cid, _, log_time = _message_head(buf, s)
        ch = self.channels.get(cid)
        if ch is None:
            self.orphans += 1
            return
        ch.messages += 1
        if ch.family is None:
            return
        if ch.fast:
            base = self._add_pending(bytes(buf[s + 22 : e]))
            ch.pending.append((np.array([base]), np.array([e - s - 22]), np.array([log_time], np.int64)))
        else:
            self._decode_generic(ch, bytes(buf[s + 22 : e]), log_time)

    def _messages(self, raw: bytes, array: np.ndarray, body: np.ndarray, stop: np.ndarray, base: int) -> None:
        """The Message records of a chunk, whose bytes ``raw`` sit at ``base`` in the pending batch."""
        cid = array[body].astype(np.int64) | (array[body + 1].astype(np.int64) << 8)
        log_time = array[body[:, None] + np.arange(6, 14)].view("<u8")[:, 0].astype(np.int64)
        for c in np.unique(cid).tolist():
            sel = cid == c
            ch = self.channels.get(c)
            if ch is None:
                self.orphans += int(sel.sum())
                continue
            ch.messages += int(sel.sum())
            if ch.family is None:
                continue
            s, e, t = body[sel] + 22, stop[sel], log_time[sel]
            if ch.fast:
                ch.pending.append((base + s, e - s, t))
            else:
                for a, b, lt in zip(s.tolist(), e.tolist(), t.tolist()):
                    self._decode_generic(ch, raw[a:b], lt)

    def _decode_generic(self, ch: _Channel, data: bytes, log_time: int) -> None:
        try:
            msg = ch.decoder(data)
            if ch.family in MARKERS_SCHEMAS:
                stamp, names, xyz = _generic_markers(msg)
                self._add_markers(ch, stamp, log_time, names, xyz)
            else:
                rows = list(_poses_of(ch.family, ch.topic, msg))
                index = len(ch.log_time)
                ch.log_time.append(log_time)
                ch.stamp += [r[0] for r in rows]
                ch.pose_rows += [(index, stamp, kind, name, *values) for stamp, kind, name, values in rows]
        except Exception:  # noqa: BLE001 - one bad message is counted, the rest of the log is read
            self.undecodable[ch.topic] = self.undecodable.get(ch.topic, 0) + 1

    def _add_markers(self, ch: _Channel, stamp: int, log_time: int, names: list[str], xyz: np.ndarray) -> None:
        ch.log_time.append(np.array([log_time], np.int64))
        ch.stamp.append(np.array([stamp], np.int64))
        ch.obs_message.append(np.full(len(names), ch.decoded, np.int64))
        ch.obs_name.append(np.array([ch.names.setdefault(n, len(ch.names)) for n in names], np.int64))
        ch.obs_xyz.append(xyz)
        ch.decoded += 1

    def _add_pending(self, data: bytes) -> int:
        base = self.pending_bytes
        self.pending.append(data)
        self.pending_bytes += len(data)
        return base

    def _records(self, raw: bytes, *, base: int | None, pos: int) -> tuple[int, int]:
        """Walk the records of the bytes of the chunk at ``pos``; return (end of the last complete record,
        messages seen).

        With ``base`` None the messages are only counted (a chunk that failed its CRC)."""
        array = np.frombuffer(raw, np.uint8)
        ops, body, stop, end = _scan_records(array, 0, array.size)
        is_message = ops == _MESSAGE
        if base is None:
            return int(end), int(is_message.sum())
        for i in np.flatnonzero(~is_message).tolist():
            try:
                if ops[i] == _SCHEMA:
                    self._schema(raw, int(body[i]), int(stop[i]))
                elif ops[i] == _CHANNEL:
                    self._channel(raw, int(body[i]), int(stop[i]))
            except _Short as short:
                raise InputError(
                    f"{self.path}: chunk at byte {pos}: {OPCODES[int(ops[i])]} record at byte "
                    f"{int(body[i]) - 9} of its records is shorter than its {short.field}"
                ) from None
        short = np.flatnonzero(stop[is_message] - body[is_message] < 22)
        if short.size:
            b = int(body[is_message][short[0]])
            cid = f" (channel {int(array[b]) | int(array[b + 1]) << 8})" if stop[is_message][short[0]] - b >= 2 else ""
            raise InputError(
                f"{self.path}: chunk at byte {pos}: Message record at byte {b - 9} of its records"
                f"{cid} is shorter than its 22-byte header ({short.size} such)"
            )
        self.record_bytes += int(stop[-1] - body[0] + 9) if ops.size else 0
        self.record_count += int(ops.size)
        if base is not None and is_message.any():
            self._messages(raw, array, body[is_message], stop[is_message], base)
        return int(end), int(is_message.sum())

    def _inflate(self, compression: str, records: bytes, limit: int, cut: bool) -> bytes:
        """A chunk's records decompressed, at most ``limit + 1`` bytes of them (so a bomb shows as too long)."""
        if compression == "zstd":
            pieces, n = [], 0
            try:
                for piece in zstandard.ZstdDecompressor().read_to_iter(
                    records, read_size=_INFLATE_STEP, write_size=_INFLATE_STEP
                ):
                    pieces.append(piece)
                    n += len(piece)
                    if n > limit:
                        break
            except zstandard.ZstdError:
                if not cut:
                    raise
            return b"".join(pieces)[: limit + 1]
        decompressor = lz4.frame.LZ4FrameDecompressor()
        raw = decompressor.decompress(records, max_length=limit + 1)
        if not cut and not decompressor.eof and len(raw) <= limit:
            raise RuntimeError("LZ4 frame ends early")
        return raw

    def _chunk(self, data, pos: int, s: int, e: int, available: int) -> None:
        """A Chunk record at ``pos``; only ``available`` bytes of it exist if the file was cut inside it."""
        cut = available < e
        try:
            _need(e, s, 28, "header (message times, uncompressed size and CRC)")
            _, end_time, uncompressed_size, crc = struct.unpack_from("<QQQI", data, s)
            compression, p = _string(data, s + 28, min(e, available), "compression")
            records_length = _uint(_u64, 8, data, p, min(e, available), "records length")
            if not cut:
                _need(e, p + 8, records_length, "records")
        except _Short as short:
            if cut:  # the cut fell inside the chunk's header: nothing of it is readable
                return
            raise InputError(f"{self.path}: Chunk record at byte {pos} is shorter than its {short.field}") from None
        if compression and uncompressed_size > MAX_CHUNK_BYTES:
            raise InputError(
                f"{self.path}: chunk at byte {pos} states {uncompressed_size} bytes uncompressed, more "
                f"than this reader's limit of {MAX_CHUNK_BYTES} (a damaged or hostile file)"
            )
        records = data[p + 8 : min(p + 8 + records_length, available)]
        try:
            if compression == "":
                raw = bytes(records)
            elif compression in ("zstd", "lz4"):
                raw = self._inflate(compression, bytes(records), uncompressed_size, cut)
            else:
                self.warnings.append(f"{self.path}: chunk at byte {pos}: unknown compression {compression!r}, skipped")
                return
        except (zstandard.ZstdError, RuntimeError) as exc:
            if not cut:
                self.crc_errors.append(
                    {"offset": pos, "record": "Chunk", "error": f"cannot decompress: {exc}", "messages_dropped": None}
                )
                return
            raw = b""
        if compression and len(raw) > uncompressed_size:
            raise InputError(
                f"{self.path}: chunk at byte {pos} decompresses to more than the {uncompressed_size} "
                "bytes it states (a damaged file or a decompression bomb)"
            )
        if not cut and crc != 0 and (computed := zlib.crc32(raw)) != crc:
            _, dropped = self._records(raw, base=None, pos=pos)
            self.crc_errors.append(
                {
                    "offset": pos,
                    "record": "Chunk",
                    "stored_crc": crc,
                    "computed_crc": computed,
                    "messages_dropped": dropped,
                }
            )
            return
        parsed, seen = self._records(raw, base=self._add_pending(raw), pos=pos)
        if cut:
            # Records in the lost part are assumed as large as those read so far.
            mean = self.record_bytes / self.record_count if self.record_count else None
            self.truncated.update(
                {
                    "cut_record": "Chunk",
                    "chunk_messages_recovered": seen,
                    "chunk_uncompressed_bytes_missing": uncompressed_size - parsed,
                    "chunk_messages_lost_estimate": round((uncompressed_size - parsed) / mean) if mean else None,
                    "chunk_message_end_time": end_time,
                }
            )

    def _metadata(self, buf, s: int, e: int) -> None:
        name, p = _string(buf, s, e, "name")
        self.metadata[name] = _string_map(buf, p, e, "metadata")

    # -- the file -------------------------------------------------------------------------------------------

    def read(self) -> None:
        with open(self.path, "rb") as f:
            if os.fstat(f.fileno()).st_size < len(MAGIC) or f.read(len(MAGIC)) != MAGIC:
                raise InputError(f"{self.path}: not an MCAP file (no MCAP magic at byte 0)")
            # Mapped, not read: a chunk is copied out only while it is decompressed.
            mapped = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
            record_read(self.path, hashlib.sha256(mapped).hexdigest())  # provenance: the bytes walked below
            try:
                self._walk(memoryview(mapped))
            finally:
                try:
                    mapped.close()
                except BufferError:  # a view still held by an exception's traceback: the collector closes it
                    pass

    def _walk(self, data: memoryview) -> None:
        n = len(data)
        pos, complete = 8, False
        with tqdm(
            total=n,
            unit="B",
            unit_scale=True,
            desc=self.path.name,
            file=sys.stderr,
            leave=False,
            disable=not self.progress or n < _PROGRESS_MIN_BYTES,
        ) as bar:
            while True:
                if pos + 9 > n:
                    self.truncated = {"offset": pos, "cut_record": "record header", "bytes_in_cut_record": n - pos}
                    break
                op = data[pos]
                (length,) = _u64(data, pos + 1)
                s, e = pos + 9, pos + 9 + length
                if e > n:
                    self.truncated = {
                        "offset": pos,
                        "cut_record": OPCODES.get(op, f"opcode {op:#x}"),
                        "record_bytes": 9 + length,
                        "bytes_in_cut_record": n - pos,
                        "bytes_missing": e - n,
                    }
                    if op == _MESSAGE:
                        self.truncated["messages_lost_in_cut_record"] = 1
                    elif op == _CHUNK and n - s >= 40:
                        self._chunk(data, pos, s, e, n)
                    break
                try:
                    if op == _MESSAGE:
                        self._message(data, s, e)
                    elif op == _CHUNK:
                        self._chunk(data, pos, s, e, e)
                    elif op == _SCHEMA:
                        self._schema(data, s, e)
                    elif op == _CHANNEL:
                        self._channel(data, s, e)
                    elif op == _METADATA:
                        self._metadata(data, s, e)
                except _Short as short:
                    raise InputError(
                        f"{self.path}: {OPCODES[op]} record at byte {pos} is shorter than its {short.field}"
                    ) from None
                if op in (_DATA_END, _FOOTER):
                    complete = True
                    break
                bar.update(e - pos)
                pos = e
                if self.pending_bytes > _BATCH_BYTES:
                    self._flush()
        self._flush()
        if self.truncated is not None:
            self.truncated["file_bytes"] = n
            self.warnings.append(self._truncation_warning())
        elif not complete:
            self.warnings.append(f"{self.path}: ends without a DataEnd record")
        for err in self.crc_errors:
            self.warnings.append(
                f"{self.path}: chunk at byte offset {err['offset']}: "
                + (
                    f"CRC mismatch (stored {err['stored_crc']:#010x}, computed "
                    f"{err['computed_crc']:#010x}); its {err['messages_dropped']} messages dropped"
                    if "stored_crc" in err
                    else err["error"]
                )
            )

    def _truncation_warning(self) -> str:
        t = self.truncated
        text = (
            f"{self.path}: truncated at byte {t['file_bytes']} inside a {t['cut_record']} record starting at "
            f"byte {t['offset']}"
        )
        if t.get("bytes_missing"):
            text += f" ({t['bytes_missing']} bytes of it missing)"
        if "chunk_messages_recovered" in t:
            text += (
                f"; {t['chunk_messages_recovered']} complete messages recovered from it, about "
                f"{t['chunk_messages_lost_estimate']} lost with it"
            )
        if t.get("messages_lost_in_cut_record"):
            text += "; the message in it is lost"
        return text + "; anything recorded after the cut is gone"

    def _flush(self) -> None:
        """Decode the fast Markers messages of the pending batch."""
        if not self.pending:
            return
        buf = np.frombuffer(b"".join(self.pending), dtype=np.uint8)
        for ch in self.channels.values():
            if not ch.pending:
                continue
            offsets, lengths, log_times = (np.concatenate(a) for a in zip(*ch.pending))
            ch.pending = []
            if not ch.checked:
                ch.checked = True
                ch.fast = self._fast_agrees(ch, buf, int(offsets[0]), int(lengths[0]))
            if not ch.fast:
                for o, n, t in zip(offsets.tolist(), lengths.tolist(), log_times.tolist()):
                    self._decode_generic(ch, bytes(buf[o : o + n]), t)
                continue
            batch = decode_markers(buf, offsets, lengths)
            good = np.flatnonzero(batch.ok)
            number = np.full(offsets.size, -1, np.int64)  # message index within the channel
            number[good] = ch.decoded + np.arange(good.size)
            ch.decoded += good.size
            ch.log_time.append(log_times[good])
            ch.stamp.append(batch.stamp_ns[good])
            name_map = np.array([ch.names.setdefault(n, len(ch.names)) for n in batch.names], np.int64)
            ch.obs_message.append(number[batch.message])
            ch.obs_name.append(name_map[batch.name_id] if name_map.size else batch.name_id)
            ch.obs_xyz.append(batch.xyz)
            for i in np.flatnonzero(~batch.ok).tolist():
                self._decode_generic(ch, bytes(buf[offsets[i] : offsets[i] + lengths[i]]), int(log_times[i]))
        self.pending, self.pending_bytes = [], 0

    def _fast_agrees(self, ch: _Channel, buf: np.ndarray, offset: int, length: int) -> bool:
        """Does the fast decoder read this channel's first message as mcap_ros2 does?"""
        try:
            stamp, names, xyz = _generic_markers(ch.decoder(bytes(buf[offset : offset + length])))
        except Exception:  # noqa: BLE001 - undecodable either way: leave it to the per-message path
            return False
        batch = decode_markers(buf, np.array([offset]), np.array([length]))
        agrees = (
            bool(batch.ok[0])
            and int(batch.stamp_ns[0]) == stamp
            and [batch.names[i] for i in batch.name_id] == names
            and np.array_equal(batch.xyz, xyz, equal_nan=True)
        )
        if not agrees:
            self.warnings.append(
                f"{self.path}: topic {ch.topic}: Markers layout differs from mocap4r2's; "
                "read with the generic (slow) decoder"
            )
        return agrees

    # -- results --------------------------------------------------------------------------------------------

    def _times(self, ch: _Channel) -> tuple[np.ndarray, str]:
        stamp = (
            np.concatenate([np.atleast_1d(np.asarray(x, np.int64)) for x in ch.stamp])
            if ch.stamp
            else np.zeros(0, np.int64)
        )
        log_time = np.concatenate([np.atleast_1d(np.asarray(x, np.int64)) for x in ch.log_time])
        if stamp.size and (stamp > 0).all():
            return stamp, "header"
        return log_time, "log_time"

    def _finite(self, ch: _Channel, values: np.ndarray, what: str) -> np.ndarray:
        """``values`` with ±inf rows made NaN (unseen, as occluded markers are sent), counted per topic."""
        bad = np.isinf(values).any(axis=1)
        if bad.any():
            values = values.copy()
            values[bad] = np.nan
            self.infinite[ch.topic] = int(bad.sum())
            self.warnings.append(
                f"{self.path}: topic {ch.topic}: {int(bad.sum())} {what} hold ±inf (the first at "
                f"row {int(np.argmax(bad))} of the topic); read as not seen"
            )
        return values

    def result(self) -> LogContent:
        pose_topics: list[str] = []
        marker_names: list[str] = []
        name_topic: list[str] = []
        pose_names: list[str] = []
        m_parts: dict[str, list] = {k: [] for k in ("time", "message", "name", "xyz")}
        p_parts: dict[str, list] = {k: [] for k in ("time", "kind", "topic", "name", "values")}
        time_source, out_of_order, messages = {}, {}, {}
        n_marker_messages = 0
        for ch in self.channels.values():
            messages[ch.topic] = messages.get(ch.topic, 0) + ch.messages
            if ch.family is None or not ch.log_time:
                continue
            times, source = self._times(ch)
            time_source[ch.topic] = source
            if ch.family in MARKERS_SCHEMAS:
                msg_time = times
                out_of_order[ch.topic] = int((msg_time[1:] < np.maximum.accumulate(msg_time)[:-1]).sum())
                if not ch.obs_message:
                    continue
                m_parts["time"].append(msg_time)
                m_parts["message"].append(n_marker_messages + np.concatenate(ch.obs_message))
                m_parts["name"].append(len(marker_names) + np.concatenate(ch.obs_name))
                m_parts["xyz"].append(self._finite(ch, np.concatenate(ch.obs_xyz), "marker positions"))
                n_marker_messages += msg_time.size
                marker_names += list(ch.names)
                name_topic += [ch.topic] * len(ch.names)
            elif ch.pose_rows:
                rows = ch.pose_rows
                if source == "header":
                    t = np.array([r[1] for r in rows], np.int64)
                else:
                    t = times[np.array([r[0] for r in rows], np.int64)]
                out_of_order[ch.topic] = int((t[1:] < np.maximum.accumulate(t)[:-1]).sum())
                index: dict[str, int] = {}
                p_parts["time"].append(t)
                p_parts["kind"].append(np.array([POSE_KINDS.index(r[2]) for r in rows], np.int64))
                p_parts["topic"].append(np.full(len(rows), len(pose_topics), np.int64))
                p_parts["name"].append(
                    np.array([index.setdefault(r[3], len(pose_names) + len(index)) for r in rows], np.int64)
                )
                p_parts["values"].append(self._finite(ch, np.array([r[4:] for r in rows], dtype=float), "poses"))
                pose_names += list(index)
                pose_topics.append(ch.topic)

        def cat(parts: list[np.ndarray], dtype, shape=(0,)) -> np.ndarray:
            return np.concatenate(parts) if parts else np.zeros(shape, dtype)

        markers = MarkerSamples(
            cat(m_parts["time"], np.int64),
            cat(m_parts["message"], np.int64),
            cat(m_parts["name"], np.int64),
            cat(m_parts["xyz"], float, (0, 3)),
            marker_names,
            name_topic,
        )
        values = cat(p_parts["values"], float, (0, 7))
        poses = PoseSamples(
            cat(p_parts["time"], np.int64),
            cat(p_parts["kind"], np.int64),
            cat(p_parts["topic"], np.int64),
            cat(p_parts["name"], np.int64),
            values[:, :3],
            values[:, 3:],
            pose_topics,
            pose_names,
        )
        unknown: dict[tuple, int] = {}
        for ch in self.channels.values():
            if ch.family is None:
                schema = self.schemas.get(ch.schema_id)
                key = (ch.topic, schema.name if schema else f"<schema id {ch.schema_id} missing>", ch.encoding)
                unknown[key] = unknown.get(key, 0) + ch.messages
        report = {
            "path": str(self.path),
            "bytes": self.path.stat().st_size,
            "messages": messages,
            "truncated": self.truncated,
            "crc_errors": self.crc_errors,
            "unknown_schemas": [
                {"topic": t, "schema": s, "encoding": e, "messages": n} for (t, s, e), n in unknown.items()
            ],
            "undecodable_messages": self.undecodable,
            "infinite_samples": self.infinite,
            "messages_without_channel": self.orphans,
            "time_source": time_source,
            "out_of_order_messages": out_of_order,
            "warnings": self.warnings,
        }
        for item in report["unknown_schemas"]:
            self.warnings.append(
                f"{self.path}: topic {item['topic']}: unknown message type {item['schema']!r} "
                f"({item['encoding']}), {item['messages']} messages skipped"
            )
        for topic, count in self.undecodable.items():
            self.warnings.append(f"{self.path}: topic {topic}: {count} messages could not be decoded, skipped")
        if self.orphans:
            self.warnings.append(f"{self.path}: {self.orphans} messages on channels never defined, skipped")
        return LogContent(self.path, markers, poses, self.metadata, report)


def read_log(path: str | os.PathLike, *, progress: bool = False) -> LogContent:
    """Every marker and pose sample of the known families in ``path``, with a report of what was lost."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such log file")
    reader = _LogReader(path, progress)
    reader.read()
    return reader.result()
