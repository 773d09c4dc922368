"""The Parquet store every stage reads and writes, and the one way a stage publishes its outputs.

Each table carries, in its Arrow schema metadata under the key ``mocap_ioc``, a JSON object::

    {"contract": "markers", "version": "1", "params": {...}, "params_sha256": "...",
     "inputs": {"<path>": "<sha256 of the bytes read>"}, "upstream": {"<path>": "<sha256>"},
     "package_version": "0.1.0"}

``upstream`` is the inputs' own inputs and upstream, as their provenance recorded them (the files the table
descends from, beyond the ones its stage read), so a check needs no file but the table to know where it came from.

Publishing (:func:`publish`, :func:`publishing`): every output of a stage is written into a staging folder
inside the output folder, named with the writer's pid; only when all of them are written are they renamed
into place, so a failed or killed stage leaves the previous outputs as they were. The staging folders and
temp files of a run that was killed are removed by the next publish into the same folder. Outputs get the
modes of the umask (files 0666 & ~umask), as any file a user creates. Files that are not tables (an import's
MCAP logs) are published the same way by :func:`publishing_files`.

Provenance: the I/O helpers here (:func:`read_table`, :func:`read_json`, :func:`read_bytes`) hash the bytes
they read and keep the hash in a per-process registry; provenance records that hash, so a file replaced
during a run is recorded as the bytes the stage used. An input never read through them is hashed when the
output is written.

The parameters that only say where a stage's tasks ran (``executor``, ``scheduler``, ``workers``) or how its
tables are laid out (``partitioned``) are left out of the provenance, so a table is the same bytes from a
process pool or a Dask cluster, and a partition the same table as the rows of one take in a single file.

Contracts: ``pipeline/schemas/<contract>.yaml`` holds each contract's fields and its version (the one spelling of it:
:func:`contract_version`); a table is checked against it when written and when read with ``contract=``; the
check is :data:`contract_check`, a replaceable function ``(table, contract, where)``. A contract's version changes
when its fields do (its ``history`` says how); a table is written at the current version only, and read at an
earlier one when every field added since states its ``absent`` value (:func:`read_as_current`). Read tables through
pyarrow: pandas' ``read_parquet`` drops field metadata.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import hashlib
import json
import os
import re
import secrets
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from urllib.parse import quote, unquote

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)
import pyarrow.parquet as pq
import yaml

import pipeline
from pipeline.errors import InputError
from pipeline.io.inputs import (
    file_sha256,
    input_hashes,
    input_lineage,
    read_bytes,
    read_json,
    read_sha256,
    read_text,
    record_read,
)
from pipeline.io.inputs import forget as _forget
from pipeline.parallel import RUN_KEYS

#: parameters that say where a table was made or how it is laid out, not what it holds: not in its provenance
NOT_RECORDED = (*RUN_KEYS, "partitioned")

__all__ = [  # the reading helpers of pipeline.io.inputs are re-exported: stages read their inputs here
    "METADATA_KEY",
    "ContractError",
    "Publication",
    "NOT_RECORDED",
    "PartitionBy",
    "NotRecorded",
    "check_columns",
    "check_output_dir",
    "clean_stale",
    "code_sha256",
    "column_values",
    "combine_digests",
    "contract_check",
    "contract_version",
    "current_partitions",
    "dataset_partitions",
    "file_sha256",
    "input_hashes",
    "is_dataset",
    "load_contract",
    "params_sha256",
    "partition_digests",
    "prepare_output_dir",
    "publish",
    "publishing",
    "publishing_files",
    "read_as_current",
    "read_take",
    "read_bytes",
    "read_json",
    "read_sha256",
    "read_table",
    "read_text",
    "record_read",
    "record_table",
    "scan_table",
    "table_metadata",
    "table_rows",
    "table_schema",
    "write_dataset",
    "write_json_atomic",
    "write_table",
]

METADATA_KEY = b"mocap_ioc"
#: the contracts ship inside the package (pipeline/schemas), so an installed wheel checks its tables too
SCHEMAS_DIR = Path(__file__).resolve().parents[1] / "schemas"
#: staging folders and temp files carry the writer's pid, so the next run can tell a dead writer's from a live one's
_STAGING = re.compile(r"^\.publish\.pid(\d+)\.[0-9a-f]+$")
_TEMP = re.compile(r"^\..+\.pid(\d+)\.[0-9a-f]+\.tmp$")
#: the fixed or unmarked temp names of earlier versions (mkstemp ``.NAME.XXXXXXXX.tmp``, ``.learn_curve.csv.tmp``,
#: the staging folders ``.PREFIX-XXXXXXXX``): no live writer uses them any more
_LEGACY = re.compile(r"^\.(?:[^.].*\.(?:[a-z0-9_]{8}\.)?tmp|(?:ingest|retarget|segment)-[a-z0-9_]{8})$")
#: the row group length pq.write_table cuts a table into (parquet's DEFAULT_MAX_ROW_GROUP_LENGTH)
_ROW_GROUP = 1 << 20
_NO_SPACE = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EFBIG)


class NotRecorded(InputError):
    """A Parquet file with no mocap-ioc provenance: made by hand or by another tool."""


class ContractError(InputError):
    """A table does not follow its contract: the message names the table and the field."""


def params_sha256(params: dict) -> str:
    """Hash of the parameters' canonical JSON (sorted keys), so equal parameters hash equally."""
    return hashlib.sha256(json.dumps(params, sort_keys=True, default=str).encode()).hexdigest()


# -- contracts ----------------------------------------------------------------------------------------------


def load_contract(contract: str) -> dict | None:
    """The contract ``pipeline/schemas/<contract>.yaml`` as a dict, or None if there is none."""
    path = SCHEMAS_DIR / f"{contract}.yaml"
    if not path.exists():
        return None
    return yaml.safe_load(path.read_text())


def contract_version(contract: str) -> str:
    """The version of ``contract``, as its ``pipeline/schemas/<contract>.yaml`` states it."""
    spec = load_contract(contract)
    if spec is None or "version" not in spec:
        raise ContractError(f"{SCHEMAS_DIR / (contract + '.yaml')}: no contract {contract!r} with a version")
    return str(spec["version"])


