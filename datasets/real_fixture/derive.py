"""Derive the real-data CI fixture (this folder) from the shared UE ADL set.

    uv run python datasets/real_fixture/derive.py [--shared ../shared]

Takes participant ADL001's static trial and four reaches (one of each kind: forward left/right, across
left/right), rewrites the marker coordinates at 0.01 mm (the files give 1e-6 mm; the markers' noise is
~0.1 mm) and keeps every row, column and header line as exported; keeps the lab's angles files of those
trials and ADL001's row of participants.csv whole; copies the upstream licence. Deterministic: the same
shared files give the same bytes.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

HERE = Path(__file__).resolve().parent
PERSON = "ADL001"
TRIALS = ("FL1", "FR1", "AL1", "AR1")
DECIMALS = 2
HEADER_LINES = 5  # Trajectories, rate, names, Frame/Sub Frame/X/Y/Z, units


def _cell(cell: str, column: int) -> str:
    if column < 2 or not cell.strip():
        return cell  # frame, sub frame and occlusions as written
    return f"{float(cell):.{DECIMALS}f}"


def rounded_csv(text: str) -> str:
    """A Nexus Trajectories CSV with its coordinates at ``DECIMALS`` decimals (mm), all else as written."""
    lines = text.split("\n")
    out = lines[:HEADER_LINES]
    for line in lines[HEADER_LINES:]:
        end = "\r" if line.endswith("\r") else ""
        cells = line.rstrip("\r").split(",")
        out.append(",".join(_cell(c, i) for i, c in enumerate(cells)) + end if line.strip() else line)
    return "\n".join(out)


def derive(shared: Path, target: Path = HERE) -> list[Path]:
    source = shared / "data" / "real" / "ue_adl_reaching"
    if not source.is_dir():
        raise SystemExit(f"{source}: not found (give --shared, the folder holding data/real)")
    (target / PERSON).mkdir(parents=True, exist_ok=True)
    written = []
    for stem in [f"{PERSON}{t}" for t in TRIALS] + [f"{PERSON}_static"]:
        text = (source / PERSON / f"{stem}.csv").read_bytes().decode("utf-8")
        path = target / PERSON / f"{stem}.csv"
        path.write_bytes(rounded_csv(text).encode("utf-8"))
        written.append(path)
    for trial in TRIALS:
        angles = source / PERSON / f"{PERSON}{trial}angles.csv"
        written.append(Path(shutil.copyfile(angles, target / PERSON / angles.name)))
    rows = (source / "participants.csv").read_text().splitlines()
    (target / "participants.csv").write_text("\n".join([rows[0], *[r for r in rows[1:] if r.startswith(PERSON)]]) + "\n")
    written.append(target / "participants.csv")
    written.append(Path(shutil.copyfile(source / "UPSTREAM_LICENSE_MIT.txt", target / "UPSTREAM_LICENSE_MIT.txt")))
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=HERE.parents[1].parent / "shared",
                        help="the shared folder (default: ../shared beside the repository)")
    for path in derive(parser.parse_args().shared):
        print(f"{path.relative_to(HERE)}: {path.stat().st_size} bytes")


if __name__ == "__main__":
    main()
