"""The compiled Markers decoder stays inside its buffer whatever the bytes and spans it is given."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.io.markers_cdr import MarkersEncoder, decode_markers


@settings(max_examples=200, deadline=None)
@given(
    st.binary(min_size=0, max_size=400), st.lists(st.tuples(st.integers(-50, 450), st.integers(-50, 450)), max_size=6)
)
def test_arbitrary_bytes_and_spans_decode_or_are_flagged(data, spans):
    buf = np.frombuffer(data, np.uint8)
    start = np.array([s for s, _ in spans], np.int64)
    length = np.array([n for _, n in spans], np.int64)
    batch = decode_markers(buf, start, length)
    assert batch.ok.shape == start.shape
    inside = (start >= 0) & (start + length <= buf.size)
    assert not (batch.ok & ~inside).any()  # a span outside the buffer is never read as a message


@given(st.integers(0, 200))
def test_a_frame_cut_anywhere_is_flagged_not_misread(cut):
    frame = MarkersEncoder(["A", "BB", "CCC"]).encode(5, 1, np.arange(9.0).reshape(3, 3))
    buf = np.frombuffer(frame[: min(cut, len(frame) - 1)], np.uint8)
    assert not decode_markers(buf, np.array([0]), np.array([buf.size])).ok[0]
    whole = decode_markers(np.frombuffer(frame, np.uint8), np.array([0]), np.array([len(frame)]))
    assert whole.ok[0]
