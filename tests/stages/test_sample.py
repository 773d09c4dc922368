"""The sample stage: K perturbations per demo, sample 0 the demo itself, the same table for any worker count.

The sample stage publishes all-or-nothing through the store, and refuses an unusable output early."""

from __future__ import annotations

import errno
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from numpy.testing import assert_allclose

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES, trajectory_features
from pipeline.io import store
from pipeline.io.store import read_table, table_metadata
from pipeline.segment.context_table import contexts_by_demo
from pipeline.segment.tables import demo_arrays
from pipeline.stages import sample as sample_stage
from pipeline.stages.sample import DEFAULTS, sample
from tests.conftest import BENCHMARKS

sys.path.insert(0, str(BENCHMARKS))
from bench_sample import make_inputs  # noqa: E402  (the benchmark's small synthetic inputs)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("segment")
    make_inputs(d, 6)
    return d


def _run(inputs, out, **params):
    return sample(
        inputs / "demos.parquet",
        inputs / "contexts.parquet",
        None,
        out,
        {**DEFAULTS, "k": 8, "chunk": 4, **params},
        progress=False,
    )


def test_sample_zero_is_the_demonstration_and_every_demo_has_k_samples(inputs, tmp_path):
    _run(inputs, tmp_path)
    table = read_table(tmp_path / "features.parquet", contract="features").to_pandas()
    assert len(table) == 6 * 9 and set(table["sample"]) == set(range(9))
    assert table_metadata(tmp_path / "features.parquet")["params"]["k"] == 8
    assert pq.ParquetFile(tmp_path / "features.parquet").metadata.num_row_groups == 2  # streamed by chunk
    ids, _, q, dt = demo_arrays(read_table(inputs / "demos.parquet").to_pandas(), "demos")
    ctx = contexts_by_demo(read_table(inputs / "contexts.parquet").to_pandas(), "contexts")
    demo0 = table[(table["demo_id"] == ids[0]) & (table["sample"] == 0)][list(FEATURE_NAMES)].to_numpy()[0]
    assert_allclose(demo0, trajectory_features(q[:1], ctx[int(ids[0])], float(dt[0]))[0], rtol=1e-12)
    perturbed = table[(table["demo_id"] == ids[0]) & (table["sample"] > 0)][list(FEATURE_NAMES)].to_numpy()
    assert np.all(np.any(perturbed != demo0, axis=1))


def test_same_seed_same_table_whatever_the_workers(inputs, tmp_path):
    _run(inputs, tmp_path / "one", workers=1)
    _run(inputs, tmp_path / "two", workers=2)
    _run(inputs, tmp_path / "other", workers=1, seed=1)
    one = pq.read_table(tmp_path / "one" / "features.parquet")
    assert one.equals(pq.read_table(tmp_path / "two" / "features.parquet"))
    assert not one.equals(pq.read_table(tmp_path / "other" / "features.parquet"))


def test_bad_input_names_the_file_and_keeps_earlier_output(inputs, tmp_path):
    _run(inputs, tmp_path)
    before = (tmp_path / "features.parquet").read_bytes()
    with pytest.raises(InputError, match="joints"):
        _run(inputs, tmp_path, joints="arms")
    assert (tmp_path / "features.parquet").read_bytes() == before


def test_n_modes_keeps_the_perturbations_in_the_smoothest_modes(inputs, tmp_path):
    """With n_modes = 3 every perturbation's waypoint path lies in the span of R's three smoothest eigenvectors."""
    from pipeline.planning.finite_difference import precision_matrix

    _run(inputs, tmp_path, n_modes=3, held=1, view_demos=1, view_samples=8)
    view = read_table(tmp_path / "samples_view.parquet").to_pandas()
    demo = view[view["demo_id"] == view["demo_id"].min()]
    n = int(demo["i"].max()) + 1
    q = demo.sort_values(["sample", "i"])["torso_flexion"].to_numpy().reshape(-1, n)
    eps = q[1:] - q[0]
    assert np.abs(eps).max() > 0
    _, vectors = np.linalg.eigh(precision_matrix(n, 2, False))
    smooth = vectors[:, :3]
    inner = eps[:, 1:-1]
    assert_allclose(inner - (inner @ smooth) @ smooth.T, 0.0, atol=1e-12 * np.abs(inner).max() + 1e-18)
    assert_allclose(eps[:, [0, -1]], 0.0, atol=1e-18)