def check_columns(table: pa.Table, contract: str, where: str) -> None:
    """Every field of the contract is a column of ``table`` with the contract's Arrow type; extra columns pass."""
    spec = load_contract(contract)
    if spec is None:
        raise ContractError(
            f"{where}: table {contract!r} has no contract ({SCHEMAS_DIR / (contract + '.yaml')} is missing)"
        )
    for field in spec.get("fields", []):
        name, expected = field["name"], field["type"]
        if name not in table.schema.names:
            raise ContractError(f"{where}: table {contract!r} lacks field {name!r} ({expected})")
        actual = str(table.schema.field(name).type)
        if actual != expected:
            raise ContractError(f"{where}: table {contract!r}, field {name!r}: type {actual}, contract says {expected}")


contract_check: Callable[[pa.Table, str, str], None] = check_columns


def _recorded(params: object) -> object:
    """``params`` without :data:`NOT_RECORDED`: where the tasks ran and the layout do not change a table."""
    return {k: v for k, v in params.items() if k not in NOT_RECORDED} if isinstance(params, dict) else params


def _version_key(version: object) -> tuple[int, ...] | None:
    try:
        return tuple(int(part) for part in str(version).split("."))
    except ValueError:
        return None


def read_as_current(table: pa.Table, contract: str, stored: object, where: str) -> pa.Table:
    """``table``, stored as version ``stored`` of ``contract``, in the contract's current version: a field added
    since (its ``since``) that has an ``absent`` value is filled with it; a table that cannot be read so (a newer
    version, or a field missing with no value for its absence) is a ContractError naming both versions."""
    spec = load_contract(contract) or {}
    current = str(spec.get("version"))
    if str(stored) == current:
        return table
    old, new = _version_key(stored), _version_key(current)
    if old is None or new is None or old > new:
        raise ContractError(
            f"{where}: table {contract!r} is version {stored}, this mocap-ioc reads version {current}: "
            "read it with the mocap-ioc that wrote it, or make it again"
        )
    for field in spec.get("fields", []):
        name, kind = field["name"], pa.type_for_alias(field["type"])
        if name in table.schema.names:
            continue
        since = _version_key(field.get("since", ""))
        if since is None or since <= old or "absent" not in field:
            raise ContractError(
                f"{where}: table {contract!r} is version {stored} and lacks field {name!r}, which version "
                f"{current} needs: make the table again with this mocap-ioc"
            )
        table = table.append_column(pa.field(name, kind), pa.array([field["absent"]] * table.num_rows, kind))
    return table


def _provenance(contract: str, version: str | None, params: dict, inputs: Iterable[str | os.PathLike]) -> bytes:
    inputs = list(inputs)
    params = _recorded(params)
    stated = contract_version(contract) if load_contract(contract) is not None else None
    if version is not None and stated is not None and str(version) != stated:
        raise ContractError(f"table {contract!r}: written as version {version}, its contract is version {stated}")
    if version is None and stated is None:
        raise ContractError(f"table {contract!r}: no contract in {SCHEMAS_DIR} and no version given")
    return json.dumps(
        {
            "contract": contract,
            "version": str(version if version is not None else stated),
            "params": params,
            "params_sha256": params_sha256(params),
            "inputs": input_hashes(inputs),
            "upstream": input_lineage(inputs),
            "package_version": pipeline.__version__,
        },
        default=str,
    ).encode()


def _arrow(table: pa.Table | pd.DataFrame) -> pa.Table:
    if isinstance(table, pd.DataFrame):
        table = pa.Table.from_pandas(table, preserve_index=False)
    # pandas 3 strings arrive as large_string; one string type keeps contracts and readers simple.
    return table.cast(
        pa.schema(
            [f.with_type(pa.string()) if f.type == pa.large_string() else f for f in table.schema],
            metadata=table.schema.metadata,
        )
    )


def _with_provenance(schema: pa.Schema, provenance: bytes) -> pa.Schema:
    metadata = dict(schema.metadata or {})
    metadata.pop(b"pandas", None)
    metadata[METADATA_KEY] = provenance
    return schema.with_metadata(metadata)


# -- writing ------------------------------------------------------------------------------------------------


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _file_mode() -> int:
    return 0o666 & ~_umask()


def _token() -> str:
    return secrets.token_hex(4)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def clean_stale(out_dir: str | os.PathLike, *, legacy: bool = True) -> list[str]:
    """Remove the staging folders and temp files that killed writers left in ``out_dir``; return their names.
    ``legacy``: also the unmarked names of earlier versions, which only a stage's own output folder may hold
    (in a folder of the user's, ``.notes.tmp`` is theirs)."""
    removed = []
    try:
        entries = list(os.scandir(out_dir))
    except OSError:
        return removed
    for entry in entries:
        match = _STAGING.match(entry.name) or _TEMP.match(entry.name)
        if match and _alive(int(match.group(1))):
            continue
        if not match and not (legacy and _LEGACY.match(entry.name)):
            continue
        if entry.is_dir(follow_symlinks=False):
            shutil.rmtree(entry.path, ignore_errors=True)
        else:
            Path(entry.path).unlink(missing_ok=True)
        removed.append(entry.name)
    return removed


def _output_error(exc: OSError, path: Path) -> InputError | None:
    """The user-facing error of a failed write, or None if it is not about the output's place."""
    if exc.errno in _NO_SPACE:
        return InputError(f"{path}: cannot write: {os.strerror(exc.errno)}")
    return None


def prepare_output_dir(out_dir: str | os.PathLike, *, legacy: bool = True) -> Path:
    """``out_dir``, created if needed, cleaned of a killed run's leftovers (``legacy`` as :func:`clean_stale`);
    one that cannot hold outputs is an InputError naming it."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"{out_dir}: output folder is an existing file")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        raise InputError(f"{out_dir}: cannot create output folder: a part of its path is a file") from exc
    except OSError as exc:
        raise InputError(f"{out_dir}: cannot create output folder: {exc.strerror or exc}") from exc
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise InputError(f"{out_dir}: output folder is not writable")
    clean_stale(out_dir, legacy=legacy)
    return out_dir


def check_output_dir(out_dir: str | os.PathLike) -> None:
    """Refuse, before a stage's work rather than after it, an output folder that :func:`prepare_output_dir`
    could not make or write (an existing file, a path through a file, no write permission); creates nothing,
    so a stage refused later for its inputs leaves no empty folder."""
    out_dir = Path(out_dir)
    if out_dir.exists():
        if not out_dir.is_dir():
            raise InputError(f"{out_dir}: output folder is an existing file")
        if not os.access(out_dir, os.W_OK | os.X_OK):
            raise InputError(f"{out_dir}: output folder is not writable")
        return
    for parent in out_dir.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(f"{out_dir}: cannot create output folder: a part of its path is a file")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise InputError(f"{out_dir}: cannot create output folder: {parent} is not writable")
            return


def _temp_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.pid{os.getpid()}.{_token()}.tmp")


@contextmanager
def _atomic(path: Path) -> Iterator[Path]:
    """A temp path next to ``path`` that replaces it when the block ends without an error."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temp_path(path)
    try:
        yield tmp
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _forget(path)


