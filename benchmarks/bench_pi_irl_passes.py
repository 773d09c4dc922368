"""What learn's ``pi_irl`` would cost reading its features take by take: its fit's likelihood evaluations, each
of which sums every ΔΦ, times one pass over the takes (``read_take``), against the fit on the table read whole;
and what the fit on ΔΦ memory-mapped from a file costs (what learn does now) against ΔΦ in memory.

On a features table (default: the fixtures', ``runs/fixtures/sample/features.parquet``, if it is there) and on a
synthetic one of ``--takes`` × ``--demos`` demonstrations × 301 samples; one run each.

    uv run python benchmarks/bench_pi_irl_passes.py [FEATURES.parquet] [--takes 20] [--demos 50]
"""

from __future__ import annotations

import argparse
import importlib
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline.io import store
from pipeline.ioc.sampling import features_array

sys.path.insert(0, str(Path(__file__).parent))
from bench_memory_by_take import _features  # noqa: E402

_PI_IRL = importlib.import_module("pipeline.ioc.pi_irl")  # the module, not the function the package exports
_EVALUATIONS = [0]
_INNER = _PI_IRL._log_partition_and_gradient


def _counted(*args, **kwargs):
    _EVALUATIONS[0] += 1
    return _INNER(*args, **kwargs)


def measure(path: Path, label: str) -> None:
    t0 = time.perf_counter()
    _, _, phi = features_array(store.read_table(path, contract="features").to_pandas(), str(path))
    whole = time.perf_counter() - t0
    t0 = time.perf_counter()
    for take in store.column_values(path):
        features_array(store.read_take(path, take, contract="features").to_pandas(), str(path))
    one_pass = time.perf_counter() - t0
    _EVALUATIONS[0] = 0
    t0 = time.perf_counter()
    result = _PI_IRL.pi_irl(phi)
    fit = time.perf_counter() - t0
    d, k1, f = phi.shape
    n = _EVALUATIONS[0]
    print(
        f"{label}: D = {d}, K = {k1 - 1}, F = {f}; ΔΦ {d * (k1 - 1) * f * 8 / 2**20:.0f} MB; read whole {whole:.2f} s; "
        f"one pass take by take {one_pass:.2f} s; fit {fit:.2f} s, {result.n_iterations} iterations, {n} likelihood "
        f"evaluations -> a pass per evaluation ≈ {n * one_pass:.1f} s, {n * one_pass / fit:.0f}× the fit"
    )


def fit_on_memmap(path: Path, label: str, repeats: int = 3) -> None:
    """The fit on ΔΦ memory-mapped from a file (what learn's pi_irl does now) against ΔΦ in memory, alternating,
    each ``repeats`` times; the file just written, so its pages are in the page cache, as in the stage."""
    from pipeline.ioc.difference_file import DifferenceFile

    _, _, phi = features_array(store.read_table(path, contract="features").to_pandas(), str(path))
    in_memory = _PI_IRL.feature_differences(phi)
    with tempfile.TemporaryDirectory() as tmp:
        file = DifferenceFile(tmp)
        file.add(phi)
        mapped, magnitude = file.array(), file.magnitude()
        times: dict[str, list[float]] = {"in memory": [], "memory-mapped": []}
        for _ in range(repeats):
            for name, delta in (("in memory", in_memory), ("memory-mapped", mapped)):
                t0 = time.perf_counter()
                result = _PI_IRL.pi_irl_from_differences(delta, magnitude=magnitude)
                times[name].append(time.perf_counter() - t0)
        del mapped
    best = {name: min(t) for name, t in times.items()}
    spread = ", ".join(f"{name} {' / '.join(f'{x:.2f}' for x in t)} s" for name, t in times.items())
    print(
        f"{label}: fit ({result.n_iterations} iterations) {spread}; memory-mapped / in memory, best of "
        f"{repeats}: {best['memory-mapped'] / best['in memory']:.2f}×"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("features", nargs="?", type=Path, default=Path("runs/fixtures/sample/features.parquet"))
    parser.add_argument("--takes", type=int, default=20)
    parser.add_argument("--demos", type=int, default=50)
    args = parser.parse_args(argv)
    _PI_IRL._log_partition_and_gradient = _counted
    if args.features.exists():
        measure(args.features, str(args.features))
    with tempfile.TemporaryDirectory() as tmp:
        table = _features(args.takes, args.demos, 300, np.random.default_rng(0))
        path = store.write_table(table, Path(tmp) / "features.parquet", contract="features", params={}, inputs=[])
        measure(path, f"synthetic, {args.takes} takes × {args.demos} demos")
    _PI_IRL._log_partition_and_gradient = _INNER
    if args.features.exists():
        fit_on_memmap(args.features, str(args.features))
    with tempfile.TemporaryDirectory() as tmp:
        path = store.write_table(table, Path(tmp) / "features.parquet", contract="features", params={}, inputs=[])
        fit_on_memmap(path, f"synthetic, {args.takes} takes × {args.demos} demos")


if __name__ == "__main__":
    main()
