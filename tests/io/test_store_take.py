"""One take at a time: a table noted as read without its rows, its takes listed, and one take's rows read, from
one file (its row groups) or a dataset (its partition), equal to the rows of the whole table."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pipeline.errors import InputError
from pipeline.io import store
from pipeline.io.inputs import forget, input_lineage

TAKES = ["b/2", "a", "c d", "a", "b/2", "a"]
ROWS = pd.DataFrame(
    {
        "take": TAKES,
        "time_ns": np.arange(len(TAKES), dtype=np.int64),
        "subject": "",
        "body": "cup",
        "x": np.linspace(0.1, 0.6, len(TAKES)),
        "y": 0.0,
        "z": 1.0,
        "qx": 0.0,
        "qy": 0.0,
        "qz": 0.0,
        "qw": 1.0,
    }
)


def _tables(tmp_path):
    """The rows as one file sorted by take (as the stages write them) in row groups of two rows, and as a
    dataset; both recording an upstream input."""
    upstream = tmp_path / "log.mcap"
    upstream.write_bytes(b"log")
    sorted_rows = ROWS.sort_values("take", kind="stable", ignore_index=True)
    file = store.write_table(sorted_rows, tmp_path / "file.parquet", contract="bodies", params={}, inputs=[upstream])
    table = pq.read_table(file)
    pq.write_table(table, file, row_group_size=2)  # several row groups, the same metadata
    dataset = store.write_dataset(ROWS, tmp_path / "set.parquet", contract="bodies", params={}, inputs=[upstream])
    return file, dataset


@pytest.mark.parametrize("layout", [0, 1])
def test_one_take_reads_the_rows_the_whole_table_holds_for_it(tmp_path, layout):
    path = _tables(tmp_path)[layout]
    table = store.read_table(path, contract="bodies")
    whole = table.to_pandas()
    assert store.column_values(path) == ["a", "b/2", "c d"]
    for take in ["a", "b/2", "c d"]:
        part = store.read_take(path, take, contract="bodies")
        # a file's rows carry the file's provenance, a partition's its own (as the whole read of that partition)
        own = table if layout == 0 else store.read_table(path, partitions=[take])
        assert part.schema == own.schema and part.schema.metadata == own.schema.metadata
        pd.testing.assert_frame_equal(part.to_pandas(), whole[whole["take"] == take].reset_index(drop=True))
    missing = store.read_take(path, "z", contract="bodies")
    assert missing.num_rows == 0 and missing.schema.names == whole.columns.tolist()


@pytest.mark.parametrize("layout", [0, 1])
def test_the_values_of_any_column_are_read_row_group_by_row_group(tmp_path, layout):
    path = _tables(tmp_path)[layout]
    assert store.column_values(path, "time_ns") == list(range(len(TAKES)))
    with pytest.raises(InputError, match="no column 'frame'"):
        store.column_values(path, "frame")


@pytest.mark.parametrize("layout", [0, 1])
def test_a_table_noted_without_its_rows_records_what_reading_it_whole_records(tmp_path, layout):
    path = _tables(tmp_path)[layout]
    store.read_table(path)
    read = store.read_sha256(path), input_lineage([path])
    forget(path)
    assert store.read_sha256(path) is None
    store.record_table(path)
    assert (store.read_sha256(path), input_lineage([path])) == read
    assert read[1] and str(tmp_path / "log.mcap") in read[1]


def test_one_take_of_another_contract_is_refused_by_name(tmp_path):
    path = _tables(tmp_path)[0]
    with pytest.raises(store.ContractError, match="holds table 'bodies', expected 'markers'"):
        store.read_take(path, "a", contract="markers")


def test_a_file_that_is_not_parquet_is_an_input_error_naming_it(tmp_path):
    path = tmp_path / "bad.parquet"
    path.write_bytes(b"not parquet")
    for read in (
        lambda: store.read_take(path, "a"),
        lambda: store.column_values(path),
        lambda: store.record_table(path),
    ):
        with pytest.raises(InputError, match="bad.parquet"):
            read()


def test_a_take_read_from_a_file_is_the_file_schema_even_with_no_row(tmp_path):
    path = _tables(tmp_path)[0]
    assert store.read_take(path, "z").schema == pa.schema(pq.read_schema(path))


def test_a_take_of_a_file_with_no_provenance_is_read_when_no_contract_is_asked(tmp_path):
    path = tmp_path / "plain.parquet"
    pq.write_table(pa.Table.from_pandas(ROWS, preserve_index=False), path)
    rows = store.read_take(path, "a").to_pandas()
    pd.testing.assert_frame_equal(rows, ROWS[ROWS["take"] == "a"].reset_index(drop=True))
    with pytest.raises(store.NotRecorded, match="plain.parquet"):
        store.read_take(path, "a", contract="bodies")
