"""The parameters file as every stage reads it: the shared ``parallel`` section is checked by each stage."""

import pytest
import yaml

from pipeline.cli import main
from pipeline.errors import InputError
from tests.conftest import REPO


def test_a_wrong_typed_parallel_key_is_named_also_by_a_stage_that_runs_no_tasks(tmp_path, capsys):
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    params["parallel"] = {"executor": 3}
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    argv = ["predict", str(tmp_path / "segment"), str(tmp_path / "learn"), "-o", str(tmp_path / "out")]
    assert main([*argv, "--params", str(tmp_path / "params.yaml")]) == 2
    err = capsys.readouterr().err
    assert "params.yaml: parallel.executor: expected one of 'local', 'dask', got 3" in err


def test_a_misspelt_section_is_named_not_ignored(tmp_path, capsys):
    """`ingset:` was ignored: the stage ran at its defaults and exited 0."""
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    params["smaple"] = params.pop("sample")
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    argv = ["sample", str(tmp_path / "segment"), "-o", str(tmp_path / "out")]
    assert main([*argv, "--params", str(tmp_path / "params.yaml")]) == 2
    err = capsys.readouterr().err
    assert "params.yaml: unknown section(s) smaple; known: parallel, ingest, retarget, segment, sample," in err
    assert not (tmp_path / "out").exists()


def test_an_unknown_key_of_a_stage_without_parameters_says_it_has_none(tmp_path, capsys):
    assert main(["ingest", str(tmp_path / "a.mcap"), "-o", str(tmp_path / "out"), "--set", "workers=2"]) == 2
    err = capsys.readouterr().err
    assert "--set: unknown parameter(s) workers for stage 'ingest'; known: none, it has no parameters" in err


def test_a_set_key_may_name_its_section():
    """`--set learn.holdout=0.5` was refused as an unknown parameter 'learn.holdout'."""
    from pipeline.io.params_spec import stage_defaults
    from pipeline.stages.params import resolve

    params = resolve(stage_defaults("learn"), None, "learn", ["learn.holdout=0.5", "planner.stomp_iterations=7"])
    assert params["holdout"] == 0.5 and params["stomp_iterations"] == 7
    with pytest.raises(InputError, match=r"--set: learn\.holdout: expected a number in \[0, 1\], got 'abc'"):
        resolve(stage_defaults("learn"), None, "learn", ["learn.holdout=abc"])
    with pytest.raises(InputError, match=r"unknown parameter\(s\) sample\.k for stage 'learn'"):
        resolve(stage_defaults("learn"), None, "learn", ["sample.k=3"])
