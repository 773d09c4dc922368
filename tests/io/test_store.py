"""The output discipline of pipeline.io.store: all-or-nothing publish, cleanup after a kill, umask, read hashes.

The Parquet store: provenance metadata, atomic writes, contract checks."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
import subprocess
import sys

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from numpy.testing import assert_array_equal

import pipeline
from pipeline.errors import InputError
from pipeline.io import store
from pipeline.io.store import (
    ContractError,
    contract_version,
    publish,
    publishing,
    read_json,
    read_sha256,
    read_table,
    table_metadata,
    write_json_atomic,
    write_table,
)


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


def _bodies_schema() -> pa.Schema:
    return pa.schema([(f["name"], f["type"]) for f in store.load_contract("bodies")["fields"]])


def test_publish_writes_tables_and_files_with_the_contract_version(tmp_path):
    paths = publish(
        tmp_path / "out",
        {"bodies": _bodies()},
        {"m.json": {"a": 1}, "p.csv": _bodies().to_pandas()},
        params={"k": 1},
        inputs=[],
    )
    assert sorted(p.name for p in paths) == ["bodies.parquet", "m.json", "p.csv"]
    assert sorted(os.listdir(tmp_path / "out")) == ["bodies.parquet", "m.json", "p.csv"]
    meta = table_metadata(tmp_path / "out" / "bodies.parquet")
    assert meta["version"] == contract_version("bodies") == "1"
    assert json.loads((tmp_path / "out" / "m.json").read_text()) == {"a": 1}


def test_a_version_other_than_the_contracts_is_refused(tmp_path):
    with pytest.raises(ContractError, match="version 2, its contract is version 1"):
        store.write_table(_bodies(), tmp_path / "b.parquet", contract="bodies", version="2", params={}, inputs=[])


def test_a_failure_inside_publish_leaves_the_earlier_outputs(tmp_path):
    out = tmp_path / "out"
    publish(out, {"bodies": _bodies(2)}, {"m.json": {"run": 1}}, params={}, inputs=[])
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(RuntimeError, match="killed"), publishing(out, {}, []) as pub:
        pub.table("bodies", _bodies(5))  # the new table is complete...
        raise RuntimeError("killed")  # ... but the stage dies before its JSON
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_failure_inside_a_stream_leaves_the_earlier_output(tmp_path):
    out = tmp_path / "out"
    publish(out, {"bodies": _bodies(2)}, params={}, inputs=[])
    before = (out / "bodies.parquet").read_bytes()
    with pytest.raises(RuntimeError), publishing(out, {}, []) as pub, pub.stream("bodies", _bodies_schema()) as write:
        write(_bodies(3))
        raise RuntimeError("worker died")
    assert (out / "bodies.parquet").read_bytes() == before
    assert os.listdir(out) == ["bodies.parquet"]


def test_a_failed_first_run_leaves_no_output_folder_but_keeps_one_that_was_there(tmp_path):
    new = tmp_path / "new" / "out"
    with pytest.raises(RuntimeError), publishing(new, {}, []) as pub:
        pub.table("bodies", _bodies(2))
        raise RuntimeError("bad input found while streaming")
    assert not new.exists()
    kept = tmp_path / "kept"
    kept.mkdir()
    with pytest.raises(RuntimeError), publishing(kept, {}, []):
        raise RuntimeError("bad input")
    assert kept.is_dir() and os.listdir(kept) == []


def test_a_stream_is_written_in_row_groups_and_checked_against_its_contract(tmp_path):
    with publishing(tmp_path, {"k": 3}, []) as pub, pub.stream("bodies", _bodies_schema()) as write:
        write(_bodies(3))
        write(_bodies(2).to_batches()[0])
    assert pq.ParquetFile(tmp_path / "bodies.parquet").metadata.num_row_groups == 2
    assert table_metadata(tmp_path / "bodies.parquet")["params"] == {"k": 3}
    with (
        pytest.raises(ContractError, match="lacks field 'qw'"),
        publishing(tmp_path, {}, []) as pub,
        pub.stream("bodies", _bodies_schema().remove(10)),
    ):
        pass


def test_a_killed_run_leaves_temp_names_that_the_next_run_removes(tmp_path):
    out = tmp_path / "out"
    # A child that stages an output and is killed (os._exit skips every cleanup) mid-publish.
    code = (
        "import os, sys; from pipeline.io.store import publishing\n"
        "with publishing(sys.argv[1], {}, []) as pub:\n"
        "    pub.file('big.bin', b'x' * 1000)\n"
        "    (pub.out_dir / f'.features.parquet.pid{os.getpid()}.abcd1234.tmp').write_bytes(b'y')\n"
        "    os._exit(9)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, str(out)])
    assert proc.wait() == 9
    left = sorted(os.listdir(out))
    assert len(left) == 2 and all(f".pid{proc.pid}." in name for name in left)
    (out / ".learn_curve.csv.tmp").write_text("fixed-name temp of an earlier version")
    (out / ".features.parquet.k3j_x9ab.tmp").write_text("mkstemp temp of an earlier version")
    (out / ".hidden_user_file").write_text("not ours")
    live = out / f".publish.pid{os.getpid()}.0000beef"  # a live writer's staging is left alone
    live.mkdir()
    publish(out, {"bodies": _bodies()}, params={}, inputs=[])
    assert sorted(os.listdir(out)) == sorted([".hidden_user_file", "bodies.parquet", live.name])


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_output_modes_follow_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        publish(tmp_path, {"bodies": _bodies()}, {"m.json": {}}, params={}, inputs=[])
        store.write_json_atomic({}, tmp_path / "single.json")
    finally:
        os.umask(old)
    for name in ("bodies.parquet", "m.json", "single.json"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~umask, name


def test_provenance_records_the_bytes_read_not_the_file_at_write_time(tmp_path):
    src = tmp_path / "in" / "bodies.parquet"
    publish(src.parent, {"bodies": _bodies(3)}, params={}, inputs=[])
    read = src.read_bytes()
    read_table(src, contract="bodies")
    pq.write_table(_bodies(7), src)  # replaced by another program while the stage runs
    publish(tmp_path / "out", {"bodies": _bodies()}, params={}, inputs=[src])
    recorded = table_metadata(tmp_path / "out" / "bodies.parquet")["inputs"][str(src)]
    assert recorded == hashlib.sha256(read).hexdigest() != hashlib.sha256(src.read_bytes()).hexdigest()


def test_publishing_a_file_forgets_what_was_read_from_it(tmp_path):
    publish(tmp_path, {"bodies": _bodies(3)}, params={}, inputs=[])
    read_table(tmp_path / "bodies.parquet")
    assert read_sha256(tmp_path / "bodies.parquet") is not None
    publish(tmp_path, {"bodies": _bodies(4)}, params={}, inputs=[])
    assert read_sha256(tmp_path / "bodies.parquet") is None


def test_an_input_never_read_is_hashed_when_written(tmp_path):
    src = tmp_path / "manifest.yaml"
    src.write_text("take: a\n")
    publish(tmp_path / "out", {"bodies": _bodies()}, params={}, inputs=[src])
    assert (
        table_metadata(tmp_path / "out" / "bodies.parquet")["inputs"][str(src)]
        == hashlib.sha256(b"take: a\n").hexdigest()
    )


def test_an_output_folder_that_is_a_file_is_an_input_error(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="f: output folder is an existing file"):
        publish(tmp_path / "f", {"bodies": _bodies()}, params={}, inputs=[])
    with pytest.raises(InputError, match="a part of its path is a file"):
        publish(tmp_path / "f" / "sub", {"bodies": _bodies()}, params={}, inputs=[])


def test_a_write_refused_by_the_system_is_an_input_error(tmp_path, monkeypatch):
    def refused(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(store.pq, "write_table", refused)
    with pytest.raises(InputError, match="cannot write: Permission denied"):
        publish(tmp_path, {"bodies": _bodies()}, params={}, inputs=[])
    assert os.listdir(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_an_unwritable_output_folder_is_an_input_error(tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o500)
    try:
        with pytest.raises(InputError, match="ro: output folder is not writable"):
            publish(out, {"bodies": _bodies()}, params={}, inputs=[])
    finally:
        out.chmod(0o700)


def test_a_full_disk_is_an_input_error_and_keeps_the_earlier_output(tmp_path, monkeypatch):
    publish(tmp_path, {"bodies": _bodies(2)}, params={}, inputs=[])

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store.pq, "write_table", full)
    with pytest.raises(InputError, match=f"{tmp_path}: cannot write: No space left on device"):
        publish(tmp_path, {"bodies": _bodies(5)}, params={}, inputs=[])
    assert read_table(tmp_path / "bodies.parquet").num_rows == 2
    assert os.listdir(tmp_path) == ["bodies.parquet"]


@pytest.mark.parametrize(
    "content, match",
    [
        (b"PAR1 garbage PAR1", "cannot read Parquet table"),
        (b"", "cannot read Parquet table"),
    ],
)
def test_garbage_parquet_is_an_input_error(tmp_path, content, match):
    bad = tmp_path / "x.parquet"
    bad.write_bytes(content)
    with pytest.raises(InputError, match=f"x.parquet: {match}"):
        read_table(bad)


def test_a_folder_or_missing_file_given_as_a_table_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="is a folder"):
        read_table(tmp_path)
    with pytest.raises(InputError, match="nope.parquet: cannot read Parquet table: No such file"):
        read_table(tmp_path / "nope.parquet")


def test_damaged_provenance_metadata_is_an_input_error(tmp_path):
    table = _bodies().replace_schema_metadata({b"mocap_ioc": b"\xff not json"})
    pq.write_table(table, tmp_path / "b.parquet")
    with pytest.raises(InputError, match="damaged 'mocap_ioc' schema metadata"):
        read_table(tmp_path / "b.parquet", contract="bodies")


@pytest.mark.parametrize(
    "content, match",
    [
        (b"{not json", "not valid JSON \\(line 1, column 2"),
        (b"\x89PNG\x00\xff", "not a text JSON file \\(byte 0"),
    ],
)
def test_garbage_json_is_an_input_error_naming_the_file(tmp_path, content, match):
    bad = tmp_path / "learn_metrics.json"
    bad.write_bytes(content)
    with pytest.raises(InputError, match=f"learn_metrics.json: {match}"):
        read_json(bad)


def test_a_file_without_read_permission_is_an_input_error(tmp_path, monkeypatch):
    f = tmp_path / "m.json"
    f.write_text("{}")
    f.chmod(0)
    if os.geteuid() == 0:  # root reads anything: the refusal is simulated

        def refused(self):
            raise PermissionError(errno.EACCES, "Permission denied", str(self))

        monkeypatch.setattr(type(f), "read_bytes", refused)
    with pytest.raises(InputError, match="m.json: cannot read JSON file: Permission denied"):
        read_json(f)


def test_a_table_without_a_contract_is_refused_and_the_contracts_ship_in_the_package():
    import pyarrow as pa

    from pipeline.io import store

    assert store.SCHEMAS_DIR.parent.name == "pipeline" and (store.SCHEMAS_DIR / "markers.yaml").is_file()
    with pytest.raises(store.ContractError, match="no_such_table"):
        store.check_columns(pa.table({"x": [1]}), "no_such_table", "t.parquet")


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


def test_a_scratch_folder_is_in_the_staging_area_and_never_published(tmp_path):
    out = tmp_path / "out"
    with publishing(out, {}, []) as pub:
        with pub.scratch() as scratch:
            (scratch / "big.f8").write_bytes(b"x" * 64)
            assert scratch.parent == pub.staging
        assert not scratch.exists()
        pub.table("bodies", _bodies(2))
    assert os.listdir(out) == ["bodies.parquet"]
    with pytest.raises(RuntimeError), publishing(out, {}, []) as pub, pub.scratch() as scratch:
        raise RuntimeError("stage failed mid-fit")
    assert not scratch.exists() and os.listdir(out) == ["bodies.parquet"]
