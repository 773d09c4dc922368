"""Hostile MCAP: short records, lying chunk sizes and decompression bombs are InputErrors naming file and record."""

from __future__ import annotations

import resource
import struct
import zlib

import numpy as np
import pytest
import zstandard
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.errors import InputError
from pipeline.io.lab_recording import MarkerStream, Recording
from pipeline.io.mcap_reader import MAX_CHUNK_BYTES, read_log
from pipeline.io.mcap_writer import write_recording

MAGIC = b"\x89MCAP0\r\n"


def _record(op: int, body: bytes) -> bytes:
    return bytes([op]) + struct.pack("<Q", len(body)) + body


def _str(s: str) -> bytes:
    return struct.pack("<I", len(s.encode())) + s.encode()


def _header() -> bytes:
    return _record(0x01, _str("") + _str("test"))


FIRST = 8 + 21  # the byte offset of the first record after the magic and the header


def _schema(sid: int = 1) -> bytes:
    return _record(0x03, struct.pack("<H", sid) + _str("mocap4r2_msgs/msg/Markers") + _str("ros2msg") + _str("x"))


def _channel(cid: int = 1, sid: int = 1) -> bytes:
    return _record(0x04, struct.pack("<HH", cid, sid) + _str("/markers") + _str("cdr") + struct.pack("<I", 0))


def _chunk(records: bytes, compression: str = "", stated: int | None = None, payload: bytes | None = None) -> bytes:
    stated = len(records) if stated is None else stated
    payload = records if payload is None else payload
    body = (
        struct.pack("<QQQI", 0, 0, stated, zlib.crc32(records))
        + _str(compression)
        + struct.pack("<Q", len(payload))
        + payload
    )
    return _record(0x06, body)


def _file(tmp_path, *records: bytes):
    path = tmp_path / "hostile.mcap"
    path.write_bytes(MAGIC + _header() + b"".join(records) + _record(0x0F, struct.pack("<I", 0)))
    return path


@pytest.mark.parametrize(
    "record, match",
    [
        (
            _record(0x03, struct.pack("<H", 1) + struct.pack("<I", 100) + b"abc"),
            f"Schema record at byte {FIRST} is shorter than its name",
        ),
        (_record(0x03, b"\x01"), f"Schema record at byte {FIRST} is shorter than its id"),
        (
            _record(0x03, struct.pack("<H", 1) + _str("a") + _str("b") + struct.pack("<I", 9)),
            f"Schema record at byte {FIRST} is shorter than its data",
        ),
        (_record(0x04, b"\x01\x00\x01"), f"Channel record at byte {FIRST} is shorter than its id"),
        (
            _record(0x04, struct.pack("<HH", 1, 1) + _str("/t") + struct.pack("<I", 50)),
            f"Channel record at byte {FIRST} is shorter than its message_encoding",
        ),
        (_record(0x05, struct.pack("<HI", 1, 0)), f"Message record at byte {FIRST} is shorter than its header"),
        (
            _record(0x0C, _str("m") + struct.pack("<I", 8) + _str("k") + struct.pack("<I", 99)),
            f"Metadata record at byte {FIRST} is shorter than its metadata value",
        ),
        (_record(0x06, b"\x00" * 20), f"Chunk record at byte {FIRST} is shorter than its header"),
        (
            _record(0x06, struct.pack("<QQQI", 0, 0, 4, 0) + _str("") + struct.pack("<Q", 1000) + b"abcd"),
            f"Chunk record at byte {FIRST} is shorter than its records",
        ),
    ],
)
def test_a_record_shorter_than_its_fields_names_the_file_and_record(tmp_path, record, match):
    path = _file(tmp_path, record)
    with pytest.raises(InputError, match=f"hostile.mcap: {match}"):
        read_log(path)


def test_a_short_message_inside_a_chunk_names_the_chunk_and_channel(tmp_path):
    records = _schema() + _channel() + _record(0x05, struct.pack("<HI", 1, 7))
    path = _file(tmp_path, _chunk(records))
    with pytest.raises(
        InputError,
        match=rf"hostile.mcap: chunk at byte {FIRST}: Message record at byte \d+ of its "
        r"records \(channel 1\) is shorter than its 22-byte header",
    ):
        read_log(path)


def test_a_short_schema_inside_a_chunk_names_the_chunk(tmp_path):
    path = _file(tmp_path, _chunk(_record(0x03, b"\x01")))
    with pytest.raises(InputError, match=f"chunk at byte {FIRST}: Schema record at byte 0 of its records is shorter"):
        read_log(path)


