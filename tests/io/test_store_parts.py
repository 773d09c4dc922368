"""A table published in parts, a take's rows after another's (``Publication.parts``): the very bytes of the
whole table published at once, one file (cut into pyarrow's row groups across the parts, or a row group per
take) or a dataset by take;
each part checked against its contract; a failure mid-stream leaves the published table as it was."""

from __future__ import annotations

import hashlib

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pipeline.io import store


def _markers(rows_per_take: list[int]) -> pd.DataFrame:
    """A markers table of one take per entry, sorted by take as the stages sort it."""
    rng = np.random.default_rng(0)
    parts = []
    for t, n in enumerate(rows_per_take):
        frame = np.arange(n, dtype=np.int64)
        parts.append(
            pd.DataFrame(
                {
                    "take": f"take{t:02d}",
                    "time_ns": frame * 10_000_000,
                    "frame": frame,
                    "subject": "alice",
                    "marker": np.array(["LSHO", "RSHO", "LELB"])[frame % 3],
                    "x": rng.standard_normal(n),
                    "y": rng.standard_normal(n),
                    "z": rng.standard_normal(n),
                    "occluded": frame % 7 == 0,
                }
            )
        )
    return pd.concat(parts, ignore_index=True)


def _takes(table: pd.DataFrame) -> list[pd.DataFrame]:
    return [rows.reset_index(drop=True) for _, rows in table.groupby("take", sort=True)]


def _digest(path) -> str:
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    return hashlib.sha256(b"".join(f.name.encode() + f.read_bytes() for f in files)).hexdigest()


def _in_parts(out, parts, *, partitioned=False, by=None, digests=None, keep=None, empty=None, group_by=None):
    with store.publishing(out, {"k": 1}, [], partitioned=partitioned) as pub:
        empty = parts[0][:0] if empty is None else empty
        with pub.parts("markers", empty, by=by, digests=digests, keep=keep, group_by=group_by) as add:
            for part in parts:
                add(part)