def write_table(
    table: pa.Table | pd.DataFrame,
    path: str | os.PathLike,
    *,
    contract: str,
    params: dict,
    inputs: Iterable[str | os.PathLike],
    version: str | None = None,
    group_by: str | None = None,
) -> Path:
    """Write ``table`` to ``path`` atomically with its provenance in the schema metadata; return the path.

    ``version`` defaults to the contract's; a table without a contract file needs one. ``group_by``: a column
    (a take) whose every run of equal values starts a row group (see :class:`_RowGroups`)."""
    path = Path(path)
    table = _arrow(table)
    contract_check(table, contract, str(path))
    table = table.replace_schema_metadata(
        _with_provenance(table.schema, _provenance(contract, version, params, inputs)).metadata
    )
    with _atomic(path) as tmp:
        if group_by is None or not table.num_rows:  # no rows: pq.write_table's empty row group either way
            pq.write_table(table, tmp)
        else:
            with pq.ParquetWriter(tmp, table.schema) as writer:
                groups = _RowGroups(writer, group_by)
                groups.add(table)
                groups.close()
    return path


class _RowGroups:
    """Rows given in order, written in row groups of at most 2^20 rows (pq.write_table's): cut across the rows
    as pq.write_table cuts them; or, with ``group_by`` (a take), also where its value changes, so a reader of
    one take (:func:`read_take`) decodes its own rows only, and a writer holds no more than a take's."""

    def __init__(self, writer: pq.ParquetWriter, group_by: str | None = None) -> None:
        self.writer, self.group_by = writer, group_by
        self.pending: list[pa.Table] = []
        self.rows, self.value = 0, None

    def add(self, part: pa.Table) -> None:
        if self.group_by is None:
            self._append(part)
            return
        column = part.column(self.group_by).to_numpy(zero_copy_only=False)
        starts = [0, *(np.flatnonzero(column[1:] != column[:-1]) + 1)] if len(column) else []
        for start, stop in zip(starts, [*starts[1:], len(column)]):
            if self.pending and column[start] != self.value:
                self._write(final=True)
            self.value = column[start]
            self._append(part.slice(start, stop - start))

    def close(self) -> None:
        self._write(final=True)

    def _append(self, part: pa.Table) -> None:
        self.pending.append(part)
        self.rows += part.num_rows
        if self.rows >= _ROW_GROUP:
            self._write(final=False)

    def _write(self, final: bool) -> None:  # whole row groups, as pq.write_table cuts them
        if not self.pending:  # the rows so far filled their row groups exactly
            return
        held = pa.concat_tables(self.pending)
        self.pending.clear()
        while held.num_rows >= _ROW_GROUP or (final and held.num_rows):
            self.writer.write_table(held.slice(0, _ROW_GROUP))
            held = held.slice(_ROW_GROUP)
        if held.num_rows:
            self.pending.append(held)
        self.rows = held.num_rows


def _write_file(obj: object, path: Path) -> None:
    if isinstance(obj, bytes):
        path.write_bytes(obj)
    elif isinstance(obj, str):
        path.write_text(obj)
    elif isinstance(obj, pd.DataFrame):  # a CSV for plotting tools
        obj.to_csv(path, index=False)
    else:
        with open(path, "w") as f:
            json.dump(obj, f, indent=2, default=str)
            f.write("\n")


def write_json_atomic(obj: object, path: str | os.PathLike) -> Path:
    """Write ``obj`` as indented JSON atomically; return the path."""
    path = Path(path)
    with _atomic(path) as tmp:
        _write_file(obj, tmp)
    return path


#: a table's partition: the name of its column, or each row's take (the rows stored whole, e.g. demos by reach)
PartitionBy = str | Sequence


