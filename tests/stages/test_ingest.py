"""The ingest command: its three outputs and report, its warnings and errors (exit 2), and outputs published all
or nothing, log by log (the tables themselves: tests/io/test_log_ingest.py)."""

from __future__ import annotations

import json

import pytest
import yaml

from pipeline.cli import main
from pipeline.io.log_ingest import ingest
from pipeline.io.store import read_table, table_metadata
from tests.conftest import REAL_FIXTURE
from tests.io.test_log_ingest import FRAMES, PERSON, START, _log, _manifest, _raw_markers_log


def _write_manifest(tmp_path, raw) -> str:
    path = tmp_path / "take.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def test_cli_writes_the_three_outputs(tmp_path, capsys):
    log, manifest = _log(tmp_path), _write_manifest(tmp_path, _manifest())
    out = tmp_path / "out"
    assert main(["ingest", str(log), "--manifest", manifest, "-o", str(out), "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "bodies.parquet",
        "ingest_report.json",
        "markers.parquet",
        "static_markers.parquet",
    ]
    assert read_table(out / "static_markers.parquet", contract="static_markers").num_rows == 0  # no static trial
    markers = read_table(out / "markers.parquet", contract="markers")
    assert markers.num_rows == FRAMES * len(PERSON)
    meta = table_metadata(out / "bodies.parquet")
    assert meta["contract"] == "bodies" and set(meta["inputs"]) == {str(log), manifest}
    assert meta["params"]["manifest"]["units"] == "m"
    assert json.loads((out / "ingest_report.json").read_text())["logs"][0]["frames"] == FRAMES
    assert "warning" not in capsys.readouterr().err


def test_cli_prints_warnings(tmp_path, capsys):
    log = _raw_markers_log(tmp_path / "d.mcap", [START, START], [0.0, 1.0])
    assert main(["ingest", str(log), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    assert "mocap-ioc ingest: warning:" in capsys.readouterr().err


@pytest.mark.parametrize("case", ["bad manifest", "not mcap", "implausible", "missing log"])
def test_cli_bad_input_exits_2_and_leaves_earlier_outputs_untouched(tmp_path, capsys, case):
    out = tmp_path / "out"
    good_log, good_manifest = _log(tmp_path), _write_manifest(tmp_path, _manifest())
    assert main(["ingest", str(good_log), "--manifest", good_manifest, "-o", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    args = {
        "bad manifest": [str(good_log), "--manifest", _write_manifest(tmp_path, {"subjects": "alice"})],
        "not mcap": [str(tmp_path / "take.yaml"), "--manifest", good_manifest],
        "implausible": [str(_log(tmp_path, "mm.mcap", units="mm")), "--manifest", good_manifest],
        "missing log": [str(tmp_path / "nope.mcap")],
    }[case]
    assert main(["ingest", *args, "-o", str(out), "--quiet"]) == 2
    assert "mocap-ioc ingest: error:" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_failure_while_writing_leaves_earlier_outputs_untouched(tmp_path, monkeypatch):
    out = tmp_path / "out"
    log, manifest = _log(tmp_path), _write_manifest(tmp_path, _manifest())
    assert main(["ingest", str(log), "--manifest", manifest, "-o", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    from pipeline.io import store

    def fail(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(store, "_write_file", fail)  # the report, after both tables were staged
    assert main(["ingest", str(_log(tmp_path, "other.mcap")), "-o", str(out), "--quiet"]) == 1
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_each_logs_own_manifest_reaches_retarget_through_the_markers_table(tmp_path):
    # several logs, no --manifest: each take's embedded manifest (stature, mass, measured lengths) is kept

    from pipeline.cli import main
    from pipeline.io.store import table_metadata

    real = REAL_FIXTURE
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


def _two_takes(tmp_path):
    return _log(tmp_path, "a.mcap", embed=_manifest(take="one")), _log(tmp_path, "b.mcap", embed=_manifest(take="two"))


def test_cli_writes_log_by_log_the_bytes_of_the_whole_tables(tmp_path, monkeypatch):
    import tempfile

    from pipeline.stages.ingest import write_outputs

    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))  # where the logs' rows wait
    logs = _two_takes(tmp_path)
    assert main(["ingest", *map(str, logs), "-o", str(tmp_path / "by_log"), "--quiet"]) == 0
    result = ingest(list(logs), None)
    params = {"manifest": None, "manifests": result.manifests}
    write_outputs(result, tmp_path / "whole", params=params, inputs=list(logs))
    names = sorted(p.name for p in (tmp_path / "whole").iterdir())
    assert len(names) == 4 and sorted(p.name for p in (tmp_path / "by_log").iterdir()) == names
    for name in names:
        assert (tmp_path / "by_log" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name
    assert list(scratch.iterdir()) == []


def test_a_failure_after_the_first_log_s_rows_leaves_earlier_outputs_untouched(tmp_path, monkeypatch):
    from pipeline.io import store

    out = tmp_path / "out"
    log, manifest = _log(tmp_path), _write_manifest(tmp_path, _manifest())
    assert main(["ingest", str(log), "--manifest", manifest, "-o", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    checked = []

    def second_markers_part_fails(table, contract, where):
        checked.append(contract)
        if checked.count("markers") == 2:
            raise store.ContractError(f"{where}: take two: broken")

    monkeypatch.setattr(store, "contract_check", second_markers_part_fails)
    assert main(["ingest", *map(str, _two_takes(tmp_path)), "-o", str(out), "--quiet"]) == 2
    assert checked == ["markers", "markers"]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
