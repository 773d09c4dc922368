"""Ingest names markers that are never seen, and refuses a log in which nothing is ever seen."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.io.lab_recording import MarkerStream, Recording
from pipeline.io.mcap_writer import write_recording
from pipeline.stages.ingest import ingest

T = np.arange(20, dtype=np.int64) * 10_000_000


def _log(tmp_path, xyz):
    rec = Recording(source="unit", markers=[MarkerStream("alice", ["LSHO", "RSHO", "RWRA"], T, xyz)], poses=[])
    return write_recording(rec, tmp_path / "take.mcap", start_ns=10**18)


def test_a_marker_never_seen_is_named_in_the_report(tmp_path):
    xyz = np.random.default_rng(0).normal(size=(20, 3, 3))
    xyz[:, 2] = np.inf  # RWRA is sent every frame, but never at a finite place
    result = ingest([_log(tmp_path, xyz)], None)
    log = result.report["logs"][0]
    assert log["markers"]["never_seen"] == ["alice/RWRA"]
    assert any("1 markers never seen in any frame: alice/RWRA" in w for w in result.report["warnings"])


def test_a_log_in_which_no_marker_is_ever_seen_is_refused(tmp_path):
    xyz = np.full((20, 3, 3), np.inf)
    xyz[::2] = -np.inf
    with pytest.raises(InputError, match="take.mcap: no marker is ever seen"):
        ingest([_log(tmp_path, xyz)], None)


def test_each_logs_own_manifest_reaches_retarget_through_the_markers_table(tmp_path):
    # several logs, no --manifest: each take's embedded manifest (stature, mass, measured lengths) is kept
    from pathlib import Path

    from pipeline.cli import main
    from pipeline.io.store import table_metadata

    real = Path(__file__).resolve().parents[2] / "datasets" / "real_fixture"
    logs = tmp_path / "logs"
    assert (
        main(
            [
                "import",
                str(real / "ADL001"),
                "-o",
                str(logs),
                "--up",
                "z",
                "--participants",
                str(real / "participants.csv"),
            ]
        )
        == 0
    )
    takes = sorted(logs.glob("ADL001*.mcap"))[:2]
    assert main(["ingest", *map(str, takes), "-o", str(tmp_path / "ingest"), "--quiet"]) == 0
    manifests = table_metadata(tmp_path / "ingest" / "markers.parquet")["params"]["manifests"]
    assert sorted(manifests) == sorted(t.stem for t in takes)
    for raw in manifests.values():
        (person,) = [s for s in raw["subjects"] if s.get("role", "person") == "person"]
        assert person["stature_m"] == pytest.approx(1.702)
        assert person["mass_kg"] == pytest.approx(96.0)
