import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.io.mcap_reader import read_log
from pipeline.io.nexus_csv import parse_trajectories, read_nexus_csv
from pipeline.io.participants import participants_from_table, read_participants
from tests.conftest import UE_ADL, needs_shared, nexus_person_csv

ADL = UE_ADL
needs_adl = needs_shared(UE_ADL)

HEADER = "\ufeffTrajectories\n100\n,,P:A,,,P:B,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n"


def _csv(tmp_path, text, name="trial.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_trajectories_rate_names_units_and_occlusions():
    text = HEADER + "1,0,1,2,3,4,5,6\n2,0,1.5,2,3,,,\n4,0,1,2,3,4,5,6\n"
    traj = parse_trajectories(text, "t.csv")
    assert traj.rate_hz == 100 and traj.labels == ["P:A", "P:B"] and traj.units == "mm"
    assert_array_equal(traj.frames, [1, 2, 4])
    assert_allclose(traj.xyz[1, 0], [1.5, 2, 3])
    assert np.isnan(traj.xyz[1, 1]).all()
    assert any("1 frame numbers missing in 1 gaps" in w for w in traj.warnings)


def test_recording_is_in_metres_with_time_from_the_frame_numbers(tmp_path):
    path = _csv(tmp_path, HEADER + "41,0,1000,2000,3000,4,5,6\n42,0,1000,2000,3000,4,5,6\n44,0,1,1,1,1,1,1\n")
    rec = read_nexus_csv(path)
    (stream,) = rec.markers
    assert stream.subject == "P" and stream.names == ["A", "B"]
    assert_array_equal(stream.time_ns, [0, 10_000_000, 30_000_000])
    assert_allclose(stream.xyz[0, 0], [1.0, 2.0, 3.0])
    assert rec.metadata["first_frame"] == "41" and rec.metadata["file_units"] == "mm"


def test_other_sections_are_skipped_and_named(tmp_path):
    devices = "Devices\n1000\n,,Force Plate\nFrame,Sub Frame,Fx\n,,N\n1,0,3\n1,1,4\n\n"
    joints = "\nJoints\n100\n,,P:Elbow\nFrame,Sub Frame,RX\n,,deg\n1,0,5\n"
    rec = read_nexus_csv(_csv(tmp_path, "\ufeff" + devices + HEADER.lstrip("\ufeff") + "1,0,1,2,3,4,5,6\n" + joints))
    assert len(rec.markers[0].time_ns) == 1
    assert any("Devices (line 1)" in w and "Joints (line 16)" in w for w in rec.warnings)


def test_a_cut_row_keeps_its_complete_markers_and_is_reported():
    traj = parse_trajectories(HEADER + "1,0,1,2,3,4,5,6\n2,0,1,2,3,4\n", "t.csv")
    assert_allclose(traj.xyz[1, 0], [1, 2, 3])
    assert np.isnan(traj.xyz[1, 1]).all()
    assert any("line 7: row has 6 of 8 cells" in w and "P:B" in w for w in traj.warnings)


@pytest.mark.parametrize(
    "text, message",
    [
        (HEADER.replace("\n100\n", "\nabc\n"), "line 2, column 1: rate 'abc' is not a number"),
        (HEADER.replace("\n100\n", "\ninf\n"), "line 2, column 1: rate inf Hz, expected a finite number > 0"),
        (HEADER.replace("\n100\n", "\n0\n"), "line 2, column 1: rate 0 Hz, expected a finite number > 0"),
        ("Trajectories\n100\n", "line 3: the Trajectories section ends inside its 5-line header"),
        (HEADER + "1,0,1,2,x,4,5,6\n", "line 6, column 5: 'x' is not a number"),
        (HEADER + "1,0,1,2,3,4,5,6\n1,0,1,2,3,4,5,6\n", "line 7, column 1: frame 1 does not follow frame 1"),
        (HEADER + "1,0,1,2,3,4,5,6,7\n", "line 6, column 9"),
        (HEADER.replace("X,Y,Z,X,Y,Z", "X,Y,Z,X,Z,Y"), "line 4, column 7: expected 'Y', found 'Z'"),
        (HEADER.replace("mm,mm,mm,mm,mm,mm", "mm,mm,mm,mm,mm,in"), "line 5, column 8: unknown length unit 'in'"),
        (HEADER.replace(",,P:A,,,P:B,,", ",,P:A,,,,P:B,"), "line 3, column 6: marker name missing"),
        (HEADER.replace("P:B", "P:A"), "line 3, column 6: marker 'P:A' named twice"),
        (
            "Devices\n1000\n,,FP\nFrame,Sub Frame,Fx\n,,N\n1,0,3\n",
            "no 'Trajectories' section (sections found: Devices)",
        ),
        (HEADER, "line 6: no data rows"),
        ("1,0,2\n", "line 1, column 1: expected a section title"),
    ],
)
def test_malformed_files_name_line_and_column(text, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_trajectories(text, "bad.csv")


def test_cli_bad_csv_exits_2_naming_file_line_and_column(tmp_path, capsys):
    path = _csv(tmp_path, HEADER + "1,0,1,2,3,4,5,6\n2,0,1,2,3,4,five,6\n")
    assert main(["import", str(path), "-o", str(tmp_path / "out.mcap")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: line 7, column 7: 'five' is not a number" in err and "Traceback" not in err
    assert not (tmp_path / "out.mcap").exists()


def test_static_trial_beside_is_imported_and_named_in_the_manifest(tmp_path, capsys):
    trials = tmp_path / "lab"
    trials.mkdir()
    _csv(trials, nexus_person_csv(), "P1FL1.csv")
    _csv(trials, nexus_person_csv(20, first=41), "P1_static.csv")
    _csv(trials, nexus_person_csv(20, subject="P2"), "P2_static.csv")
    _csv(trials, "Finger Velocity,elbow\n1,2\n", "P1FL1angles.csv")
    (trials / "participants.csv").write_text(
        "Participant,Age,height_m,weight_kg,right_upper_arm_mm,left_lower_arm_mm\nP1,30,1.70,60,310,250\n"
    )
    out = tmp_path / "logs"
    code = main(["import", str(trials), "-o", str(out), "--participants", str(trials / "participants.csv")])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert sorted(p.name for p in out.glob("*.mcap")) == ["P1FL1.mcap"]
    assert (out / "static" / "P1_static.mcap").is_file()
    assert "left out 2 CSV files that are not Nexus exports: P1FL1angles.csv, participants.csv" in printed
    content = read_log(out / "P1FL1.mcap")
    manifest = yaml.safe_load(content.metadata["mocap-ioc/manifest"]["yaml"])
    assert manifest["static"] == "static/P1_static.mcap"
    (subject,) = manifest["subjects"]
    assert subject["stature_m"] == 1.70 and subject["mass_kg"] == 60
    assert subject["segment_lengths"] == {"upper_arm": 0.31, "forearm_left": 0.25}
    static = read_log(out / "static" / "P1_static.mcap")
    assert len(np.unique(static.markers.message_time)) == 20


def test_participants_columns_units_and_bad_values():
    import pandas as pd

    table = pd.DataFrame({"subject": ["a"], "height_cm": ["170"], "mass_kg": ["70"], "forearm_mm": ["260"]})
    people, _ = participants_from_table(table, "p.csv")
    assert people == {"a": {"stature_m": 1.7, "mass_kg": 70.0, "segment_lengths": {"forearm": 0.26}}}
    table.loc[0, "height_cm"] = "tall"
    with pytest.raises(InputError, match="p.csv: line 2, column height_cm: 'tall' is not a number"):
        participants_from_table(table, "p.csv")
    with pytest.raises(InputError, match="no column 'size'"):
        participants_from_table(table, "p.csv", {"stature_m": "size"})


@needs_adl
def test_real_trial_and_static_and_participants():
    rec = read_nexus_csv(ADL / "ADL001" / "ADL001FL1.csv")
    (stream,) = rec.markers
    assert stream.subject == "ADL001" and len(stream.names) == 49 and len(stream.time_ns) == 381
    seen = ~np.isnan(stream.xyz[..., 0])
    landmarks = {"RGTH", "RLEP", "RMEP", "RSPR", "RSPU", "LGTH", "LLEP", "LMEP", "LSPR", "LSPU"}
    assert {n for n, s in zip(stream.names, seen.any(axis=0)) if not s} == landmarks
    assert seen[:, [n not in landmarks for n in stream.names]].all()
    # the fingertip on the table and the shoulders above it, in metres (z up, origin on the table)
    assert 0.0 < np.nanmedian(stream.xyz[:, stream.names.index("RFTP"), 2]) < 0.15
    assert 0.3 < np.nanmedian(stream.xyz[:, stream.names.index("RSHO1"), 2]) < 0.5
    static = read_nexus_csv(ADL / "ADL001" / "ADL001_static.csv")
    assert static.metadata["first_frame"] == "41" and len(static.markers[0].time_ns) == 41
    assert not np.isnan(static.markers[0].xyz).any()
    people, _ = read_participants(ADL / "participants.csv")
    assert people["ADL002"]["segment_lengths"] == {
        "upper_arm_left": 0.265,
        "forearm_left": 0.225,
        "upper_arm": 0.265,
        "forearm": 0.225,
    }
    assert people["ADL003"]["stature_m"] == 1.8