class Publication:
    """The outputs of one stage run, staged until :func:`publishing` moves them all into place. ``partitioned``:
    the tables given a partition (``by``) are staged as datasets partitioned by take."""

    def __init__(self, staging: Path, out_dir: Path, params: dict, inputs: list, partitioned: bool = False) -> None:
        self.staging, self.out_dir, self.params, self.inputs = staging, out_dir, params, inputs
        self.partitioned = partitioned

    def table(
        self,
        contract: str,
        table: pa.Table | pd.DataFrame,
        *,
        version: str | None = None,
        by: PartitionBy | None = None,
        group_by: str | None = None,
    ) -> Path:
        """Stage ``table`` as ``<contract>.parquet``: one file (``group_by``: a row group per take, see
        :func:`write_table`); or, publishing ``partitioned`` with ``by`` given (a column, or each row's take), the
        dataset :meth:`dataset`. An empty table has no partition: one file."""
        if self.partitioned and by is not None and len(table):
            return self.dataset(contract, table, by=by, version=version)
        return write_table(
            table,
            self.staging / f"{contract}.parquet",
            contract=contract,
            version=version,
            params=self.params,
            inputs=self.inputs,
            group_by=group_by,
        )

    def dataset(
        self,
        contract: str,
        table: pa.Table | pd.DataFrame,
        *,
        by: PartitionBy = "take",
        digests: Mapping[str, str] | None = None,
        keep: Iterable[str] | None = None,
        version: str | None = None,
    ) -> Path:
        """Stage ``table`` as the dataset ``<contract>.parquet/``, one file per take (:func:`write_dataset`).
        ``keep``: the published partitions that stay as they are (see :func:`current_partitions`); publishing
        then replaces the partitions written here and removes every other. Without it the dataset is replaced
        whole. ``digests``: each partition's input digest, recorded for a later rerun's ``keep``."""
        if not len(table) and not keep:  # no take to partition by, none kept: one file
            return self.table(contract, table, version=version)
        column, values = (by, None) if isinstance(by, str) else ("take", by)
        path = write_dataset(
            table,
            self.staging / f"{contract}.parquet",
            contract=contract,
            by=column,
            values=values,
            digests=digests,
            params=self.params,
            inputs=self.inputs,
            version=version,
        )
        if keep is not None:
            (path / _KEEP).write_text(json.dumps(sorted(map(str, keep))))
        return path

    def file(self, name: str, obj: object) -> Path:
        """Stage a file: bytes or str as they are, a DataFrame as CSV, anything else as indented JSON."""
        path = self.staging / name
        _write_file(obj, path)
        return path

    @contextmanager
    def scratch(self) -> Iterator[Path]:
        """A new folder for the stage's working files (an array too large for memory, memory-mapped), never
        published: removed when the block ends, with the staging area if the run fails, and by the next run's
        :func:`clean_stale` if it is killed."""
        folder = Path(tempfile.mkdtemp(prefix="scratch.", dir=self.staging))
        try:
            yield folder
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    @contextmanager
    def stream(self, contract: str, schema: pa.Schema) -> Iterator[Callable[[pa.Table | pa.RecordBatch], None]]:
        """Stage ``<contract>.parquet`` written row group by row group: yields ``write(batch)``; the file is
        checked against its contract when the block ends."""
        path = self.staging / f"{contract}.parquet"
        schema = _with_provenance(schema, _provenance(contract, None, self.params, self.inputs))
        contract_check(schema.empty_table(), contract, str(self.out_dir / path.name))
        with pq.ParquetWriter(path, schema) as writer:

            def write(batch: pa.Table | pa.RecordBatch) -> None:
                table = pa.Table.from_batches([batch]) if isinstance(batch, pa.RecordBatch) else batch
                writer.write_table(table.cast(schema))

            yield write

    @contextmanager
    def parts(
        self,
        contract: str,
        empty: pa.Table | pd.DataFrame,
        *,
        by: str | None = None,
        digests: Mapping[str, str] | None = None,
        keep: Iterable[str] | None = None,
        group_by: str | None = None,
    ) -> Iterator[Callable[[pa.Table | pd.DataFrame], None]]:
        """Stage ``<contract>.parquet`` from its rows in parts, given in the table's order (a take's rows after
        another's): yields ``add(part)``, each part checked against the contract as it comes. One file: the
        bytes :meth:`table` writes of the parts' concatenation (with the same ``group_by``), each row group
        written whole once its rows are in, so no more than a row group's rows are held here: up to 2^20 rows
        across takes, or with ``group_by`` a take's (at most 2^20). Partitioned (publishing ``partitioned`` with
        ``by``, or ``digests`` or ``keep`` given: :meth:`dataset`): each part's takes are written as it comes,
        the files :meth:`dataset` writes. ``empty``: the table staged if no part has rows."""
        path = self.staging / f"{contract}.parquet"
        where = str(self.out_dir / path.name)
        as_dataset = (self.partitioned and by is not None) or digests is not None or keep is not None
        provenance = _provenance(contract, None, self.params, self.inputs)
        state: dict = {"writer": None, "groups": None, "rows": 0}

        def add(part: pa.Table | pd.DataFrame) -> None:
            if not len(part):
                return
            part = _arrow(part)
            contract_check(part, contract, where)
            state["rows"] += part.num_rows
            if as_dataset:
                write_dataset(
                    part, path, contract=contract, by=by or "take", digests=digests, params=self.params,
                    inputs=self.inputs,
                )  # fmt: skip
                return
            if state["writer"] is None:  # the first part's columns and types are the file's
                schema = _with_provenance(part.schema, provenance)
                state["schema"], state["writer"] = schema, pq.ParquetWriter(path, schema)
                state["groups"] = _RowGroups(state["writer"], group_by)
            try:
                part = part.cast(state["schema"])
            except (pa.ArrowException, ValueError) as exc:
                raise ContractError(
                    f"{where}: table {contract!r}: a part's columns {part.schema.names} or their types are not the "
                    f"first part's ({exc})"
                ) from exc
            state["groups"].add(part)

        try:
            yield add
            if state["writer"] is not None:
                state["groups"].close()
        finally:
            if state["writer"] is not None:
                state["writer"].close()
        if not state["rows"] and not keep:  # no take to partition by, none kept: one file
            self.table(contract, empty, group_by=group_by)
        elif as_dataset:
            path.mkdir(exist_ok=True)
            if keep is not None:
                (path / _KEEP).write_text(json.dumps(sorted(map(str, keep))))

    @contextmanager
    def stream_dataset(
        self,
        contract: str,
        schema: pa.Schema,
        *,
        by: str = "take",
        digests: Mapping[str, str] | None = None,
        keep: Iterable[str] | None = None,
    ) -> Iterator[Callable[[pa.Table | pa.RecordBatch], None]]:
        """Stage the dataset ``<contract>.parquet/`` (as :meth:`dataset`, ``by`` a column) written batch by
        batch: yields ``write(batch)``; each batch's rows go to the file of their ``by`` value, so no more than
        one batch is held here."""
        path = self.staging / f"{contract}.parquet"
        contract_check(schema.empty_table(), contract, str(self.out_dir / path.name))
        if by not in schema.names:
            raise ContractError(f"{path}: table {contract!r} has no partition column {by!r}")
        stored = pa.schema([f for f in schema if f.name != by])
        base = _provenance(contract, None, self.params, self.inputs)
        writers: dict = {}

        def writer(value) -> pq.ParquetWriter:
            if value not in writers:
                meta = _partition_provenance(base, by, value, schema.get_field_index(by), digests)
                folder = path / _partition_dir(by, value)
                folder.mkdir(parents=True, exist_ok=True)
                writers[value] = pq.ParquetWriter(folder / _PART_FILE, _with_provenance(stored, meta))
            return writers[value]

        def write(batch: pa.Table | pa.RecordBatch) -> None:
            table = pa.Table.from_batches([batch]) if isinstance(batch, pa.RecordBatch) else batch
            table = table.cast(schema)
            column = table.column(by)
            for value in dict.fromkeys(column.to_pylist()):  # in order of appearance
                part = table.filter(pa.compute.equal(column, value)).drop_columns([by])
                writer(value).write_table(part.cast(writer(value).schema))

        try:
            path.mkdir(exist_ok=True)
            if keep is not None:
                (path / _KEEP).write_text(json.dumps(sorted(map(str, keep))))
            yield write
        finally:
            for w in writers.values():
                w.close()


