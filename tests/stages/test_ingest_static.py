from pathlib import Path

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.io.log_ingest import ingest
from pipeline.io.manifest import manifest_from_dict
from pipeline.io.store import read_table
from tests.conftest import FIXTURES


def _nexus(path, subject, frames, first=1, dz=0.0):
    names = ["RSHO1", "LSHO1", "STRN", "RFTP"]
    lines = [
        "\ufeffTrajectories",
        "100",
        ",," + ",,,".join(f"{subject}:{n}" for n in names) + ",,",
        "Frame,Sub Frame," + ",".join(["X,Y,Z"] * len(names)),
        ",," + ",".join(["mm"] * 3 * len(names)),
    ]
    for f in range(frames):
        xyz = [150, -330, 380 + dz, -140, -330, 390 + dz, 0, -265, 355 + dz, 140, -100 + f, 20]
        lines.append(f"{f + first},0," + ",".join(str(v) for v in xyz))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture()
def imported(tmp_path):
    lab = tmp_path / "lab"
    lab.mkdir()
    _nexus(lab / "P1FL1.csv", "P1", 30)
    _nexus(lab / "P1FR1.csv", "P1", 25)
    _nexus(lab / "P1_static.csv", "P1", 12, first=41, dz=1.0)
    assert main(["import", str(lab), "-o", str(tmp_path / "logs"), "--up", "z"]) == 0
    return tmp_path


def test_static_trial_of_each_take_goes_to_static_markers(imported, capsys):
    logs = imported / "logs"
    out = imported / "out"
    assert main(["ingest", *map(str, sorted(logs.glob("*.mcap"))), "-o", str(out), "--quiet"]) == 0
    static = read_table(out / "static_markers.parquet", contract="static_markers").to_pandas()
    assert sorted(static["take"].unique()) == ["P1FL1", "P1FR1"]
    assert len(static) == 2 * 12 * 4 and static["frame"].max() == 11 and not static["occluded"].any()
    np.testing.assert_allclose(static.loc[static["marker"] == "STRN", "z"], 0.356)
    markers = read_table(out / "markers.parquet", contract="markers").to_pandas()
    assert markers.groupby("take").size().to_dict() == {"P1FL1": 30 * 4, "P1FR1": 25 * 4}
    assert "static trials" in capsys.readouterr().err


def test_static_on_the_command_line_and_the_static_log_given_as_a_take(imported):
    logs = imported / "logs"
    static_csv = imported / "lab" / "P1_static.csv"
    result = ingest([logs / "P1FL1.mcap"], None, static=static_csv)
    assert result.report["logs"][0]["static"]["path"] == str(static_csv)
    assert set(result.static_markers.column("take").to_pylist()) == {"P1FL1"}
    assert result.static_markers.num_rows == 12 * 4
    result = ingest([logs / "P1FL1.mcap", logs / "static" / "P1_static.mcap"], None)
    assert [r["take"] for r in result.report["logs"]] == ["P1FL1"]  # the static log is not a take
    assert any("static trial of another log given" in w for w in result.report["warnings"])


def test_missing_static_trial_exits_2_naming_it(imported, capsys):
    logs = imported / "logs"
    code = main(
        [
            "ingest",
            str(logs / "P1FL1.mcap"),
            "--static",
            str(imported / "nope.csv"),
            "-o",
            str(imported / "out"),
            "--quiet",
        ]
    )
    assert code == 2
    assert "static trial" in capsys.readouterr().err and not (imported / "out").exists()


@pytest.mark.skipif(not (FIXTURES / "session_a.mcap").is_file(), reason="fixtures not present")
def test_the_fixtures_up_axis_is_checked():
    result = ingest([FIXTURES / "session_a.mcap"], None)
    manifest_of = result.report["logs"][0]["manifest"]
    assert manifest_of is not None
    assert not [w for w in result.report["warnings"] if "up axis not checked" in w]


def test_manifest_body_fields_are_validated():
    raw = {
        "subjects": [
            {
                "name": "p",
                "role": "person",
                "stature_m": 1.7,
                "mass_kg": 60,
                "segment_lengths": {"upper_arm": 0.31, "forearm_left": 0.25},
            }
        ],
        "static": "s.mcap",
    }
    manifest = manifest_from_dict(raw, "m.yaml")
    assert manifest.subjects[0].segment_lengths == {"upper_arm": 0.31, "forearm_left": 0.25}
    assert manifest.static_path("/lab/logs/t.mcap") == Path("/lab/logs/s.mcap")
    raw["subjects"][0]["stature_m"] = 170
    with pytest.raises(InputError, match=r"m.yaml: subjects\[0\].stature_m: 170 m is outside"):
        manifest_from_dict(raw, "m.yaml")
    raw["subjects"][0]["stature_m"] = 1.7
    raw["subjects"][0]["segment_lengths"] = {"femur": 0.4}
    with pytest.raises(InputError, match=r"segment_lengths.femur: unknown segment"):
        manifest_from_dict(raw, "m.yaml")
