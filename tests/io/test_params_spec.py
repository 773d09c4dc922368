"""Stage parameters are checked by type and range where they are read; the error names source and key."""

from __future__ import annotations

from dataclasses import fields

import pytest
import yaml

from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.io import params_spec
from pipeline.planning.settings import PLANNER_DEFAULTS
from pipeline.retarget.settings import CalibrationParams
from pipeline.segment.settings import DetectionSettings, SegmentSettings
from pipeline.stages.params import resolve
from tests.conftest import REPO


def _stage_defaults(section: str) -> dict:
    import importlib

    return importlib.import_module(f"pipeline.stages.{section}").DEFAULTS


@pytest.mark.parametrize("stage", ["retarget", "segment", "sample", "learn", "evaluate", "predict"])
def test_each_spec_states_the_stages_keys_and_defaults(stage):
    assert params_spec.stage_defaults(stage) == _stage_defaults(stage)


def test_params_yaml_lists_every_parameter_at_its_default():
    """params.yaml is the whole truth: every section of the spec, every key, the spec's default (checked as
    the stages check it, so [2, 6] is the tuple (2, 6)); nothing the spec does not know."""
    sections = yaml.safe_load((REPO / "params.yaml").read_text())
    assert set(sections) == set(params_spec.SPECS)
    for section, values in sections.items():
        values = values or {}
        # a parallel stage's executor and scheduler are stated once, in the `parallel` section it reads first
        shared = set(params_spec.defaults("parallel")) if section != "parallel" else set()
        assert set(values) == set(params_spec.defaults(section)) - shared, section
        checked = {k: params_spec.check_value(section, k, v) for k, v in values.items()}
        stated = {k: v for k, v in params_spec.defaults(section).items() if k not in shared}
        assert {k: v for k, v in params_spec.check_section(section, checked).items() if k not in shared} == stated


def test_defaults_come_from_the_settings_dataclasses():
    """The spec states no default the science's settings state: it reads them, with their kinds."""
    assert params_spec.defaults("segment")["step"] == SegmentSettings().step
    assert params_spec.defaults("segment")["cutoff_hz"] == DetectionSettings().cutoff_hz
    assert params_spec.defaults("retarget")["window_s"] == CalibrationParams().window_s
    assert params_spec.defaults("planner") == PLANNER_DEFAULTS
    meta = {f.name: f.metadata for f in fields(params_spec.SPECS["retarget"])}
    assert meta["move_markers"]["kind"] is bool and meta["threads"]["kind"] is int
    assert meta["max_gap_s"]["kind"] is float and meta["max_gap_s"]["hi"] == 60


def test_learn_and_evaluate_read_the_shared_planner_section(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("planner:\n  stomp_iterations: 7\nevaluate:\n  max_demos: 3\nlearn:\n  seed: 4\n")
    evaluate = resolve(_stage_defaults("evaluate"), path, "evaluate", ["polish_iterations=9"])
    learn = resolve(_stage_defaults("learn"), path, "learn", [])
    assert (evaluate["stomp_iterations"], evaluate["polish_iterations"], evaluate["max_demos"]) == (7, 9, 3)
    assert (learn["stomp_iterations"], learn["seed"]) == (7, 4)
    path.write_text("evaluate:\n  stomp_iterations: 7\n")  # the planner's keys live in its own section
    with pytest.raises(InputError, match=f"{path}: unknown parameter\\(s\\) stomp_iterations for stage 'evaluate'"):
        resolve(_stage_defaults("evaluate"), path, "evaluate", [])
    path.write_text("planner:\n  max_demos: 3\n")
    with pytest.raises(InputError, match="unknown parameter\\(s\\) max_demos for section 'planner'"):
        resolve(_stage_defaults("evaluate"), path, "evaluate", [])
    with pytest.raises(InputError, match="--set: planner.stomp_rollouts: expected a whole number"):
        resolve(_stage_defaults("learn"), None, "learn", ["stomp_rollouts=0"])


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
        ("evaluate", "stomp_rollouts=0", "planner.stomp_rollouts: expected a whole number in \\[6, 10000\\], got 0"),
        # STOMP refused these only once planning started (learn: after 20 s of multi-start search)
        ("learn", "stomp_iterations=0", "planner.stomp_iterations: expected a whole number in \\[1, 100000\\], got 0"),
        ("evaluate", "stomp_rollouts=5", "planner.stomp_rollouts: expected a whole number in \\[6, 10000\\], got 5"),
        ("predict", "stomp_rollouts=3", "predict.stomp_rollouts: expected a whole number in \\[6, 10000\\], got 3"),
        ("learn", "trim=[2, -1]", "learn.trim: expected a list of 2 whole numbers, each >= 0, got \\[2, -1\\]"),
        ("learn", "method=gradient", "learn.method: expected one of 'matching', 'pi_irl', got 'gradient'"),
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
    assert resolve({"x": "anything"}, None, "report", ["x=[1, 2]"]) == {"x": [1, 2]}


def test_the_command_line_exits_2_naming_the_key(tmp_path, capsys):
    code = main(["sample", str(tmp_path), "-o", str(tmp_path / "o"), "--set", "k=-5"])
    err = capsys.readouterr().err
    assert code == 2 and "sample.k: expected a whole number in [1, 10000], got -5" in err and "Traceback" not in err


def test_the_fewest_stomp_rollouts_are_one_more_than_stomp_reuses():
    from pipeline.io.params_spec import MIN_STOMP_ROLLOUTS
    from pipeline.planning.stomp import StompSettings

    assert MIN_STOMP_ROLLOUTS == StompSettings().n_reuse + 1
    StompSettings(n_rollouts=MIN_STOMP_ROLLOUTS)  # accepted
    with pytest.raises(InputError, match="n_reuse"):
        StompSettings(n_rollouts=MIN_STOMP_ROLLOUTS - 1)