@contextmanager
def _staged(out_dir: str | os.PathLike, legacy: bool = True) -> Iterator[tuple[Path, Path]]:
    """``out_dir`` (created if needed) and a staging folder inside it, for the block to fill and move from;
    the staging folder is removed when the block ends, and ``out_dir`` too if it was created and the block
    failed. An OSError about the output's place is an InputError naming it."""
    # a stage that streams its outputs opens this before it has read its inputs: a run that fails must not leave
    # behind a folder that was not there, so that "nothing written" stays true
    created = not Path(out_dir).exists()
    out_dir = prepare_output_dir(out_dir, legacy=legacy)
    staging = out_dir / f".publish.pid{os.getpid()}.{_token()}"
    published = False
    try:
        try:
            staging.mkdir()
            yield out_dir, staging
            published = True
        except OSError as exc:
            error = _output_error(exc, out_dir)
            if error is None:
                raise
            raise error from exc
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if created and not published:
            with contextlib.suppress(OSError):
                out_dir.rmdir()


def _set_modes(staging: Path) -> None:
    """The umask's modes on everything staged (a writer's temp file may be private)."""
    mode = _file_mode()
    for src in sorted(staging.iterdir()):
        if src.is_dir():
            for part in src.rglob("*"):
                os.chmod(part, mode | (0o111 & ~_umask()) if part.is_dir() else mode)
            os.chmod(src, mode | (0o111 & ~_umask()))
        else:
            os.chmod(src, mode)


@contextmanager
def publishing(
    out_dir: str | os.PathLike, params: dict, inputs: Iterable[str | os.PathLike], *, partitioned: bool = False
) -> Iterator[Publication]:
    """Stage a stage's outputs (``pub.table``, ``pub.file``, ``pub.stream``, ``pub.parts``) and move them into
    ``out_dir`` together when the block ends without an error; otherwise drop them, leaving every earlier output.
    ``partitioned``: the tables staged with a partition (``by``) become datasets partitioned by take."""
    inputs = list(inputs)
    with _staged(out_dir) as (out_dir, staging):
        yield Publication(staging, out_dir, params, inputs, partitioned)
        _set_modes(staging)
        for src in sorted(staging.iterdir()):
            if src.is_dir():
                _move_dataset(src, out_dir / src.name, staging)
            else:
                if (out_dir / src.name).is_dir():  # a dataset folder becomes one file again
                    os.replace(out_dir / src.name, staging / f"old.{src.name}")
                os.replace(src, out_dir / src.name)
            _forget(out_dir / src.name)


@contextmanager
def publishing_files(out_dir: str | os.PathLike, *, own: bool = True) -> Iterator[Path]:
    """A staging folder for files that are not tables (an import's MCAP logs), written there by their own
    writer; when the block ends without an error they are moved into ``out_dir`` at the same relative paths,
    its sub-folders merged (a file of the same name replaced, the others kept); otherwise dropped, leaving
    ``out_dir`` as it was (or absent, if it was). ``own``: ``out_dir`` holds only this program's outputs; a
    folder of the user's (a single log's) is cleaned of this program's pid-marked leftovers only."""
    with _staged(out_dir, legacy=own) as (out_dir, staging):
        yield staging
        _set_modes(staging)
        moves = [(src, out_dir / src.relative_to(staging)) for src in sorted(staging.rglob("*")) if not src.is_dir()]
        for _, dst in moves:  # refused before anything moves, so that a refusal leaves out_dir as it was
            if dst.is_dir():
                raise InputError(f"{dst}: is a folder, cannot be replaced by a file")
            for parent in dst.relative_to(out_dir).parents:
                if (out_dir / parent).exists() and not (out_dir / parent).is_dir():
                    raise InputError(f"{dst}: cannot write: {out_dir / parent} is a file")
        for src, dst in moves:
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)


def publish(
    out_dir: str | os.PathLike,
    tables: Mapping[str, pa.Table | pd.DataFrame],
    files: Mapping[str, object] | None = None,
    *,
    params: dict,
    inputs: Iterable[str | os.PathLike],
    partitioned: bool = False,
    by: Mapping[str, PartitionBy] | None = None,
    group_by: Mapping[str, str] | None = None,
) -> list[Path]:
    """Write ``tables`` (contract → table, as ``<contract>.parquet``) and ``files`` (name → content, see
    :meth:`Publication.file`) into ``out_dir``, all or nothing; return the published paths. ``partitioned``:
    the tables named in ``by`` (contract → its take column, or each row's take) as datasets partitioned by take.
    ``group_by``: the one-file tables (contract → a take column) written a row group per take."""
    with publishing(out_dir, params, inputs, partitioned=partitioned) as pub:
        names = [
            pub.table(contract, table, by=(by or {}).get(contract), group_by=(group_by or {}).get(contract)).name
            for contract, table in tables.items()
        ]
        names += [pub.file(name, obj).name for name, obj in (files or {}).items()]
    return [Path(out_dir) / name for name in names]


# -- partitioned datasets ---------------------------------------------------------------------------------
#
# A table too large for one file (a study's features) is a Parquet dataset in hive layout: the folder
# ``<contract>.parquet/`` holds ``<by>=<value>/part.parquet`` per value of the partition (a take), the value
# URI-quoted. Each file is a table of its own: checked against the contract with its partition column put back,
# and carrying its provenance (with ``"partition": {by: value}`` and the column's index). A partition column
# of the table is not stored in the files; the reader puts it back where it was, with the contract's type. A
# table without a take column (demos, contexts, evaluate's tables) is partitioned by each row's take, given
# beside it, and its files hold the rows whole (``"partition_index": null``). A dataset reads back take by
# take in sorted order: a stage's single file, sorted by take as the stages sort them, reads the same.
#
# Rerunning some takes: a partition written with ``digests`` also records the digest of the input rows it was
# made from (``partition_inputs``, :func:`partition_digests`) and of the package's code (``code_sha256``). A
# rerun asks :func:`current_partitions` which published partitions it would write again as they are, computes
# only the others, and publishes them with ``keep``: those stay byte for byte, the rest is replaced or removed.

_PART_FILE = "part.parquet"
#: a file in a staged dataset: the published partitions that publishing keeps (JSON list of values)
_KEEP = ".keep.json"


def _partition_dir(by: str, value: str) -> str:
    return f"{by}={quote(str(value), safe='')}"


