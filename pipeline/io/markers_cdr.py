"""Fast CDR codec for ``mocap4r2_msgs/msg/Markers`` (and the identical older ``mocap_msgs/msg/Markers``).

mcap_ros2 encodes and decodes CDR field by field in Python (about 1 ms for a 50-marker frame). Here a frame
is encoded from precomputed byte pieces, and a batch of frames is decoded in one compiled (numba) pass that
interns marker names as it goes.

Wire layout (little-endian CDR, alignment counted from the end of the 4-byte encapsulation header)::

    int32 stamp.sec, uint32 stamp.nanosec, string frame_id, uint32 frame_number, uint32 n,
    n × (int8 id_type, int32 marker_index, string marker_name, float64 x, y, z)

A string is a uint32 length (including the trailing NUL) followed by its bytes.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numba
import numpy as np

USE_NAME, USE_INDEX, USE_BOTH = 0, 1, 2
_CDR_LE = b"\x00\x01\x00\x00"


def _pad(offset: int, size: int) -> int:
    return -offset % size


class MarkersEncoder:
    """Encodes frames of a fixed marker list; a NaN marker is left out of its frame's message."""

    def __init__(self, names: list[str], frame_id: str = "world") -> None:
        fid = frame_id.encode() + b"\0"
        self._frame_id = struct.pack("<I", len(fid)) + fid + b"\0" * _pad(8 + 4 + len(fid), 4)
        first = 8 + len(self._frame_id) + 8  # offset of the first marker
        self._first_phase = first % 8
        # A marker ends on a float64, so every marker after the first starts 8-aligned; the first may start at 4 mod 8.
        self._prefix: dict[int, list[bytes]] = {}
        for phase in {0, self._first_phase}:
            pieces = []
            for index, name in enumerate(names):
                raw = name.encode() + b"\0"
                head = struct.pack("<bxxxiI", USE_BOTH, index, len(raw)) + raw
                pieces.append(head + b"\0" * _pad(phase + len(head), 8))
            self._prefix[phase] = pieces

    def encode(self, stamp_ns: int, frame_number: int, xyz: np.ndarray) -> bytes:
        """CDR bytes of one frame; ``xyz`` is (M, 3) in the order of ``names``."""
        xyz = np.ascontiguousarray(xyz, dtype="<f8")
        present = np.flatnonzero(~np.isnan(xyz).any(axis=1))
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        parts = [
            _CDR_LE,
            struct.pack("<iI", sec, nanosec),
            self._frame_id,
            struct.pack("<II", frame_number, len(present)),
        ]
        if len(present):
            raw = xyz.tobytes()
            first, *rest = present.tolist()
            parts += [self._prefix[self._first_phase][first], raw[24 * first : 24 * first + 24]]
            prefix = self._prefix[0]
            for k in rest:
                parts += (prefix[k], raw[24 * k : 24 * k + 24])
        return b"".join(parts)


@dataclass
class MarkersBatch:
    """Decoded frames: per message (``stamp_ns``, ``frame_number``, ``ok``) and per marker (flat arrays)."""

    stamp_ns: np.ndarray  # (n_msg,) int64, from header.stamp
    frame_number: np.ndarray  # (n_msg,) int64
    ok: np.ndarray  # (n_msg,) bool, False where the bytes do not follow the layout
    message: np.ndarray  # (N,) int64, which message each marker came from
    name_id: np.ndarray  # (N,) int64 into ``names``
    names: list[str]
    marker_index: np.ndarray  # (N,) int32
    xyz: np.ndarray  # (N, 3) float64


@numba.njit(cache=True, inline="always")
def _u32(buf: np.ndarray, p: int) -> int:
    return np.int64(buf[p]) | (np.int64(buf[p + 1]) << 8) | (np.int64(buf[p + 2]) << 16) | (np.int64(buf[p + 3]) << 24)


@numba.njit(cache=True, inline="always")
def _i32(buf: np.ndarray, p: int) -> int:
    v = _u32(buf, p)
    return v - (1 << 32) if v >= (1 << 31) else v


@numba.njit(cache=True)
def _fnv1a(buf: np.ndarray, start: int, n: int) -> np.uint64:
    h = np.uint64(0xCBF29CE484222325)
    for i in range(start, start + n):
        h = (h ^ np.uint64(buf[i])) * np.uint64(0x100000001B3)
    return h


@numba.njit(cache=True)
def _same_bytes(buf: np.ndarray, a: int, b: int, n: int) -> bool:
    for i in range(n):
        if buf[a + i] != buf[b + i]:
            return False
    return True


@numba.njit(cache=True)
def _intern(buf, ns, n, table, name_start, name_len, name_hash, n_names) -> int:
    """Index of the name ``buf[ns : ns + n]``; a new name gets index ``n_names`` (the caller counts it)."""
    h = _fnv1a(buf, ns, n)
    mask = table.size - 1
    slot = np.int64(h & np.uint64(mask))
    while True:
        j = table[slot]
        if j < 0:
            name_start[n_names] = ns
            name_len[n_names] = n
            name_hash[n_names] = h
            table[slot] = n_names
            return n_names
        if name_hash[j] == h and name_len[j] == n and _same_bytes(buf, name_start[j], ns, n):
            return j
        slot = (slot + 1) & mask


