"""Trajectory matching at study scale: ``fit_matching`` on 14, 56 and 224 training reaches.

The reaches are the fixtures' training reaches (run `uv run dvc repro sample` first), replicated: copy c
of a reach gets 0.01° of white joint noise drawn from seed c, and its subject is renamed per copy, so
the copies are distinct reaches of distinct people. The learn section's defaults are used, ``workers``
included. Prints, per size, the wall time, the CPU time of this process and its workers, the peak
memory traced in this process (numpy's arrays included), the peak resident size of this process and of
its largest worker so far, how many plans the choice among the minima took, and the ratios against the
first run made in the same process. Target: time at most linear in the reaches, 224 reaches ≤ 5 min.

``--before`` first runs the smallest size with every compared minimum planned on every reach
(``select_race_z`` infinite, the choice before the race), so the race's saving is a ratio of one run.
Timings on a machine others load vary: read the CPU column and the ratios. To set this code against another
commit's in the same session, run both at once from this worktree, the other from an export of it:
``git archive main | tar -x -C /tmp/main && PYTHONPATH=/tmp/main uv run python /tmp/main/benchmarks/bench_learn.py``.

    uv run python benchmarks/bench_learn.py [--sizes 14,56,224] [--before] [--segment runs/fixtures/segment]
        [--refine-max-reaches N]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np
from fixture_learn import NO_REACHES, cpu_seconds, default_settings, fixture_training

from pipeline.ioc.trajectory_matching import Reaches, fit_matching


def replicated(train: Reaches, n: int) -> Reaches:
    """n reaches: copies of ``train`` (copy 0 exact, later ones with 0.01° of seeded white noise)."""
    q, dt, ctx, subject = [], [], [], []
    for k in range(n):
        copy, i = divmod(k, len(train))
        x = train.q[i].copy()
        if copy:
            x[:, 6:] += np.random.default_rng([copy, i]).normal(0.0, np.deg2rad(0.01), x[:, 6:].shape)
        q.append(x)
        dt.append(train.dt[i])
        ctx.append(train.ctx[i])
        take, active = train.subject[i]
        subject.append((f"{take}#{copy}", active))
    return Reaches(q=q, dt=dt, ctx=ctx, subject=subject)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="14,56,224")
    parser.add_argument("--sample", type=Path, default=Path("runs/fixtures/sample"))
    parser.add_argument("--segment", type=Path, default=Path("runs/fixtures/segment"))
    parser.add_argument("--before", action="store_true", help="first, the smallest size without the plans' race")
    parser.add_argument(
        "--refine-max-reaches", type=int, help="the refinement's cap on the reaches it plans (default: learn's)"
    )
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]

    phi_train, train = fixture_training(args.sample, args.segment)
    cap = {} if args.refine_max_reaches is None else {"refine_max_reaches": args.refine_max_reaches}
    settings = default_settings(bootstrap=0, **cap)  # the fit alone: bench_bootstrap.py times the bootstrap
    print(f"{len(train)} training reaches of the fixtures, replicated; workers={settings.workers}")
    runs = [(sizes[0], dataclasses.replace(settings, select_race_z=math.inf), "no race")] if args.before else []
    runs += [(n, settings, f"race z={settings.select_race_z:g}") for n in sizes]
    base = None
    # traced in this process only: tracing every allocation of the workers too nearly doubled their CPU
    os.register_at_fork(after_in_child=tracemalloc.stop)
    tracemalloc.start()
    for n, s, label in runs:
        tracemalloc.reset_peak()
        wall, cpu = time.perf_counter(), cpu_seconds()
        result = fit_matching(phi_train, replicated(train, n), NO_REACHES, s)
        wall, cpu = time.perf_counter() - wall, cpu_seconds() - cpu
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        own, child = (
            resource.getrusage(who).ru_maxrss / 1e3 for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
        )
        base = base or (n, wall, cpu, peak)
        print(
            f"{n:4d} reaches ({label}): {wall:7.1f} s wall ({wall / base[1]:5.2f}× the first run, "
            f"{n / base[0]:.0f}× its reaches), {cpu:7.1f} s CPU ({cpu / base[2]:5.2f}×), peak {peak:6.0f} MB traced "
            f"({peak / base[3]:.2f}×), RSS peak {own:5.0f} MB (largest worker {child:5.0f} MB); "
            f"{sum(result.planned_reaches.values())} plans; chosen {result.chosen}, J {result.loss:.5f} per joint value",
            flush=True,
        )
    print("target: time at most linear in the reaches; 224 reaches ≤ 300 s")


if __name__ == "__main__":
    main()
