"""Opening a viewer on a stage's output: the folder is checked first, and a missing viewer is a short error."""

import pytest
import rerun as rr

from pipeline.cli import main


def test_no_viewer_on_the_machine_is_exit_2_pointing_at_save(tmp_path, monkeypatch, capsys):
    """A headless machine (no `rerun` executable) was a RuntimeError traceback, exit 1."""

    def no_viewer(self, *args, **kwargs):
        raise RuntimeError("Failed to find Rerun Viewer executable in PATH.\n\n    You can install ...")

    monkeypatch.setattr(rr.RecordingStream, "spawn", no_viewer)
    (tmp_path / "learn_metrics.json").write_text("{}")
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "cannot open a Rerun viewer (Failed to find Rerun Viewer executable in PATH.)" in err
    assert "--save FILE.rrd" in err and len(err.strip().splitlines()) == 1


def test_a_missing_folder_is_named_before_any_viewer_is_looked_for(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(rr.RecordingStream, "spawn", lambda self, *a, **k: pytest.fail("spawned a viewer"))
    assert main(["view", str(tmp_path / "nowhere")]) == 2
    assert f"{tmp_path / 'nowhere'}: no such directory" in capsys.readouterr().err