def _partitions(path: Path) -> list[tuple[str, str, Path]]:
    """(column, value, file) of each partition of the dataset ``path``, in sorted value order."""
    out = []
    for entry in sorted(path.iterdir()):
        by, sep, raw = entry.name.partition("=")
        if not sep or not entry.is_dir():
            continue
        out.append((by, unquote(raw), entry / _PART_FILE))
    return sorted(out, key=lambda p: p[1])


def is_dataset(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a partitioned dataset folder written by :func:`write_dataset`."""
    path = Path(path)
    return path.is_dir() and any(True for _ in _partitions(path))


@functools.cache
def code_sha256() -> str:
    """The hash of the package's code and contracts (``pipeline/**/*.py``, ``*.yaml``): a partition made by
    other code is not current, whatever its inputs."""
    root = Path(pipeline.__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".yaml") and "__pycache__" not in p.parts):
        h.update(f"{path.relative_to(root)}\n".encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _partition_provenance(
    base: bytes, by: str, value: str, index: int | None, digests: Mapping[str, str] | None
) -> bytes:
    """A partition's provenance: the dataset's (``base``, :func:`_provenance`, made once: it loads the
    contract) with the partition's value, its column's index, and its input digest."""
    meta = json.loads(base)
    meta["partition"], meta["partition_index"] = {by: value}, index
    if digests is not None:
        meta["partition_inputs"], meta["code_sha256"] = digests.get(str(value)), code_sha256()
    return json.dumps(meta, default=str).encode()


def write_dataset(
    table: pa.Table | pd.DataFrame,
    path: str | os.PathLike,
    *,
    contract: str,
    params: dict,
    inputs: Iterable[str | os.PathLike],
    by: str = "take",
    values: Sequence | None = None,
    digests: Mapping[str, str] | None = None,
    version: str | None = None,
) -> Path:
    """Write ``table`` as the hive-partitioned dataset folder ``path``: one file per value of its column ``by``,
    or with ``values`` (each row's value) one per value, the rows whole. Each partition is checked against
    ``contract`` and carries its provenance (``digests``: value → digest of its inputs). Return ``path``.
    Written in place: stage it (:meth:`Publication.dataset`) for all-or-nothing."""
    path = Path(path)
    table = _arrow(table)
    if table.num_rows:  # no rows, no file to check (a rerun that keeps every take stages none)
        contract_check(table, contract, str(path))
    if values is None:
        if by not in table.schema.names:
            raise ContractError(f"{path}: table {contract!r} has no partition column {by!r}")
        column, index = table.column(by), table.schema.get_field_index(by)
    else:
        column, index = pa.array(np.asarray(values).astype(str), pa.string()), None
        if len(column) != table.num_rows:
            raise ValueError(f"{path}: {len(column)} partition values for {table.num_rows} rows")
    base = _provenance(contract, version, params, list(inputs))
    path.mkdir(parents=True, exist_ok=True)
    for value in sorted(set(column.to_pylist()), key=str):
        part = table.filter(pa.compute.equal(column, value))
        if index is not None:
            part = part.drop_columns([by])
        meta = _partition_provenance(base, by, value, index, digests)
        part = part.replace_schema_metadata(_with_provenance(part.schema, meta).metadata)
        folder = path / _partition_dir(by, value)
        folder.mkdir(exist_ok=True)
        with _atomic(folder / _PART_FILE) as tmp:
            pq.write_table(part, tmp)
    return path


def partition_digests(table: pa.Table | pd.DataFrame, values: Sequence) -> dict[str, str]:
    """Per value of ``values`` (each row's take), the digest of the table's rows of that value: their contents
    and columns, whatever the layout or the file they were read from."""
    frame = table.to_pandas() if isinstance(table, pa.Table) else table
    values = np.asarray(values).astype(str)
    if len(values) != len(frame):
        raise ValueError(f"{len(values)} partition values for {len(frame)} rows")
    header = json.dumps([[str(c), str(t)] for c, t in frame.dtypes.items()]).encode()
    rows = pd.util.hash_pandas_object(frame, index=False).to_numpy() if len(frame) else np.zeros(0, np.uint64)
    order = np.argsort(values, kind="stable")
    keys, starts = np.unique(values[order], return_index=True)
    ends = [*starts[1:], len(order)]
    return {
        str(k): hashlib.sha256(header + rows[order[s:e]].tobytes()).hexdigest() for k, s, e in zip(keys, starts, ends)
    }


def combine_digests(*digests: Mapping[str, str], shared: str = "") -> dict[str, str]:
    """One digest per take of several inputs' :func:`partition_digests` (a take missing from one input has
    none there) and ``shared``, what every take depends on (a manifest's hash, the subjects' specs)."""
    takes = sorted(set().union(*digests))
    return {
        t: hashlib.sha256("\n".join([shared, *(d.get(t, "") for d in digests)]).encode()).hexdigest() for t in takes
    }


def current_partitions(
    path: str | os.PathLike, contract: str, params: dict, digests: Mapping[str, str], version: str | None = None
) -> set[str]:
    """The partitions of the published dataset ``path`` that a run with ``params`` would write again as they
    are: of ``contract``'s version, this code (:func:`code_sha256`), these parameters (less
    :data:`NOT_RECORDED`), and input rows of digest ``digests[value]``. None for a single file or no table."""
    path = Path(path)
    if not is_dataset(path):
        return set()
    version = str(version) if version is not None else contract_version(contract)
    wanted = params_sha256(_recorded(params))
    current = set()
    for _, value, file in _partitions(path):
        try:
            meta = table_metadata(file)
        except InputError:  # a damaged partition is made again
            continue
        if (
            meta.get("contract") == contract
            and str(meta.get("version")) == version
            and meta.get("params_sha256") == wanted
            and meta.get("code_sha256") == code_sha256()
            and value in digests
            and meta.get("partition_inputs") == digests[value]
        ):
            current.add(value)
    return current


def _move_dataset(src: Path, dst: Path, staging: Path) -> None:
    """Publish the staged dataset ``src`` at ``dst``: whole, or (``_KEEP``) partition by partition, keeping the
    published partitions it names and removing the others it does not write."""
    keep_file = src / _KEEP
    keep = set(json.loads(keep_file.read_text())) if keep_file.exists() else None
    keep_file.unlink(missing_ok=True)
    if dst.is_dir() and keep is not None:
        staged = {p.name for p in src.iterdir() if p.is_dir()}
        for _, value, file in _partitions(dst):
            if value not in keep and file.parent.name not in staged:  # a take no longer in the inputs
                os.replace(file.parent, staging / f"old.{dst.name}.{file.parent.name}")
        for part in sorted(p for p in src.iterdir() if p.is_dir()):
            old = dst / part.name
            if old.exists():  # moved aside into the staging folder, removed with it
                os.replace(old, staging / f"old.{dst.name}.{part.name}")
            os.replace(part, old)
        return
    if dst.is_dir():
        os.replace(dst, staging / f"old.{dst.name}")
    elif dst.exists():
        dst.unlink()
    os.replace(src, dst)


def _partition_column(table: pa.Table, by: str, value: str, meta: dict, kind: pa.DataType) -> pa.Table:
    """A partition's table with its partition column put back where it was written (if it was a column)."""
    index = meta.get("partition_index", table.num_columns)
    if index is None:  # partitioned by each row's take: the rows are stored whole
        return table
    at = min(int(index), table.num_columns)
    return table.add_column(at, pa.field(by, kind), pa.array([value] * table.num_rows, pa.string()).cast(kind))


def _field_types(contract: str | None) -> dict[str, str]:
    return {f["name"]: f["type"] for f in (load_contract(contract) or {}).get("fields", [])} if contract else {}


def _read_dataset(path: Path, contract: str | None, partitions: Iterable[str] | None) -> pa.Table:
    """The dataset ``path`` as one table, its partition column back with the contract's type (string
    otherwise); only the values ``partitions`` if given. Every file is checked as a table of its own."""
    parts = _partitions(path)
    wanted = None if partitions is None else {str(v) for v in partitions}
    field_types = _field_types(contract)
    tables, digests, lineage = [], [], {}
    for by, value, file in parts:
        if wanted is not None and value not in wanted:
            continue
        table = _parquet(file)
        lineage = {**_lineage(table.schema), **lineage}
        digests.append(f"{file.relative_to(path)}:{read_sha256(file)}")  # as file_sha256 hashes a folder
        meta = _metadata_of(table.schema, file)
        table = _partition_column(table, by, value, meta, pa.type_for_alias(field_types.get(by, "string")))
        if contract is not None:
            stored = meta["contract"]
            if stored != contract:
                raise ContractError(f"{file}: holds table {stored!r}, expected {contract!r}")
            table = read_as_current(table, contract, meta.get("version"), str(file))
            contract_check(table, contract, str(file))
        tables.append(table)
    record_read(path, hashlib.sha256("\n".join(digests).encode()).hexdigest(), lineage)
    if not tables:
        raise InputError(
            f"{path}: no partition {sorted(wanted)[:3]} in the dataset" if wanted else f"{path}: empty dataset"
        )
    schema = tables[0].schema
    # one column order and one metadata (the first partition's)
    return pa.concat_tables([t.select(schema.names).replace_schema_metadata(schema.metadata) for t in tables])


def dataset_partitions(path: str | os.PathLike) -> list[str]:
    """The partition values of the dataset ``path`` (sorted), e.g. its takes."""
    return [value for _, value, _ in _partitions(Path(path))]


def scan_table(path: str | os.PathLike, *, filters: list | None = None) -> pa.Table:
    """A stored table, one file or a dataset, or only its rows that ``filters`` select (pyarrow's form, on
    stored columns; row groups that cannot match are not read): as a viewer reads, without provenance."""
    path = Path(path)
    try:
        if not is_dataset(path):
            return pq.read_table(path, filters=filters)
        tables = []
        for by, value, file in _partitions(path):
            table = pq.read_table(file, filters=filters)
            meta = _metadata_of(table.schema, file)
            kind = pa.type_for_alias(_field_types(meta["contract"]).get(by, "string"))
            tables.append(_partition_column(table, by, value, meta, kind))
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc
    schema = tables[0].schema
    return pa.concat_tables([t.select(schema.names).replace_schema_metadata(schema.metadata) for t in tables])


def table_schema(path: str | os.PathLike) -> pa.Schema:
    """The schema of a stored table, one file or a dataset (with its partition column where it reads back)."""
    path = Path(path)
    try:
        if not is_dataset(path):
            return pq.read_schema(path)
        by, value, file = _partitions(path)[0]
        schema = pq.read_schema(file)
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: cannot read Parquet schema: {exc}") from exc
    meta = _metadata_of(schema, file)
    kind = pa.type_for_alias(_field_types(meta["contract"]).get(by, "string"))
    return _partition_column(schema.empty_table(), by, value, meta, kind).schema


def table_rows(path: str | os.PathLike) -> int:
    """The number of rows of a stored table, one file or a dataset, from the files' footers."""
    path = Path(path)
    files = [file for _, _, file in _partitions(path)] if is_dataset(path) else [path]
    try:
        return sum(pq.ParquetFile(f).metadata.num_rows for f in files)
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc


# -- reading ------------------------------------------------------------------------------------------------


def _parquet(path: str | os.PathLike) -> pa.Table:
    """The table in ``path``, parsed from the very bytes that are hashed (mapped, not copied: tables are large)."""
    try:
        with open(path, "rb"):  # the OS's own message for a missing or unreadable file
            pass
        with pa.memory_map(str(path)) as source:
            data = source.read_buffer()
    except OSError as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc.strerror or exc}") from exc
    digest = hashlib.sha256(data).hexdigest()
    record_read(path, digest)
    try:
        table = pq.read_table(pa.BufferReader(data))
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc
    record_read(path, digest, _lineage(table.schema))
    return table