def test_a_chunk_stating_a_terabyte_is_refused_before_decompressing(tmp_path):
    records = _schema() + _channel()
    payload = zstandard.ZstdCompressor().compress(records)
    path = _file(tmp_path, _chunk(records, "zstd", stated=10**12, payload=payload))
    with pytest.raises(
        InputError,
        match=f"chunk at byte {FIRST} states 1000000000000 bytes uncompressed, more than "
        f"this reader's limit of {MAX_CHUNK_BYTES}",
    ):
        read_log(path)


def _bomb(total: int) -> bytes:
    """A zstd frame of ``total`` zero bytes, compressed piece by piece (a few KB)."""
    c = zstandard.ZstdCompressor(level=3).compressobj()
    piece = bytes(64 << 20)
    out = [c.compress(piece) for _ in range(total // len(piece))]
    return b"".join(out) + c.flush()


@pytest.mark.parametrize("cut", [False, True])
def test_a_zstd_bomb_is_refused_without_inflating_it(tmp_path, cut):
    bomb = _bomb(4 << 30)
    assert len(bomb) < 200_000
    chunk = _chunk(b"\x00" * 1000, "zstd", stated=1000, payload=bomb)
    path = _file(tmp_path, chunk)
    if cut:  # a file cut inside the bomb chunk
        path.write_bytes(MAGIC + _header() + chunk[: len(chunk) - 10])
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(InputError, match=f"chunk at byte {FIRST} decompresses to more than the 1000 bytes it states"):
        read_log(path)
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mb < 200, f"peak memory grew by {grown_mb:.0f} MB"


def test_an_lz4_chunk_inflating_past_its_size_is_refused(tmp_path):
    import lz4.frame

    payload = lz4.frame.compress(bytes(10 << 20))
    path = _file(tmp_path, _chunk(b"\x00" * 64, "lz4", stated=64, payload=payload))
    with pytest.raises(InputError, match="decompresses to more than the 64 bytes it states"):
        read_log(path)


def _valid_log(tmp_path) -> bytes:
    t = np.arange(30, dtype=np.int64) * 10_000_000
    xyz = np.random.default_rng(1).normal(size=(30, 3, 3))
    rec = Recording(source="unit", markers=[MarkerStream("alice", ["A", "B", "C"], t, xyz)], poses=[])
    path = write_recording(rec, tmp_path / "valid.mcap", chunk_size=1024, start_ns=10**18, compression="none")
    return path.read_bytes()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_damaged_bytes_give_a_result_or_an_input_error_never_a_crash(tmp_path, data):
    raw = bytearray(_valid_log(tmp_path))
    for _ in range(data.draw(st.integers(1, 6))):
        at = data.draw(st.integers(8, len(raw) - 1))
        raw[at] = data.draw(st.integers(0, 255))
    raw = raw[: data.draw(st.integers(9, len(raw)))]
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(raw))
    try:
        content = read_log(path)
    except InputError as exc:
        assert "damaged.mcap" in str(exc)
    else:
        assert content.report["path"] == str(path)


def test_the_bytes_read_are_recorded_for_provenance(tmp_path):
    import hashlib

    from pipeline.io.store import read_sha256

    raw = _valid_log(tmp_path)
    path = tmp_path / "valid.mcap"
    read_log(path)
    path.write_bytes(raw + b"appended later")
    assert read_sha256(path) == hashlib.sha256(raw).hexdigest()


def test_infinite_positions_are_read_as_not_seen_and_reported_by_topic(tmp_path):
    from pipeline.io.lab_recording import PoseStream

    t = np.arange(10, dtype=np.int64) * 10_000_000
    xyz = np.ones((10, 2, 3))
    xyz[3, 1, 0] = np.inf
    xyz[6, 0, 2] = -np.inf
    pos = np.zeros((10, 3))
    pos[2, 1] = np.inf
    q = np.tile([0.0, 0.0, 0.0, 1.0], (10, 1))
    rec = Recording(
        source="unit", markers=[MarkerStream("alice", ["A", "B"], t, xyz)], poses=[PoseStream("box", "box", t, pos, q)]
    )
    path = write_recording(rec, tmp_path / "inf.mcap", start_ns=10**18)
    content = read_log(path)
    assert not np.isinf(content.markers.xyz).any() and not np.isinf(content.poses.position).any()
    assert np.isnan(content.markers.xyz).any(axis=1).sum() == 2
    assert np.isnan(content.poses.position).any(axis=1).sum() == 1
    assert sum(content.report["infinite_samples"].values()) == 3
    assert any("2 marker positions hold ±inf" in w and "inf.mcap: topic " in w for w in content.report["warnings"])
