"""pipeline.Cost: the gradient against finite differences, the docstring example, the file's refusals."""

import doctest

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import pipeline.cost
from pipeline import Cost
from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES, NF, trajectory_features, waypoint_cost
from pipeline.human.body import Body
from pipeline.human.joints import JOINT_INDEX, LOWER, NQ, REST, UPPER

PARTNER = REST + np.r_[0.8, 0.1, 0.0, np.pi, 0.0, 0.0, np.zeros(9)]


def _random_cost(seed: int) -> Cost:
    rng = np.random.default_rng(seed)
    return Cost(
        rng.dirichlet(np.ones(NF)),
        rng.uniform(0.2, 5.0, NF),
        np.ones(NF, dtype=bool),
        Body.from_stature(rng.uniform(1.5, 1.95)),
    )


#: the largest offset of each coordinate from rest in _near_rest: 30 % of the way to its nearer limit
SCALE = 0.3 * np.minimum(REST - LOWER, UPPER - REST).clip(max=1.0)
SHOULDER = JOINT_INDEX["shoulder_flexion"]


def _near_rest(coefficients: np.ndarray, n: int) -> np.ndarray:
    """A smooth trajectory (n, 15) about the rest posture, inside the joint limits, q = rest + a + b s +
    c sin(π s) over s in [0, 1], with the shoulder always flexing: C has kinks where two waypoints (or their
    wrists) coincide, as the length features' norm has at 0, and a finite difference there measures the kink."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    a, b, c = coefficients.reshape(3, NQ) * SCALE
    b[SHOULDER] = 0.2 + abs(b[SHOULDER])
    return REST + a + b * s + c * np.sin(np.pi * s)


@settings(max_examples=12, deadline=None)
@given(
    coefficients=st.lists(st.floats(-1.0, 1.0), min_size=3 * NQ, max_size=3 * NQ),
    n=st.integers(2, 9),
    dt=st.floats(0.01, 0.1),
    partner=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_gradient_matches_finite_differences_of_the_cost(coefficients, n, dt, partner, seed):
    cost = _random_cost(seed)
    xi = _near_rest(np.array(coefficients), n)
    ctx = cost.context(passive_q=PARTNER if partner else None)
    grad = cost.gradient(xi, ctx, dt)
    h = pipeline.cost.GRADIENT_STEP
    fd = np.zeros_like(xi)
    for i in range(n):
        for j in range(NQ):
            up, down = xi.copy(), xi.copy()
            up[i, j] += h
            down[i, j] -= h
            fd[i, j] = (cost(up, ctx, dt) - cost(down, ctx, dt)) / (2 * h)
    assert grad.shape == (n, NQ)
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_cost_is_the_weighted_sum_of_normalised_features_the_planner_minimises():
    cost = _random_cost(3)
    xi = _near_rest(np.random.default_rng(4).uniform(-1, 1, 3 * NQ), 30)
    ctx = cost.context(passive_q=PARTNER)
    phi = trajectory_features(xi[None], ctx, 0.05)[0]
    expected = float(np.sum(cost.weights * phi / cost.normaliser))
    assert cost(xi, ctx, 0.05) == pytest.approx(expected, rel=1e-12)
    # pipeline.planning.reach plans under waypoint_cost(w / normaliser): the same number, summed over waypoints
    assert cost(xi, ctx, 0.05) == pytest.approx(
        waypoint_cost(cost.weights / cost.normaliser, ctx, 0.05)(xi[None]).sum(), rel=1e-12
    )
    assert expected > 0


def test_docstring_example_runs():
    result = doctest.testmod(pipeline.cost, verbose=False)
    assert result.attempted >= 5 and result.failed == 0


def test_save_then_load_gives_the_same_cost(tmp_path):
    cost = _random_cost(7)
    cost.save(tmp_path / "cost.yaml")
    loaded = Cost.load(tmp_path / "cost.yaml")
    np.testing.assert_array_equal(loaded.weights, cost.weights)
    np.testing.assert_array_equal(loaded.normaliser, cost.normaliser)
    np.testing.assert_array_equal(loaded.identifiable, cost.identifiable)
    assert loaded.body == cost.body


def test_the_body_is_the_active_persons_in_the_context():
    tall, short = Cost.uniform(Body.from_stature(1.95)), Cost.uniform(Body.from_stature(1.55))
    xi = _near_rest(np.full(3 * NQ, 0.5), 10)
    assert tall(xi, tall.context(PARTNER), 0.05) != pytest.approx(tall(xi, short.context(PARTNER), 0.05), rel=1e-6)


def _doc() -> dict:
    return Cost.uniform().to_dict()


def _broken(change) -> str:
    doc = _doc()
    change(doc)
    return yaml.safe_dump(doc)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("body"), "missing field 'body'"),
        (lambda d: d.pop("features_version"), "missing field 'features_version'"),
        (lambda d: d["features"][3].pop("normaliser"), "features[3]: missing field 'normaliser'"),
        (lambda d: d["features"].pop(), f"missing feature(s) {FEATURE_NAMES[-1]}"),
        (lambda d: d["body"].pop("forearm"), "missing field 'body.forearm'"),
        (
            lambda d: d["features"][0].update(name="distance/nose-nose"),
            "'distance/nose-nose' is unknown to features version",
        ),
        (lambda d: d["features"][5].update(weight=-0.1), f"({FEATURE_NAMES[5]}).weight: expected a finite number ≥ 0"),
        (
            lambda d: d["features"][5].update(normaliser=0.0),
            f"({FEATURE_NAMES[5]}).normaliser: expected a finite number > 0",
        ),
        (lambda d: d["features"][2].update(identifiable="yes"), f"({FEATURE_NAMES[2]}).identifiable"),
        (lambda d: d["features"].append(dict(d["features"][0])), f"feature {FEATURE_NAMES[0]!r} given twice"),
        (lambda d: d.update(features_version="0"), "features_version '0'"),
        (lambda d: d.update(format="something else"), "format/format_version"),
    ],
)
def test_a_bad_cost_file_is_refused_naming_the_field(tmp_path, change, message):
    path = tmp_path / "cost.yaml"
    path.write_text(_broken(change))
    with pytest.raises(InputError) as error:
        Cost.load(path)
    assert str(path) in str(error.value) and message in str(error.value)


def test_an_alias_bomb_is_refused(tmp_path):
    levels = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    levels += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]" for k in range(1, 9)]
    path = tmp_path / "cost.yaml"
    path.write_text("\n".join(levels) + "\nformat: *a8\n")
    with pytest.raises(InputError, match="aliases expand to more than"):
        Cost.load(path)


def test_a_trajectory_of_the_wrong_shape_is_refused():
    cost = Cost.uniform()
    with pytest.raises(InputError, match=r"shape \(waypoints, 15\)"):
        cost(np.zeros((10, 14)), cost.context(), 0.05)
