"""Stage parameters are checked by type and range where they are read; the error names source and key."""

from __future__ import annotations

import pytest

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.io import params_spec
from pipeline.stages.params import resolve


def _stage_defaults(section: str) -> dict:
    import importlib

    return importlib.import_module(f"pipeline.stages.{section}").DEFAULTS


@pytest.mark.parametrize("section", ["retarget", "segment", "sample", "evaluate", "predict"])
def test_each_spec_states_the_stages_keys_and_defaults(section):
    assert params_spec.defaults(section) == _stage_defaults(section)


@pytest.mark.parametrize(
    "section, override, match",
    [
        ("sample", "k=abc", "--set: sample.k: expected a whole number in \\[1, 10000\\], got 'abc'"),
        ("sample", "k=-5", "sample.k: expected a whole number in \\[1, 10000\\], got -5"),
        ("sample", "k=1e8", "sample.k: expected a whole number in \\[1, 10000\\], got '1e8'"),
        ("sample", "k=2.5", "sample.k: .* got 2.5"),
        ("sample", "k=true", "sample.k: .* got True"),
        ("sample", "chunk=0", "sample.chunk: expected a whole number in \\[1, 10000\\], got 0"),
        ("sample", "sigma=.nan", "sample.sigma: expected a number in \\(0, 1\\], got nan"),
        ("sample", "joints=arms", "sample.joints: expected one of 'body', 'all', got 'arms'"),
        ("sample", "n_modes=0", "sample.n_modes: expected a whole number >= 1 or null, got 0"),
        ("sample", "seed=-1", "sample.seed: expected a whole number >= 0, got -1"),
        ("segment", "step=0", "segment.step: expected a whole number >= 1, got 0"),
        ("segment", "speed_point=wrist", "segment.speed_point: expected one of .*wrist_r.*, got 'wrist'"),
        ("segment", "speed_off=0.5", "segment.speed_off: must be below segment.speed_on"),
        ("retarget", "max_rms_m=-1", "retarget.max_rms_m: expected a number in \\(0, 1\\], got -1"),
        ("retarget", "min_seen_fraction=1.5", "retarget.min_seen_fraction: expected a number in \\[0, 1\\], got 1.5"),
        ("retarget", "move_markers=yes please", "retarget.move_markers: expected true or false"),
        ("evaluate", "stomp_rollouts=0", "evaluate.stomp_rollouts: expected a whole number in \\[1, 10000\\], got 0"),
        ("evaluate", "max_demos=ten", "evaluate.max_demos: expected a whole number >= 1, got 'ten'"),
    ],
)
def test_bad_values_are_refused_by_key(section, override, match):
    with pytest.raises(InputError, match=match):
        resolve(_stage_defaults(section), None, section, [override])


def test_a_bad_value_in_the_file_names_the_file(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("sample:\n  k: lots\n")
    with pytest.raises(InputError, match=f"{path}: sample.k: expected a whole number"):
        resolve(_stage_defaults("sample"), path, "sample", [])


def test_a_task_too_large_to_hold_is_refused():
    with pytest.raises(InputError, match="sample.chunk: 1000 demos × k = 10000 samples"):
        resolve(_stage_defaults("sample"), None, "sample", ["k=10000", "chunk=1000"])


def test_good_values_are_normalised():
    params = resolve(_stage_defaults("sample"), None, "sample", ["k=1e3", "sigma=1", "n_modes=null", "chunk=8.0"])
    assert params["k"] == 1000 and type(params["k"]) is int
    assert params["sigma"] == 1.0 and type(params["sigma"]) is float
    assert params["n_modes"] is None and params["chunk"] == 8
    assert resolve(_stage_defaults("sample"), None, "sample", []) == _stage_defaults("sample")


def test_sections_without_a_spec_pass_unchanged():
    assert resolve({"x": "anything"}, None, "learn", ["x=[1, 2]"]) == {"x": [1, 2]}


def test_the_command_line_exits_2_naming_the_key(tmp_path, capsys):
    code = main(["sample", str(tmp_path), "-o", str(tmp_path / "o"), "--set", "k=-5"])
    err = capsys.readouterr().err
    assert code == 2 and "sample.k: expected a whole number in [1, 10000], got -5" in err and "Traceback" not in err