# takes of 0.6, 0.7 and 0.9 × 2^20 rows: the row groups of 2^20 rows end inside a take
@pytest.mark.parametrize("rows", [[5, 3, 8], [629_146, 734_003, 943_718]])
def test_one_file_in_parts_is_the_whole_table_s_bytes(tmp_path, rows):
    table = _markers(rows)
    store.publish(tmp_path / "whole", {"markers": table}, params={"k": 1}, inputs=[])
    _in_parts(tmp_path / "parts", _takes(table))
    whole, parts = tmp_path / "whole" / "markers.parquet", tmp_path / "parts" / "markers.parquet"
    assert parts.read_bytes() == whole.read_bytes()
    assert pq.ParquetFile(parts).num_row_groups == -(-sum(rows) // 2**20)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(st.integers(0, 12), min_size=1, max_size=6), group=st.integers(1, 9))
@example(rows=[2, 2], group=2)  # the parts fill their row groups exactly: nothing left for the last write
def test_parts_of_any_sizes_are_cut_into_the_row_groups_of_the_whole_table(tmp_path_factory, rows, group):
    # a small row group so that parts end before, at and after its boundaries: the file pq.write_table makes
    tmp = tmp_path_factory.mktemp("groups")
    table = _markers(rows)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(store, "_ROW_GROUP", group)
        _in_parts(tmp / "parts", _takes(table), empty=table[:0])
    written = tmp / "parts" / "markers.parquet"
    whole = pq.read_table(written)
    pq.write_table(whole, tmp / "whole.parquet", row_group_size=group)
    assert written.read_bytes() == (tmp / "whole.parquet").read_bytes()
    assert pq.ParquetFile(written).num_row_groups == max(1, -(-sum(rows) // group))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    rows=st.lists(st.integers(0, 12), min_size=1, max_size=6),
    group=st.integers(1, 9),
    cuts=st.lists(st.integers(0, 60), max_size=4),
)
@example(rows=[5, 3, 8], group=100, cuts=[])  # every take fits: one row group each
def test_a_row_group_per_take_is_the_same_file_in_parts_of_any_sizes(tmp_path_factory, rows, group, cuts):
    """Parts cut anywhere (within and across takes) give the bytes of the whole table written with group_by:
    a row group per take, and a take longer than a row group cut into as many as pq.write_table would."""
    tmp = tmp_path_factory.mktemp("per_take")
    table = _markers(rows)
    bounds = [0, *sorted(c for c in cuts if c < len(table)), len(table)]
    parts = [table[a:b] for a, b in zip(bounds[:-1], bounds[1:])]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(store, "_ROW_GROUP", group)
        store.publish(tmp / "whole", {"markers": table}, params={"k": 1}, inputs=[], group_by={"markers": "take"})
        _in_parts(tmp / "parts", parts, empty=table[:0], group_by="take")
    written, whole = tmp / "parts" / "markers.parquet", tmp / "whole" / "markers.parquet"
    assert written.read_bytes() == whole.read_bytes()
    file = pq.ParquetFile(written)
    groups = [file.read_row_group(g).column("take").unique().to_pylist() for g in range(file.num_row_groups)]
    assert all(len(takes) == 1 for takes in groups if takes)  # no row group holds two takes
    assert file.num_row_groups == max(1, sum(-(-n // group) for n in rows))
    pd.testing.assert_frame_equal(pq.read_table(written).to_pandas(), table.reset_index(drop=True))


def test_a_take_is_read_from_its_own_row_group(tmp_path):
    table = _markers([5, 3, 8])
    path = store.write_table(table, tmp_path / "m.parquet", contract="markers", params={}, inputs=[], group_by="take")
    assert pq.ParquetFile(path).num_row_groups == 3
    for take, rows in zip(["take00", "take01", "take02"], _takes(table)):
        pd.testing.assert_frame_equal(store.read_take(path, take, contract="markers").to_pandas(), rows)


def test_a_dataset_in_parts_is_the_whole_dataset_s_files(tmp_path):
    table = _markers([4, 6, 5])
    store.publish(
        tmp_path / "whole", {"markers": table}, params={"k": 1}, inputs=[], partitioned=True, by={"markers": "take"}
    )
    _in_parts(tmp_path / "parts", _takes(table), partitioned=True, by="take")
    assert store.dataset_partitions(tmp_path / "parts" / "markers.parquet") == ["take00", "take01", "take02"]
    assert _digest(tmp_path / "parts" / "markers.parquet") == _digest(tmp_path / "whole" / "markers.parquet")


def test_a_rerun_in_parts_replaces_its_takes_and_keeps_the_others(tmp_path):
    table = _markers([4, 6, 5])
    digests = {f"take{t:02d}": f"d{t}" for t in range(3)}
    with store.publishing(tmp_path / "whole", {"k": 1}, [], partitioned=True) as pub:
        pub.dataset("markers", table, digests=digests, keep=set())
    _in_parts(tmp_path / "parts", _takes(table), digests=digests, keep=set())
    assert _digest(tmp_path / "parts" / "markers.parquet") == _digest(tmp_path / "whole" / "markers.parquet")
    kept = tmp_path / "parts" / "markers.parquet" / "take=take00" / "part.parquet"
    before = kept.read_bytes()
    again = table[table["take"] != "take00"].copy()
    again.loc[again["take"] == "take01", "x"] += 1.0
    _in_parts(tmp_path / "parts", _takes(again), digests=digests, keep={"take00"})
    assert kept.read_bytes() == before
    read = store.read_table(tmp_path / "parts" / "markers.parquet", contract="markers").to_pandas()
    np.testing.assert_array_equal(
        read.loc[read["take"] == "take01", "x"], table.loc[table["take"] == "take01", "x"] + 1
    )


def test_no_rows_publish_the_empty_table_as_one_file(tmp_path):
    empty = _markers([3])[:0]
    store.publish(tmp_path / "whole", {"markers": empty}, params={"k": 1}, inputs=[])
    for partitioned in (False, True):
        _in_parts(tmp_path / f"parts{partitioned}", [empty], partitioned=partitioned, by="take", empty=empty)
        out = tmp_path / f"parts{partitioned}" / "markers.parquet"
        assert out.is_file()
        assert out.read_bytes() == (tmp_path / "whole" / "markers.parquet").read_bytes()


@pytest.mark.parametrize("partitioned", [False, True])
def test_a_failure_mid_stream_leaves_the_published_table_as_it_was(tmp_path, partitioned):
    table = _markers([4, 6, 5])
    _in_parts(tmp_path, _takes(table), partitioned=partitioned, by="take")
    before = _digest(tmp_path / "markers.parquet")
    newer = _takes(_markers([9, 9, 9]))
    with pytest.raises(RuntimeError, match="take 2 failed"):
        with store.publishing(tmp_path, {"k": 2}, [], partitioned=partitioned) as pub:
            with pub.parts("markers", newer[0][:0], by="take") as add:
                add(newer[0])
                add(newer[1])
                raise RuntimeError("take 2 failed")
    assert _digest(tmp_path / "markers.parquet") == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["markers.parquet"]


@pytest.mark.parametrize("partitioned", [False, True])
def test_each_part_is_checked_against_the_contract(tmp_path, partitioned):
    table = _markers([4, 6])
    _in_parts(tmp_path, _takes(table), partitioned=partitioned, by="take")
    before = _digest(tmp_path / "markers.parquet")
    first, second = _takes(table)
    with pytest.raises(store.ContractError, match="markers.*lacks field 'occluded'"):
        _in_parts(tmp_path, [first, second.drop(columns="occluded")], partitioned=partitioned, by="take")
    assert _digest(tmp_path / "markers.parquet") == before
