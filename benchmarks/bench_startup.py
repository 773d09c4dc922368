"""Start-up of the `mocap-ioc` commands: `--help` of the top level and of every subcommand.

Each command runs as a fresh process, as a user runs it (the environment's own ``mocap-ioc`` script, not
``uv run``), best of ``--repeat``; beside them, in the same run, the floor (``python -c pass``) and a
well-known CLI of the same environment (``dvc --help``). Prints seconds, the ratio to each of the two,
the target (top level ≤ 0.5 s, a subcommand ≤ 1 s) and the heavy libraries each command's help loads.

    uv run python benchmarks/bench_startup.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from pipeline.cli import COMMANDS

BIN = Path(sys.executable).parent
HEAVY = ("numba", "scipy", "pandas", "pinocchio", "pyarrow", "rerun", "matplotlib")
TARGET_S = {"": 0.5}  # the top level; every subcommand: 1 s


def best_of(n: int, argv: list[str]) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return min(times)


def heavy_loaded(command: str) -> list[str]:
    """The heavy libraries in sys.modules after parsing ``mocap-ioc COMMAND --help``."""
    code = (
        "import sys\nfrom pipeline import cli\ntry:\n    cli.main([*sys.argv[1:], '--help'])\nexcept SystemExit:\n"
        f"    pass\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, *([command] if command else [])], capture_output=True, text=True, check=True
    )
    return out.stderr.split()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    python = best_of(args.repeat, [sys.executable, "-c", "pass"])
    dvc = best_of(args.repeat, [str(BIN / "dvc"), "--help"])
    print(f"baseline  python -c pass: {python:.3f} s   dvc --help: {dvc:.3f} s ({dvc / python:.1f}× python)")
    print(f"{'command':<28} {'s':>7} {'× python':>9} {'× dvc':>7} {'target':>7}  heavy libraries loaded")
    worst = 0.0
    for command in ["", *COMMANDS]:
        t = best_of(args.repeat, [str(BIN / "mocap-ioc"), *([command] if command else []), "--help"])
        target = TARGET_S.get(command, 1.0)
        worst = max(worst, t / target)
        label = f"mocap-ioc {command} --help".replace("  ", " ")
        print(
            f"{label:<28} {t:>7.3f} {t / python:>9.1f} {t / dvc:>7.2f} {target:>6.1f}{'' if t <= target else '!'}"
            f"  {' '.join(heavy_loaded(command)) or '-'}"
        )
    print(f"slowest against its target: {worst:.2f} of it (above 1: over target; timings on a loaded machine vary)")


if __name__ == "__main__":
    main()
