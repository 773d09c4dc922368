"""The Parquet store every stage reads and writes.

Each table carries, in its Arrow schema metadata under the key ``mocap_ioc``, a JSON object::

    {"contract": "markers", "version": "1", "params": {...}, "params_sha256": "...",
     "inputs": {"<path>": "<sha256 of the file>"}, "package_version": "0.1.0"}

Writes are atomic (a temp file in the target directory, then ``os.replace``). Read tables through pyarrow:
pandas' ``read_parquet`` drops field metadata.

Contracts: if ``schemas/<contract>.yaml`` exists, a table is checked against it when written and when read
with ``contract=``; the check is :data:`contract_check`, a replaceable function ``(table, contract, where)``.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

import pipeline
from pipeline.errors import InputError

METADATA_KEY = b"mocap_ioc"
SCHEMAS_DIR = Path(__file__).resolve().parents[2] / "schemas"


class ContractError(InputError):
    """A table does not follow its contract: the message names the table and the field."""


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def params_sha256(params: dict) -> str:
    """Hash of the parameters' canonical JSON (sorted keys), so equal parameters hash equally."""
    return hashlib.sha256(json.dumps(params, sort_keys=True, default=str).encode()).hexdigest()


def load_contract(contract: str) -> dict | None:
    """The contract ``schemas/<contract>.yaml`` as a dict, or None if there is none."""
    path = SCHEMAS_DIR / f"{contract}.yaml"
    if not path.exists():
        return None
    return yaml.safe_load(path.read_text())


def check_columns(table: pa.Table, contract: str, where: str) -> None:
    """Every field of the contract is a column of ``table`` with the contract's Arrow type; extra columns pass."""
    spec = load_contract(contract)
    if spec is None:
        return
    for field in spec.get("fields", []):
        name, expected = field["name"], field["type"]
        if name not in table.schema.names:
            raise ContractError(f"{where}: table {contract!r} lacks field {name!r} ({expected})")
        actual = str(table.schema.field(name).type)
        if actual != expected:
            raise ContractError(f"{where}: table {contract!r}, field {name!r}: type {actual}, contract says {expected}")


contract_check: Callable[[pa.Table, str, str], None] = check_columns


def _atomic_target(path: Path) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    return tmp


def write_table(
    table: pa.Table | pd.DataFrame,
    path: str | os.PathLike,
    *,
    contract: str,
    version: str,
    params: dict,
    inputs: Iterable[str | os.PathLike],
) -> Path:
    """Write ``table`` to ``path`` atomically with its provenance in the schema metadata; return the path."""
    path = Path(path)
    if isinstance(table, pd.DataFrame):
        table = pa.Table.from_pandas(table, preserve_index=False)
    # pandas 3 strings arrive as large_string; one string type keeps contracts and readers simple.
    table = table.cast(pa.schema([f.with_type(pa.string()) if f.type == pa.large_string() else f
                                  for f in table.schema], metadata=table.schema.metadata))
    contract_check(table, contract, str(path))
    provenance = {
        "contract": contract,
        "version": str(version),
        "params": params,
        "params_sha256": params_sha256(params),
        "inputs": {str(p): file_sha256(p) for p in inputs},
        "package_version": pipeline.__version__,
    }
    metadata = dict(table.schema.metadata or {})
    metadata.pop(b"pandas", None)
    metadata[METADATA_KEY] = json.dumps(provenance, default=str).encode()
    table = table.replace_schema_metadata(metadata)
    tmp = _atomic_target(path)
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def table_metadata(path: str | os.PathLike) -> dict:
    """The provenance record of a stored table (contract, version, params, hashes, package version)."""
    schema = pq.read_schema(path)
    raw = (schema.metadata or {}).get(METADATA_KEY)
    if raw is None:
        raise InputError(f"{path}: not a mocap-ioc table (no {METADATA_KEY.decode()!r} schema metadata)")
    return json.loads(raw)


def read_table(path: str | os.PathLike, contract: str | None = None) -> pa.Table:
    """Read a stored table; with ``contract``, refuse a table of another contract or one that breaks it."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowInvalid) as exc:
        raise InputError(f"{path}: cannot read Parquet table: {exc}") from exc
    if contract is not None:
        stored = table_metadata(path)["contract"]
        if stored != contract:
            raise ContractError(f"{path}: holds table {stored!r}, expected {contract!r}")
        contract_check(table, contract, str(path))
    return table


def write_json_atomic(obj: object, path: str | os.PathLike) -> Path:
    """Write ``obj`` as indented JSON atomically; return the path."""
    path = Path(path)
    tmp = _atomic_target(path)
    try:
        with open(tmp, "w") as f:
            json.dump(obj, f, indent=2, default=str)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def published_together(out_dir: str | os.PathLike, prefix: str) -> Iterator[Path]:
    """A staging folder inside ``out_dir``: what is written there replaces its namesakes in ``out_dir``
    when the block ends without an error, and is dropped otherwise, so a failed stage leaves every
    earlier output in place (each file moves by an atomic rename)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out_dir, prefix=f".{prefix}-"))
    try:
        yield staging
        for src in sorted(staging.iterdir()):
            os.replace(src, out_dir / src.name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
