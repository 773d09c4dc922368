"""The sample stage publishes all-or-nothing through the store, and refuses an unusable output early."""

from __future__ import annotations

import errno
import os
import sys
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.io import store
from pipeline.stages import sample as sample_stage

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from bench_sample import make_inputs  # (the benchmark's small synthetic inputs)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("segment")
    make_inputs(d, 4)
    return d


def _cli(inputs, out, *extra):
    return main(
        ["sample", str(inputs), "-o", str(out), "--set", "k=4", "--set", "chunk=2", "--set", "workers=1", *extra]
    )


def _outputs(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}


def test_a_run_that_fails_after_streaming_its_features_leaves_the_old_outputs(inputs, tmp_path, monkeypatch):
    assert _cli(inputs, tmp_path) == 0
    before = _outputs(tmp_path)
    assert set(before) == {"features.parquet", "samples_view.parquet"}

    def dies(*args, **kwargs):
        raise RuntimeError("killed while writing samples_view")

    monkeypatch.setattr(sample_stage, "view_table", dies)
    with pytest.raises(RuntimeError):
        sample_stage.sample(
            inputs / "demos.parquet",
            inputs / "contexts.parquet",
            None,
            tmp_path,
            {**sample_stage.DEFAULTS, "k": 5, "chunk": 2, "workers": 1},
            progress=False,
        )
    assert _outputs(tmp_path) == before


def test_a_full_disk_is_exit_2_and_keeps_the_old_outputs(inputs, tmp_path, monkeypatch, capsys):
    assert _cli(inputs, tmp_path) == 0
    before = _outputs(tmp_path)
    real = store.pq.ParquetWriter.write_table

    def full(self, *args, **kwargs):
        real(self, *args, **kwargs)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store.pq.ParquetWriter, "write_table", full)
    assert _cli(inputs, tmp_path, "--set", "seed=3") == 2
    assert f"{tmp_path}: cannot write: No space left on device" in capsys.readouterr().err
    assert _outputs(tmp_path) == before


def test_an_output_that_is_a_file_is_exit_2_before_any_work(inputs, tmp_path, monkeypatch, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    monkeypatch.setattr(sample_stage, "sample", lambda *a, **k: pytest.fail("sampled before checking -o"))
    assert _cli(inputs, target) == 2
    assert f"{target}: output folder is an existing file" in capsys.readouterr().err


def test_outputs_are_readable_by_the_group_under_umask_022(inputs, tmp_path):
    old = os.umask(0o022)
    try:
        assert _cli(inputs, tmp_path) == 0
    finally:
        os.umask(old)
    assert {oct(p.stat().st_mode & 0o777) for p in tmp_path.iterdir()} == {"0o644"}
