"""Unreadable inputs and unusable outputs are exit 2 with a one-line message naming the file, never a traceback."""

from __future__ import annotations

import errno
import os

import pandas as pd
import pytest

from pipeline.cli import main
from pipeline.errors import InputError, as_input_error


def _segment_dir(tmp_path):
    d = tmp_path / "segment"
    d.mkdir()
    for name in ("demos", "contexts"):
        pd.DataFrame({"a": [1]}).to_parquet(d / f"{name}.parquet")
    return d


def _exit_and_err(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


def test_binary_params_file(tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_bytes(b"\x00\x01\xffPNG")
    code, err = _exit_and_err(
        capsys, ["sample", str(_segment_dir(tmp_path)), "-o", str(tmp_path / "o"), "--params", str(params)]
    )
    assert code == 2 and f"{params}: not a text parameters file (byte 2 is not UTF-8)" in err


def test_params_given_a_folder(tmp_path, capsys):
    code, err = _exit_and_err(
        capsys, ["sample", str(_segment_dir(tmp_path)), "-o", str(tmp_path / "o"), "--params", str(tmp_path)]
    )
    assert code == 2 and f"{tmp_path}: is a folder, expected a parameters file" in err


def test_params_without_read_permission(tmp_path, capsys, monkeypatch):
    params = tmp_path / "params.yaml"
    params.write_text("sample: {}\n")
    params.chmod(0)
    if os.geteuid() == 0:  # root reads anything: the refusal is simulated
        real = type(params).read_bytes

        def refused(self):
            if self == params:
                raise PermissionError(errno.EACCES, "Permission denied", str(self))
            return real(self)

        monkeypatch.setattr(type(params), "read_bytes", refused)
    code, err = _exit_and_err(
        capsys, ["sample", str(_segment_dir(tmp_path)), "-o", str(tmp_path / "o"), "--params", str(params)]
    )
    assert code == 2 and f"{params}: cannot read parameters file: Permission denied" in err


def test_garbage_parquet_input(tmp_path, capsys):
    d = _segment_dir(tmp_path)
    (d / "demos.parquet").write_bytes(b"PAR1" + os.urandom(64) + b"PAR1")
    code, err = _exit_and_err(capsys, ["sample", str(d), "-o", str(tmp_path / "o")])
    assert code == 2 and f"{d / 'demos.parquet'}: cannot read Parquet table" in err


@pytest.mark.parametrize("content", [b'{"heldout_reaches": [1,', b"[1, 2]", b"\xff\xfe"])
def test_garbage_learn_metrics(tmp_path, capsys, content):
    seg, learn = _segment_dir(tmp_path), tmp_path / "learn"
    learn.mkdir()
    pd.DataFrame({"a": [1]}).to_parquet(learn / "weights.parquet")
    (learn / "learn_metrics.json").write_bytes(content)
    code, err = _exit_and_err(capsys, ["evaluate", str(seg), str(learn), "-o", str(tmp_path / "o")])
    assert code == 2 and f"{learn / 'learn_metrics.json'}: " in err


def test_output_that_is_a_file(tmp_path, capsys):
    target = tmp_path / "out"
    target.write_text("")
    code, err = _exit_and_err(capsys, ["sample", str(_segment_dir(tmp_path)), "-o", str(target)])
    assert code == 2 and f"{target}: output folder is an existing file" in err


@pytest.mark.parametrize(
    "exc, message",
    [
        (OSError(errno.ENOSPC, "No space left on device"), "output: No space left on device"),
        (PermissionError(errno.EACCES, "Permission denied", "/x/y.parquet"), "/x/y.parquet: Permission denied"),
        (IsADirectoryError(errno.EISDIR, "Is a directory", "/x"), "/x: Is a directory"),
        (OSError(errno.EROFS, "Read-only file system", "/mnt/o", None, "/mnt/o/b"), "/mnt/o -> /mnt/o/b: Read-only"),
    ],
)
def test_file_and_disk_errors_are_input_errors_naming_the_file(exc, message):
    error = as_input_error(exc)
    assert isinstance(error, InputError) and str(error).startswith(message)


@pytest.mark.parametrize(
    "exc", [OSError(errno.EIO, "I/O error"), KeyError("x"), RuntimeError("bug"), OSError("no errno")]
)
def test_other_errors_stay_internal(exc):
    assert as_input_error(exc) is None


def test_binary_splits_and_pose_csv_are_input_errors(tmp_path):
    from pathlib import Path

    from pipeline.io.optitrack_csv import _read_pose_csv
    from pipeline.stages.segment import _read_splits

    bad = Path(tmp_path / "splits.csv")
    bad.write_bytes(b"\x00\xe4\xff\xfe binary")
    with pytest.raises(InputError, match="splits.csv: not a readable CSV"):
        _read_splits(bad)
    with pytest.raises(InputError, match="splits.csv: not a readable CSV"):
        _read_pose_csv(bad, 1.0)
