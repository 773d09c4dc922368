"""The Parquet store: provenance metadata, atomic writes, contract checks."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from numpy.testing import assert_array_equal

import pipeline
from pipeline.io import store
from pipeline.io.store import ContractError, read_table, table_metadata, write_json_atomic, write_table


def _bodies(n: int = 4) -> pa.Table:
    return pa.table(
        {
            "take": ["t"] * n,
            "time_ns": np.arange(n, dtype=np.int64),
            "subject": ["box"] * n,
            "body": ["box"] * n,
            **{k: np.linspace(0, 1, n) for k in ("x", "y", "z", "qx", "qy", "qz")},
            "qw": np.ones(n),
        }
    )


def test_metadata_carries_contract_params_input_hashes_and_version(tmp_path):
    source = tmp_path / "log.mcap"
    source.write_bytes(b"some bytes")
    path = write_table(
        _bodies(),
        tmp_path / "bodies.parquet",
        contract="bodies",
        version="1",
        params={"units": "mm", "b": [1, 2]},
        inputs=[source],
    )
    meta = table_metadata(path)
    assert meta["contract"] == "bodies" and meta["version"] == "1"
    assert meta["params"] == {"units": "mm", "b": [1, 2]}
    assert meta["params_sha256"] == store.params_sha256({"b": [1, 2], "units": "mm"})
    assert meta["inputs"] == {str(source): hashlib.sha256(b"some bytes").hexdigest()}
    assert meta["package_version"] == pipeline.__version__
    assert_array_equal(read_table(path, contract="bodies")["time_ns"].to_numpy(), np.arange(4))


def test_pandas_frames_are_stored_without_their_index(tmp_path):
    df = _bodies().to_pandas()
    df.index = df.index + 10
    table = read_table(write_table(df, tmp_path / "b.parquet", contract="bodies", version="1", params={}, inputs=[]))
    assert table.column_names == list(df.columns)
    assert json.loads(table.schema.metadata[b"mocap_ioc"])["contract"] == "bodies"


def test_contract_violations_name_the_field(tmp_path):
    with pytest.raises(ContractError, match="lacks field 'qw'"):
        write_table(
            _bodies().drop_columns(["qw"]), tmp_path / "b.parquet", contract="bodies", version="1", params={}, inputs=[]
        )
    wrong = _bodies().set_column(1, "time_ns", pa.array(np.arange(4, dtype=np.float64)))
    with pytest.raises(ContractError, match="'time_ns': type double, contract says int64"):
        write_table(wrong, tmp_path / "b.parquet", contract="bodies", version="1", params={}, inputs=[])
    assert not list(tmp_path.iterdir())


def test_reading_with_the_wrong_contract_is_refused(tmp_path):
    path = write_table(_bodies(), tmp_path / "b.parquet", contract="bodies", version="1", params={}, inputs=[])
    with pytest.raises(ContractError, match="holds table 'bodies', expected 'markers'"):
        read_table(path, contract="markers")


def test_contract_check_is_pluggable(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setattr(store, "contract_check", lambda table, contract, where: seen.append((contract, where)))
    path = write_table(
        pd.DataFrame({"a": [1]}), tmp_path / "x.parquet", contract="other", version="0", params={}, inputs=[]
    )
    assert seen == [("other", str(path))]


def test_failed_write_keeps_the_earlier_file(tmp_path, monkeypatch):
    path = write_table(_bodies(2), tmp_path / "b.parquet", contract="bodies", version="1", params={}, inputs=[])

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(store.pq, "write_table", broken)
    with pytest.raises(OSError):
        write_table(_bodies(5), path, contract="bodies", version="1", params={}, inputs=[])
    assert read_table(path).num_rows == 2
    assert [p.name for p in tmp_path.iterdir()] == ["b.parquet"]


def test_json_is_written_atomically(tmp_path):
    path = write_json_atomic({"a": 1, "p": tmp_path}, tmp_path / "r.json")
    assert json.loads(path.read_text()) == {"a": 1, "p": str(tmp_path)}
    with pytest.raises(TypeError):
        write_json_atomic({"a": object.__new__(type("X", (), {"__str__": None}))}, path)
    assert json.loads(path.read_text())["a"] == 1
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_a_file_that_is_not_parquet_is_an_input_error(tmp_path):
    bad = tmp_path / "x.parquet"
    bad.write_text("nope")
    with pytest.raises(pipeline.errors.InputError, match="x.parquet"):
        read_table(bad)
