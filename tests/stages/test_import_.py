"""The import command: its summary, its errors, and its outputs published all or nothing (the import itself:
tests/io/test_lab_import.py)."""

import yaml
from mcap.reader import make_reader

from pipeline.cli import main
from pipeline.io.mcap_reader import read_log
from tests.conftest import SHARED_REAL, needs_shared, nexus_person_csv

needs_real = needs_shared()


def _manifest(path):
    return yaml.safe_load(read_log(path).metadata["mocap-ioc/manifest"]["yaml"])


@needs_real
def test_cli_prints_summary_and_warnings(tmp_path, capsys):
    out = tmp_path / "t.mcap"
    assert (
        main(["import", str(SHARED_REAL / "pyomeca_markers_truncated.trc"), "-o", str(out), "--subject", "Dapo"]) == 0
    )
    printed = capsys.readouterr().out
    assert "Dapo (person, vicon_arm): 43 markers, 93 frames" in printed and "boite (object): 8 markers" in printed
    assert "559 frames missing" in printed
    assert "100 Hz" in printed and "up z" in printed
    manifest = _manifest(out)
    assert {s["name"]: s["role"] for s in manifest["subjects"]} == {"Dapo": "person", "boite": "object"}
    with open(out, "rb") as f:
        recording = next(m for m in make_reader(f).iter_metadata() if m.name == "mocap-ioc/recording")
    assert "559 frames missing" in recording.metadata["import_warnings"]


@needs_real
def test_cli_up_override_is_kept_and_disagreement_warned(tmp_path, capsys):
    out = tmp_path / "t.mcap"
    assert (
        main(["import", str(SHARED_REAL / "ktk_kinematics_tennis_serve_2players.c3d"), "-o", str(out), "--up", "y"])
        == 0
    )
    assert "trunks point along z" in capsys.readouterr().out
    assert _manifest(out)["up_axis"] == "y"


def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.trc"
    bad.write_text("PathFileType\t4\nDataRate\tNumFrames\n100\t2\n")
    out = tmp_path / "t.mcap"
    assert main(["import", str(bad), "-o", str(out)]) == 2
    assert "bad.trc" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [bad]
    assert main(["import", str(tmp_path / "notes.txt"), "-o", str(out)]) == 2


def _lab(tmp_path, bad_second=True):
    lab = tmp_path / "lab"
    lab.mkdir()
    (lab / "P1FL1.csv").write_text(nexus_person_csv())
    (lab / "P1FL2.csv").write_text(nexus_person_csv(bad_row=3 if bad_second else None))
    (lab / "P1_static.csv").write_text(nexus_person_csv(20, first=41))
    return lab


def _tree(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_folder_import_with_a_bad_trial_leaves_no_output(tmp_path, capsys):
    lab, out = _lab(tmp_path), tmp_path / "logs"
    assert main(["import", str(lab), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{lab / 'P1FL2.csv'}: line 9" in err and "Traceback" not in err
    assert not out.exists()  # not even the first trial's log, nor the static trial's


def test_folder_import_with_a_bad_trial_leaves_the_previous_output_as_it_was(tmp_path, capsys):
    good, out = tmp_path / "good", tmp_path / "logs"
    good.mkdir()
    (good / "P1FL1.csv").write_text(nexus_person_csv(30))
    (good / "P1_static.csv").write_text(nexus_person_csv(10, first=41))
    assert main(["import", str(good), "-o", str(out)]) == 0
    (out / "notes.txt").write_text("kept")
    before = _tree(out)
    assert set(before) == {"P1FL1.mcap", "static/P1_static.mcap", "notes.txt"}
    capsys.readouterr()

    assert main(["import", str(_lab(tmp_path)), "-o", str(out)]) == 2
    assert "P1FL2.csv" in capsys.readouterr().err
    assert _tree(out) == before  # the same files, byte for byte, and no staging folder or temp file
    assert sorted(p.name for p in out.iterdir()) == ["P1FL1.mcap", "notes.txt", "static"]


def test_folder_import_adds_to_an_output_folder_and_prints_the_published_paths(tmp_path, capsys):
    out = tmp_path / "logs"
    out.mkdir()
    (out / "static").mkdir()
    (out / "static" / "P9_static.mcap").write_bytes(b"another person's")
    assert main(["import", str(_lab(tmp_path, bad_second=False)), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert set(_tree(out)) == {"P1FL1.mcap", "P1FL2.mcap", "static/P1_static.mcap", "static/P9_static.mcap"}
    assert (out / "static" / "P9_static.mcap").read_bytes() == b"another person's"
    assert f"-> {out / 'P1FL2.mcap'}" in printed and f"-> {out / 'static' / 'P1_static.mcap'}" in printed
    assert ".publish" not in printed


def test_single_file_import_that_fails_after_its_static_trial_writes_nothing(tmp_path, capsys):
    lab, out = _lab(tmp_path), tmp_path / "logs"
    (out / "P1FL1.mcap").mkdir(parents=True)  # the log's place is taken by a folder: its write fails last
    assert main(["import", str(lab / "P1FL1.csv"), "-o", str(out / "P1FL1.mcap")]) == 2
    err = capsys.readouterr().err
    assert f"{out / 'P1FL1.mcap'}: is a folder" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["P1FL1.mcap"]  # no static/ and no staging folder
    assert not any((out / "P1FL1.mcap").iterdir())


def test_single_file_import_leaves_the_users_own_temp_files_in_its_folder(tmp_path, capsys):
    lab, out = _lab(tmp_path, bad_second=False), tmp_path / "mine"
    out.mkdir()
    (out / ".draft.tmp").write_text("the user's")  # an unmarked temp name: a stage's folder would be cleaned of it
    dead = out / ".P1FL1.mcap.pid999999999.0a1b.tmp"  # this program's, its writer long gone
    dead.write_text("left by a killed import")
    assert main(["import", str(lab / "P1FL1.csv"), "-o", str(out / "P1FL1.mcap")]) == 0
    assert (out / ".draft.tmp").read_text() == "the user's"
    assert not dead.exists()
    assert (out / "P1FL1.mcap").is_file()