def _lineage(schema: pa.Schema) -> dict[str, str]:
    """What a table descends from (path → sha256): its recorded inputs, then their upstream; none when the
    table carries no readable provenance (that is reported where the provenance is needed)."""
    try:
        meta = json.loads((schema.metadata or {})[METADATA_KEY])
        inputs, upstream = meta.get("inputs") or {}, meta.get("upstream") or {}
        return {str(k): str(v) for k, v in {**upstream, **inputs}.items()}
    except (KeyError, TypeError, AttributeError, json.JSONDecodeError, UnicodeDecodeError):
        return {}


def _metadata_of(schema: pa.Schema, path: str | os.PathLike) -> dict:
    raw = (schema.metadata or {}).get(METADATA_KEY)
    if raw is None:
        raise NotRecorded(f"{path}: not a mocap-ioc table (no {METADATA_KEY.decode()!r} schema metadata)")
    try:
        meta = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: damaged {METADATA_KEY.decode()!r} schema metadata ({exc})") from exc
    if not isinstance(meta, dict) or "contract" not in meta:
        raise InputError(f"{path}: {METADATA_KEY.decode()!r} schema metadata names no contract")
    return meta


def table_metadata(path: str | os.PathLike) -> dict:
    """The provenance record of a stored table (contract, version, params, hashes, package version); of a
    dataset, its first partition's, with ``"partitions"``: value → that partition's record."""
    if is_dataset(path):
        records = {value: table_metadata(file) for _, value, file in _partitions(Path(path))}
        return {**next(iter(records.values())), "partitions": records}
    try:
        schema = pq.read_schema(path)
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc
    return _metadata_of(schema, path)


