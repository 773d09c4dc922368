"""Where the tests find their data.

FIXTURES: the bundled synthetic logs (datasets/fixtures); REAL_FIXTURE: the committed slice of the real
UE ADL set (datasets/real_fixture); SHARED_REAL: the shared real recordings beside the clone
(../shared/data/real, or $MOCAP_IOC_SHARED/data/real), which a clone alone does not have. A test that
needs ../shared is marked with ``needs_shared(path)``, so its skip reason says what is missing and where.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
FIXTURES = REPO / "datasets" / "fixtures"
REAL_FIXTURE = REPO / "datasets" / "real_fixture"
BENCHMARKS = REPO / "benchmarks"
SHARED = Path(os.environ.get("MOCAP_IOC_SHARED", REPO.parent / "shared"))
SHARED_REAL = SHARED / "data" / "real"
UE_ADL = SHARED_REAL / "ue_adl_reaching"
KTH = SHARED_REAL / "kth_handover_sample"


def needs_shared(path: Path = SHARED_REAL) -> pytest.MarkDecorator:
    """Skip unless ``path`` (under the shared folder) exists; the reason names it and how to provide it."""
    return pytest.mark.skipif(
        not path.exists(),
        reason=f"needs ../shared: {path} not found (CI has ../shared beside the clone; else set MOCAP_IOC_SHARED)",
    )


def nexus_person_csv(n: int = 60, subject: str = "P1", first: int = 1, bad_row: int | None = None) -> str:
    """A Vicon Nexus CSV export of one person's three markers (mm), the fingertip reaching forward and back;
    ``bad_row``: that frame's first value is not a number."""
    names = ["RSHO1", "STRN", "RFTP"]
    head = (
        f"Trajectories\n100\n,,{',,,'.join(f'{subject}:{m}' for m in names)},,\n"
        "Frame,Sub Frame," + ",".join(["X,Y,Z"] * 3) + "\n,," + ",".join(["mm"] * 9) + "\n"
    )
    rows = []
    for f in range(n):
        reach = 300 * np.sin(np.pi * f / n) ** 2
        xyz = [f"{v:.3f}" for v in (150, -300, 380, 0, -250, 350, 140, -100 + reach, 20)]
        if f == bad_row:
            xyz[0] = "five"
        rows.append(f"{f + first},0," + ",".join(xyz))
    return head + "\n".join(rows) + "\n"
