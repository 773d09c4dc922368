"""Fast CDR codec for ``mocap4r2_msgs/msg/Markers`` (and the identical older ``mocap_msgs/msg/Markers``).

mcap_ros2 encodes and decodes CDR field by field in Python (about 1 ms for a 50-marker frame). Here a frame
is encoded from precomputed byte pieces, and a batch of frames is decoded at once with numpy: the messages
are walked in parallel, one marker slot at a time, so the Python loop runs over slots, not over markers.

Wire layout (little-endian CDR, alignment counted from the end of the 4-byte encapsulation header)::

    int32 stamp.sec, uint32 stamp.nanosec, string frame_id, uint32 frame_number, uint32 n,
    n × (int8 id_type, int32 marker_index, string marker_name, float64 x, y, z)

A string is a uint32 length (including the trailing NUL) followed by its bytes.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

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
        parts = [_CDR_LE, struct.pack("<iI", sec, nanosec), self._frame_id,
                 struct.pack("<II", frame_number, len(present))]
        if len(present):
            raw = xyz.tobytes()
            first, *rest = present.tolist()
            parts += [self._prefix[self._first_phase][first], raw[24 * first: 24 * first + 24]]
            prefix = self._prefix[0]
            for k in rest:
                parts += (prefix[k], raw[24 * k: 24 * k + 24])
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


def _u32(buf: np.ndarray, pos: np.ndarray) -> np.ndarray:
    return buf[pos[:, None] + np.arange(4)].view("<u4")[:, 0].astype(np.int64)


_HASH_MULTIPLIERS = np.random.default_rng(20240607).integers(1, 2**63, size=64, dtype=np.uint64) | np.uint64(1)


def _name_hash(buf: np.ndarray, start: np.ndarray, length: np.ndarray) -> np.ndarray:
    """64-bit multiply-add hash of each name (its bytes, zero-padded, and its length)."""
    width = max(8, int(-(-int(length.max(initial=0)) // 8) * 8))
    cols = np.arange(width)
    raw = buf[np.minimum(start[:, None] + cols, buf.size - 1)]
    raw[cols[None, :] >= length[:, None]] = 0
    words = raw.view("<u8")
    multipliers = _HASH_MULTIPLIERS[np.arange(words.shape[1]) % _HASH_MULTIPLIERS.size]
    with np.errstate(over="ignore"):
        return (words * multipliers).sum(axis=1, dtype=np.uint64) ^ length.astype(np.uint64) * _HASH_MULTIPLIERS[-1]


def decode_markers(buf: np.ndarray, start: np.ndarray, length: np.ndarray) -> MarkersBatch:
    """Decode the messages at ``buf[start[i] : start[i] + length[i]]`` (``buf`` a uint8 array)."""
    start = np.asarray(start, dtype=np.int64)
    length = np.asarray(length, dtype=np.int64)
    n_msg = start.size
    end = start + length
    ok = length >= 24
    ok[ok] &= buf[start[ok] + 1] == 1  # little-endian plain CDR only
    base = np.where(ok, start + 4, 0)
    stamp_ns = np.zeros(n_msg, np.int64)
    frame_number = np.zeros(n_msg, np.int64)
    count = np.zeros(n_msg, np.int64)
    rel = np.zeros(n_msg, np.int64)
    idx = np.flatnonzero(ok)
    if idx.size:
        b = base[idx]
        sec = buf[b[:, None] + np.arange(4)].view("<i4")[:, 0].astype(np.int64)
        stamp_ns[idx] = sec * 1_000_000_000 + _u32(buf, b + 4)
        fid = _u32(buf, b + 8)
        r = 12 + fid
        r += -r % 4
        good = b + r + 8 <= end[idx]
        bad = idx[~good]
        ok[bad] = False
        idx, r, b = idx[good], r[good], b[good]
        frame_number[idx] = _u32(buf, b + r)
        count[idx] = _u32(buf, b + r + 4)
        rel[idx] = r + 8

    messages, hashes, starts, lens, indices, xyzs = [], [], [], [], [], []
    for slot in range(int(count.max(initial=0))):
        idx = np.flatnonzero(ok & (count > slot))
        if not idx.size:
            break
        b, r, e = base[idx], rel[idx], end[idx]
        r = r + 1
        r += -r % 4
        fits = b + r + 8 <= e
        marker_index = np.zeros(idx.size, np.int32)
        name_len = np.zeros(idx.size, np.int64)
        marker_index[fits] = buf[(b + r)[fits][:, None] + np.arange(4)].view("<i4")[:, 0]
        name_len[fits] = _u32(buf, (b + r + 4)[fits])
        name_start = b + r + 8
        r = r + 8 + name_len
        r += -r % 8
        fits &= b + r + 24 <= e
        if not fits.all():
            ok[idx[~fits]] = False
            idx, b, r, name_start, name_len, marker_index = (
                a[fits] for a in (idx, b, r, name_start, name_len, marker_index))
        text_len = np.maximum(name_len - 1, 0)
        messages.append(idx)
        hashes.append(_name_hash(buf, name_start, text_len))
        starts.append(name_start)
        lens.append(text_len)
        indices.append(marker_index)
        xyzs.append(buf[(b + r)[:, None] + np.arange(24)].view("<f8"))
        rel[idx] = r + 24

    # A message may carry trailing alignment padding, never a whole extra field.
    ok &= (end - (base + rel)) < 8
    if not messages:
        empty = np.zeros(0, np.int64)
        return MarkersBatch(stamp_ns, frame_number, ok, empty, empty, [], empty.astype(np.int32), np.zeros((0, 3)))
    message = np.concatenate(messages)
    keep = ok[message]
    h = np.concatenate(hashes)[keep]
    unique_hash, first, name_id = np.unique(h, return_index=True, return_inverse=True)
    s = np.concatenate(starts)[keep][first]
    n = np.concatenate(lens)[keep][first]
    names = [bytes(buf[a: a + m]).decode("utf-8", errors="replace") for a, m in zip(s, n)]
    return MarkersBatch(
        stamp_ns=stamp_ns,
        frame_number=frame_number,
        ok=ok,
        message=message[keep],
        name_id=name_id.astype(np.int64),
        names=names,
        marker_index=np.concatenate(indices)[keep],
        xyz=np.concatenate(xyzs)[keep],
    )