def read_table(
    path: str | os.PathLike, contract: str | None = None, *, partitions: Iterable[str] | None = None
) -> pa.Table:
    """Read a stored table, a single file or a partitioned dataset folder (:func:`write_dataset`; only its
    ``partitions`` if given), hashing the bytes read (see :func:`read_sha256`); with ``contract``, refuse a
    table of another contract or one that breaks it, and read one of an earlier version of the contract as
    the current version (:func:`read_as_current`)."""
    if is_dataset(path):
        return _read_dataset(Path(path), contract, partitions)
    if Path(path).is_dir():
        raise InputError(f"{path}: is a folder, expected a Parquet table")
    table = _parquet(path)
    if contract is not None:
        meta = _metadata_of(table.schema, path)
        if meta["contract"] != contract:
            raise ContractError(f"{path}: holds table {meta['contract']!r}, expected {contract!r}")
        table = read_as_current(table, contract, meta.get("version"), str(path))
        contract_check(table, contract, str(path))
    return table


# -- one take at a time -------------------------------------------------------------------------------------
#
# A stage whose tasks each need one take's rows (retarget's markers) notes the whole table as read once, in the
# process that publishes (:func:`record_table`: the same hash and lineage as :func:`read_table`, streamed, no
# row loaded), lists its takes (:func:`column_values`), and lets each task read its own take (:func:`read_take`):
# one partition file, or the row groups of the one file that hold the take.


def record_table(path: str | os.PathLike) -> None:
    """Note the stored table ``path`` (a file or a dataset) as read by this process, with the hash and lineage
    :func:`read_table` would record, without reading its rows (the files are hashed in blocks)."""
    path = Path(path)
    if not is_dataset(path):
        digest = file_sha256(path)
        try:
            schema = pq.read_schema(path)
        except (pa.ArrowException, OSError) as exc:
            raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc
        record_read(path, digest, _lineage(schema))
        return
    digests, lineage = [], {}
    for _, _, file in _partitions(path):
        record_table(file)
        lineage = {**_lineage(pq.read_schema(file)), **lineage}
        digests.append(f"{file.relative_to(path)}:{read_sha256(file)}")
    record_read(path, hashlib.sha256("\n".join(digests).encode()).hexdigest(), lineage)


def column_values(path: str | os.PathLike, column: str = "take") -> list:
    """The distinct values of ``column`` in the stored table ``path``, sorted: of a dataset's partition column,
    its partitions; otherwise read one row group of one file at a time, so no more is held than a row group's
    column and the values."""
    path = Path(path)
    parts = _partitions(path) if is_dataset(path) else []
    if parts and parts[0][0] == column:
        return [value for _, value, _ in parts]
    values: set = set()
    try:
        for file in [f for _, _, f in parts] or [path]:
            reader = pq.ParquetFile(file)
            if column not in reader.schema_arrow.names:
                raise ContractError(f"{file}: table has no column {column!r}")
            for group in range(reader.num_row_groups):
                values.update(
                    pa.compute.unique(reader.read_row_group(group, columns=[column]).column(column)).to_pylist()
                )
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc
    return sorted(values)


def _rows_of(path: Path, by: str, value: str) -> pa.Table:
    """The rows of ``file`` whose ``by`` is ``value``: the row groups whose statistics may hold it, read in
    batches, each filtered as it comes (a whole row group decoded at once is the size of many takes), from a
    buffered stream rather than whole column chunks (bench_memory_by_take.py)."""
    file = pq.ParquetFile(path, buffer_size=1 << 20, pre_buffer=False)
    index = file.schema_arrow.get_field_index(by)
    if index < 0:
        raise ContractError(f"{path}: table has no column {by!r}")
    groups = []
    for group in range(file.num_row_groups):
        stats = file.metadata.row_group(group).column(index).statistics
        if stats is None or not stats.has_min_max or stats.min <= value <= stats.max:
            groups.append(group)
    batches = [
        batch.filter(pa.compute.equal(batch.column(by), value))
        for batch in file.iter_batches(batch_size=1 << 14, row_groups=groups)
    ]
    return pa.Table.from_batches(batches, schema=file.schema_arrow)


def read_take(path: str | os.PathLike, take: str, contract: str | None = None, *, by: str = "take") -> pa.Table:
    """The rows of ``path`` (a file or a dataset) whose ``by`` is ``take``, in the order :func:`read_table` reads
    them, checked as it checks them (none: an empty table of its columns). Not hashed: the process that records
    the provenance notes the whole table once (:func:`record_table`)."""
    path = Path(path)
    try:
        if is_dataset(path):
            parts = [(b, v, f) for b, v, f in _partitions(path) if v == str(take)]
            if not parts:
                table, meta = table_schema(path).empty_table(), table_metadata(path)
            else:
                column, value, file = parts[0]
                table = pq.read_table(file)
                meta = _metadata_of(table.schema, file)
                kind = pa.type_for_alias(_field_types(meta["contract"]).get(column, "string"))
                table = _partition_column(table, column, value, meta, kind)
        else:
            table, meta = _rows_of(path, by, str(take)), None  # a file's provenance is needed for a contract only
    except (pa.ArrowException, OSError) as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc
    if contract is not None:
        meta = meta or _metadata_of(table.schema, path)
        if meta["contract"] != contract:
            raise ContractError(f"{path}: holds table {meta['contract']!r}, expected {contract!r}")
        table = read_as_current(table, contract, meta.get("version"), str(path))
        contract_check(table, contract, str(path))
    return table
