import json
from dataclasses import replace

import numpy as np
import pytest
from mcap.reader import make_reader
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.cli import main
from pipeline.features import FEATURE_NAMES
from pipeline.human.kinematics import POINT_INDEX, forward_kinematics
from pipeline.planning import StompSettings
from pipeline.retarget.frames import frame_points
from pipeline.synth.markers import model_point_markers
from pipeline.synth.session import TRUE_WEIGHTS, SessionSettings, generate_session
from tests.conftest import FIXTURES

TINY = SessionSettings(n_reaches=3, stomp=StompSettings(n_iterations=10), polish_iterations=5)


@pytest.fixture(scope="module")
def session():
    return generate_session(7, TINY, model_point_markers())


def test_same_seed_same_session(session):
    again = generate_session(7, TINY, model_point_markers())
    for p in session.q:
        assert_array_equal(session.q[p], again.q[p])
        assert_array_equal(session.markers[p][1], again.markers[p][1])
    assert [r.frame_start for r in session.reaches] == [r.frame_start for r in again.reaches]


def test_reaches_alternate_run_from_rest_and_end_on_the_object(session):
    assert [r.active for r in session.reaches] == ["alice", "bob", "alice"]
    for r in session.reaches:
        q = session.q[r.active]
        assert_allclose(q[r.frame_start - 1], q[r.frame_start])  # at rest when the reach starts
        hand = forward_kinematics(q[r.frame_end], session.bodies[r.active])[0][POINT_INDEX["hand_r"]]
        assert np.linalg.norm(hand - session.objects[r.object]) < 0.005
        assert r.cost <= r.initial_cost and r.limit_excess <= 0.0


def test_markers_carry_2_mm_noise_and_some_occlusions(session):
    markerset = model_point_markers()
    frames = np.array([m.frame for m in markerset.markers])
    for p, (_names, xyz) in session.markers.items():
        offsets = np.array([m.offset(session.bodies[p]) for m in markerset.markers])
        clean = frame_points(session.q[p], session.bodies[p], frames, offsets)
        noise = (xyz - clean)[~np.isnan(xyz)]
        assert 0.0018 < noise.std() < 0.0022
    assert sum(np.isnan(xyz).any(axis=-1).sum() for _, xyz in session.markers.values()) > 0


def test_cli_writes_mcap_with_manifest_and_truth(tmp_path):
    log = tmp_path / "s.mcap"
    assert main(["synth", "-o", str(log), "--seed", "3", "--reaches", "2", "--markerset", "model"]) == 0
    truth = json.loads((tmp_path / "s.truth.json").read_text())
    assert list(truth["weights"]) == list(FEATURE_NAMES)
    assert len(truth["reaches"]) == 2 and (tmp_path / "s.truth.parquet").is_file()
    assert (tmp_path / "s.plans.parquet").is_file()
    with open(log, "rb") as f:
        reader = make_reader(f)
        topics = {c.topic for c in reader.get_summary().channels.values()}
        metadata = {m.name for m in reader.iter_metadata()}
    assert {"/markers", "/rigid_bodies"} <= topics
    assert "mocap-ioc/manifest" in metadata


def test_fixtures_are_small_and_planned_under_the_known_weights():
    logs = sorted(FIXTURES.glob("*.mcap"))
    assert len(logs) == 2
    assert sum(p.stat().st_size for p in FIXTURES.iterdir()) <= 5 * 2**20
    for log in logs:
        truth = json.loads(log.with_name(log.stem + ".truth.json").read_text())
        assert {k: v for k, v in truth["weights"].items() if v} == TRUE_WEIGHTS
        assert len(truth["reaches"]) >= 10
        # polished to stationary points of their cost, within the joint limits
        assert max(r["grad_norm"] for r in truth["reaches"]) < 0.05
        assert max(r["limit_excess"] for r in truth["reaches"]) <= 0.0
        assert log.with_name(log.stem + ".plans.parquet").is_file()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--reaches", "0"], "--reaches 0"),
        (["--seed", "-1"], "--seed -1: expected a whole number >= 0"),  # was a ValueError traceback from numpy
        (["--rate", "0"], "--rate 0.0"),
        (["--max-cross-body", "-5", "--polish", "0"], "max_cross_body_m"),
    ],
)
def test_cli_bad_parameters_exit_2_naming_them(tmp_path, capsys, extra, message):
    log = tmp_path / "s.mcap"
    assert main(["synth", "-o", str(log), "--seed", "2", "--reaches", "1", *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and not log.exists()


def test_the_right_hand_keeps_to_its_side_when_asked():
    """max_cross_body_m = 0: every reach is to an object on the reacher's right of their pelvis (alice faces +x,
    bob −x), and the truth records the rule; a bound no object reaches draws the same session as none."""
    settings = SessionSettings(n_reaches=4, stomp=StompSettings(n_iterations=2), polish_iterations=0, ablation=False)
    free = generate_session(2, settings, model_point_markers())
    kept = generate_session(2, replace(settings, max_cross_body_m=0.0), model_point_markers())
    for r in kept.reaches:
        pelvis = kept.q[r.active][r.frame_start]
        left = np.array([-np.sin(pelvis[3]), np.cos(pelvis[3])])
        assert (kept.objects[r.object][:2] - pelvis[:2]) @ left <= 0.0, r
    assert kept.truth()["max_cross_body_m"] == 0.0 and free.truth()["max_cross_body_m"] is None
    # seed 2 puts objects across alice's body, and she reaches for one of them unless told not to
    assert [r.object for r in kept.reaches] != [r.object for r in free.reaches]
    wide = generate_session(2, replace(settings, max_cross_body_m=10.0), model_point_markers())
    for p in free.q:
        assert_array_equal(wide.q[p], free.q[p])
