"""`mocap-ioc experiment`: arguments refused before the inputs are read and the baselines planned."""

import pytest

from pipeline.cli import main


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--sizes", "0"], "--sizes: expected training sizes ≥ 1, got '0'"),
        (["--sizes=5,-3"], "--sizes: expected training sizes ≥ 1, got '5,-3'"),
        (["--repeats", "0"], "--repeats: expected ≥ 1, got 0"),
    ],
)
def test_curve_refuses_bad_sizes_and_repeats_before_reading_anything(tmp_path, capsys, extra, message):
    """The segment and sample folders do not exist: the error is the argument's, so it came first."""
    argv = ["experiment", "curve", str(tmp_path / "segment"), str(tmp_path / "sample"), "--out", str(tmp_path / "o")]
    assert main([*argv, *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["recovery", "--sigma", "-1"], "--sigma: expected a fraction of each joint's range in (0, 1], got -1"),
        (["recovery", "--sigma", "nan"], "--sigma: expected a fraction of each joint's range in (0, 1], got nan"),
        (["acceptance", "--methods", "matching,foo"], "--methods: learn.method: expected one of 'matching', 'pi_irl'"),
    ],
)
def test_recovery_and_acceptance_refuse_bad_arguments_before_any_work(tmp_path, capsys, argv, message):
    """--sigma -1 was refused by the sampler after 12 s of plans, naming an array; --methods foo only after the
    fixture run's tables were looked for (here they do not exist: the argument's error came first)."""
    extra = ["--ingest", str(tmp_path / "i"), "--retarget", str(tmp_path / "r")] if argv[0] == "acceptance" else []
    assert main(["experiment", *argv, "--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