@numba.njit(cache=True)
def _grow(table, name_start, name_len, name_hash, n_names):
    size = table.size * 2
    table = np.full(size, -1, np.int64)
    for q in range(n_names):
        slot = np.int64(name_hash[q] & np.uint64(size - 1))
        while table[slot] >= 0:
            slot = (slot + 1) & (size - 1)
        table[slot] = q
    extra = size - name_start.size
    return (
        table,
        np.concatenate((name_start, np.empty(extra, np.int64))),
        np.concatenate((name_len, np.empty(extra, np.int64))),
        np.concatenate((name_hash, np.empty(extra, np.uint64))),
    )


@numba.njit(cache=True)
def _walk(buf, start, length):
    """One pass over all messages; names are interned in an open-addressing table keyed by FNV-1a hash."""
    n_msg = start.size
    stamp = np.zeros(n_msg, np.int64)
    frame = np.zeros(n_msg, np.int64)
    ok = np.zeros(n_msg, np.bool_)
    cap = max(16, int(length.sum()) // 36 + 1)  # a marker takes at least 36 bytes
    message = np.empty(cap, np.int64)
    name = np.empty(cap, np.int64)
    index = np.empty(cap, np.int32)
    xyz = np.empty((cap, 24), np.uint8)
    table = np.full(1024, -1, np.int64)
    name_start = np.empty(table.size, np.int64)
    name_len = np.empty(table.size, np.int64)
    name_hash = np.empty(table.size, np.uint64)
    n_names = 0
    prev_start = np.zeros(256, np.int64)  # name of each marker slot in the previous message
    prev_len = np.full(256, -1, np.int64)
    prev_id = np.zeros(256, np.int64)
    k = 0
    for i in range(n_msg):
        s = start[i]
        e = s + length[i]
        if length[i] < 24 or s < 0 or e > buf.size or buf[s + 1] != 1:  # in the buffer, little-endian plain CDR
            continue
        b = s + 4
        r = 12 + _u32(buf, b + 8)
        r += -r % 4
        if b + r + 8 > e:
            continue
        frame_number = _u32(buf, b + r)
        count = _u32(buf, b + r + 4)
        first = k
        good = True
        r += 8
        slot_of = 0
        for _ in range(count):
            r += 1
            r += -r % 4
            if b + r + 8 > e:
                good = False
                break
            marker_index = _i32(buf, b + r)
            n = _u32(buf, b + r + 4)
            ns = b + r + 8
            r += 8 + n
            r += -r % 8
            if b + r + 24 > e:
                good = False
                break
            n = max(n - 1, 0)
            # Frames mostly repeat the previous frame's names slot by slot: try that before hashing.
            if slot_of < prev_len.size and prev_len[slot_of] == n and _same_bytes(buf, prev_start[slot_of], ns, n):
                j = prev_id[slot_of]
            else:
                j = _intern(buf, ns, n, table, name_start, name_len, name_hash, n_names)
                if j == n_names:
                    n_names += 1
                    if 2 * n_names > table.size:  # keep the table at most half full
                        table, name_start, name_len, name_hash = _grow(table, name_start, name_len, name_hash, n_names)
            if slot_of < prev_len.size:
                prev_start[slot_of], prev_len[slot_of], prev_id[slot_of] = ns, n, j
            slot_of += 1
            message[k] = i
            name[k] = j
            index[k] = marker_index
            p = b + r
            for q in range(24):
                xyz[k, q] = buf[p + q]
            k += 1
            r += 24
        # A message may carry trailing alignment padding, never a whole extra field.
        if not good or e - (b + r) >= 8:
            k = first
            continue
        ok[i] = True
        stamp[i] = _i32(buf, b) * 1_000_000_000 + _u32(buf, b + 4)
        frame[i] = frame_number
    return stamp, frame, ok, message[:k], name[:k], index[:k], xyz[:k], name_start[:n_names], name_len[:n_names]


def decode_markers(buf: np.ndarray, start: np.ndarray, length: np.ndarray) -> MarkersBatch:
    """Decode the messages at ``buf[start[i] : start[i] + length[i]]`` (``buf`` a uint8 array)."""
    stamp, frame, ok, message, name, index, xyz, name_start, name_len = _walk(
        buf, np.asarray(start, np.int64), np.asarray(length, np.int64)
    )
    # Names met only in messages later found malformed are not kept.
    used = np.bincount(name, minlength=name_start.size) > 0
    remap = np.cumsum(used) - 1
    names = [
        bytes(buf[a : a + n]).decode("utf-8", errors="replace")
        for a, n in zip(name_start[used].tolist(), name_len[used].tolist())
    ]
    return MarkersBatch(
        stamp_ns=stamp,
        frame_number=frame,
        ok=ok,
        message=message,
        name_id=remap[name],
        names=names,
        marker_index=index,
        xyz=np.ascontiguousarray(xyz).view("<f8"),
    )