@pytest.mark.parametrize("bad", [0, -2, 2.5, "ten", True])
def test_bad_n_modes_is_refused_by_name(inputs, tmp_path, bad):
    with pytest.raises(InputError, match="sample.n_modes"):
        _run(inputs, tmp_path, n_modes=bad)


def test_held_waypoints_do_not_move(inputs, tmp_path):
    _run(inputs, tmp_path, held=2, view_demos=1, view_samples=8)
    view = read_table(tmp_path / "samples_view.parquet").to_pandas()
    demo = view[view["demo_id"] == view["demo_id"].min()]
    n = int(demo["i"].max()) + 1
    q = demo.sort_values(["sample", "i"])["shoulder_flexion"].to_numpy().reshape(-1, n)
    eps = q[1:] - q[0]
    assert_allclose(eps[:, [0, 1, n - 2, n - 1]], 0.0, atol=1e-18)
    assert np.abs(eps[:, 2]).min() > 0 and np.abs(eps[:, n - 3]).min() > 0


def test_with_two_held_waypoints_r_is_the_joint_acceleration_hessian():
    """The reason for held = 2: over the perturbed waypoints, R equals the Hessian of Σ_i φ_i δt of the
    joint-acceleration feature (per joint, up to its scale 2 δt / (range² δt⁴)); with held = 1 it does not."""
    from pipeline.features.smoothness import path_rates
    from pipeline.planning.finite_difference import precision_matrix

    n, dt = 12, 0.1
    rng = np.random.default_rng(0)
    x0 = rng.normal(size=(1, n, 1))

    def acceleration_feature(x):
        return path_rates(x, dt)[..., 2].sum(axis=-1) * dt

    def hessian(free):
        h, f = 1e-3, len(free)
        out = np.zeros((f, f))
        for a in range(f):
            for b in range(f):
                e = np.zeros((4, n, 1))
                for row, (sa, sb) in enumerate(((h, h), (h, -h), (-h, h), (-h, -h))):
                    e[row, free[a]] += sa
                    e[row, free[b]] += sb
                v = acceleration_feature(x0 + e)
                out[a, b] = (v[0] - v[1] - v[2] + v[3]) / (4 * h * h)
        return out * dt**3 / 2  # Σ (Δ²x)² / δt³ has Hessian 2 DᵀD / δt³

    assert_allclose(hessian(np.arange(2, n - 2)), precision_matrix(n - 2, 2, False), atol=1e-6)
    assert np.abs(hessian(np.arange(1, n - 1)) - precision_matrix(n, 2, False)).max() > 0.5


@pytest.mark.parametrize("held", [0, 51, 1.5, "two"])
def test_bad_held_is_refused_by_name(inputs, tmp_path, held):
    with pytest.raises(InputError, match="sample.held"):
        _run(inputs, tmp_path, held=held)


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


@pytest.mark.parametrize("column", ["passive_pelvis_tx", "active_body_trunk", "passive_body_forearm"])
def test_contexts_without_a_column_is_exit_2_naming_it_and_keeps_the_old_outputs(inputs, tmp_path, capsys, column):
    """A contexts table with a column dropped was a KeyError traceback (exit 1)."""
    bad = tmp_path / "bad"
    shutil.copytree(inputs, bad)
    table = pq.read_table(bad / "contexts.parquet")
    pq.write_table(table.drop([column]), bad / "contexts.parquet")
    out = tmp_path / "out"
    assert _cli(inputs, out) == 0
    before = _outputs(out)
    assert _cli(bad, out) == 2
    assert f"{bad / 'contexts.parquet'}: missing column(s) {column}" in capsys.readouterr().err
    assert _outputs(out) == before


@pytest.mark.parametrize(
    ("table", "column"), [("demos", "pelvis_tx"), ("demos", "demo_id"), ("contexts", "passive_pelvis_tx")]
)
def test_a_column_of_text_where_numbers_belong_is_exit_2_naming_it(inputs, tmp_path, capsys, table, column):
    """A column of numbers as strings was read as floats; one with a word in it was a ValueError traceback."""
    bad = tmp_path / "bad"
    shutil.copytree(inputs, bad)
    frame = pq.read_table(bad / f"{table}.parquet")
    text = [str(v) for v in frame[column].to_pylist()]
    text[1] = "abc"
    i = frame.column_names.index(column)
    pq.write_table(frame.set_column(i, column, pa.array(text)), bad / f"{table}.parquet")
    assert _cli(bad, tmp_path / "out") == 2
    assert f"{bad / f'{table}.parquet'}: column '{column}' holds" in capsys.readouterr().err
    assert not (tmp_path / "out" / "features.parquet").exists()
