"""PI-IRL: the loss and its gradient, the fit, and recovery of a known cost from locally optimal demos."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from pipeline.errors import InputError
from pipeline.ioc import (
    DEFAULT_LAM,
    difference_normaliser,
    feature_differences,
    loss_and_gradient,
    negative_log_likelihood,
    pi_irl,
    pi_irl_from_differences,
    select_lambda,
)
from pipeline.ioc.synthetic import locally_optimal_problem


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


def _recovery(problem, result) -> float:
    """Cosine between learned and true weights in normalised units, on the identifiable features."""
    truth = problem.true_weights * result.normaliser
    return _cosine(result.weights[result.identifiable], truth[result.identifiable])


def _naive_loss(w: np.ndarray, delta_phi: np.ndarray, lam: float) -> float:
    return float(np.log1p(np.exp(-delta_phi @ w).sum(axis=1)).sum() + lam * w.sum())


# --- loss and gradient -------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    n_demos=st.integers(1, 4),
    n_samples=st.integers(1, 25),
    n_features=st.integers(1, 6),
    seed=st.integers(0, 2**32 - 1),
    log_scale=st.floats(-1.0, 1.0),
    lam=st.floats(0.0, 3.0),
)
def test_gradient_matches_central_differences(n_demos, n_samples, n_features, seed, log_scale, lam):
    rng = np.random.default_rng(seed)
    delta_phi = 10.0**log_scale * rng.standard_normal((n_demos, n_samples, n_features))
    w = rng.uniform(0.1, 2.0, n_features)
    _, gradient = loss_and_gradient(w, delta_phi, lam)
    step = 1e-6
    numeric = np.array(
        [
            (loss_and_gradient(w + step * e, delta_phi, lam)[0] - loss_and_gradient(w - step * e, delta_phi, lam)[0])
            / (2 * step)
            for e in np.eye(n_features)
        ]
    )
    assert_allclose(gradient, numeric, rtol=1e-5, atol=1e-6)


def test_loss_is_the_log_likelihood_with_the_demonstration_in_the_partition():
    rng = np.random.default_rng(1)
    delta_phi = rng.standard_normal((3, 7, 4))
    w = rng.uniform(0.0, 1.0, 4)
    loss, _ = loss_and_gradient(w, delta_phi, 0.5)
    assert_allclose(loss, _naive_loss(w, delta_phi, 0.5), rtol=1e-12)
    assert_allclose(negative_log_likelihood(w, delta_phi), _naive_loss(w, delta_phi, 0.0) / 3, rtol=1e-12)


def test_loss_stays_finite_where_the_exponentials_overflow():
    delta_phi = np.array([[[-1000.0], [-999.0], [5.0]]])
    loss, gradient = loss_and_gradient(np.array([1.0]), delta_phi, 0.0)
    # log(1 + e^1000 + e^999 + e^-5) = 1000 + log(1 + e^-1) up to e^-1000.
    assert_allclose(loss, 1000.0 + np.log1p(np.exp(-1.0)), rtol=1e-14)
    assert_allclose(gradient, [(1000.0 + 999.0 * np.exp(-1.0)) / (1.0 + np.exp(-1.0))], rtol=1e-12)


def test_feature_differences_subtract_sample_zero():
    phi = np.arange(2 * 4 * 3, dtype=float).reshape(2, 4, 3) ** 1.5
    delta = feature_differences(phi)
    assert delta.shape == (2, 3, 3)
    assert_allclose(delta[1, 2], phi[1, 3] - phi[1, 0])


# --- normaliser --------------------------------------------------------------------------------


def test_normaliser_is_the_rms_of_the_differences_and_flags_constant_features():
    delta_phi = np.zeros((2, 3, 3))
    delta_phi[..., 0] = 2.0  # the same shift in every sample still changes the likelihood
    delta_phi[..., 1] = [[1.0, -1.0, 3.0], [0.0, 0.0, 1.0]]
    normaliser, identifiable = difference_normaliser(delta_phi)
    assert_allclose(normaliser, [2.0, np.sqrt(12.0 / 6.0), 1.0])
    assert_array_equal(identifiable, [True, True, False])


# --- the fit -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def problem():
    return locally_optimal_problem(np.random.default_rng(7), n_demos=20, n_samples=300, sigma=0.05)


def test_fit_converges_to_the_minimum_of_the_convex_loss(problem):
    result = pi_irl_from_differences(problem.delta_phi, scale="l1")
    assert result.converged, result.message
    assert result.grad_norm < 1e-6
    normalised = problem.delta_phi / result.normaliser
    loss_at_fit, _ = loss_and_gradient(result.weights, normalised, result.lam_total)
    assert_allclose(result.loss, loss_at_fit, rtol=1e-12)

    rng = np.random.default_rng(0)
    around = result.weights * rng.uniform(0.5, 1.5, (200, result.weights.size))
    anywhere = rng.exponential(result.temperature / result.weights.size, (200, result.weights.size))
    for w in np.vstack([around, anywhere]):
        w[~result.identifiable] = 0.0
        assert loss_and_gradient(w, normalised, result.lam_total)[0] >= result.loss - 1e-9 * abs(result.loss)


def test_simplex_scale_reports_the_direction_of_the_l1_fit(problem):
    simplex = pi_irl_from_differences(problem.delta_phi, scale="simplex")
    l1 = pi_irl_from_differences(problem.delta_phi, scale="l1")
    assert_allclose(simplex.weights.sum(), 1.0)
    assert_allclose(l1.weights.sum(), l1.temperature)
    assert_allclose(simplex.weights * simplex.temperature, l1.weights)
    assert_allclose(simplex.weights_original, simplex.weights / simplex.normaliser)


def test_lambda_is_a_fraction_of_the_lambda_where_zero_weights_are_optimal(problem):
    assert pi_irl_from_differences(problem.delta_phi, lam=1.01).temperature == 0.0
    assert pi_irl_from_differences(problem.delta_phi, lam=0.9).temperature > 0.0


def test_same_input_gives_the_same_output(problem):
    phi = np.concatenate([np.zeros((20, 1, 8)), problem.delta_phi], axis=1)
    for kwargs in ({}, {"lam": [1e-1, 1e-3], "seed": 3}):
        first, second = pi_irl(phi, **kwargs), pi_irl(phi.copy(), **kwargs)
        for field in first.__dataclass_fields__:
            assert_array_equal(getattr(first, field), getattr(second, field), err_msg=field)


# --- recovery of a known cost ------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("suboptimality", [0.0, 0.03])
def test_recovers_the_direction_of_a_known_cost_from_locally_optimal_demos(seed, suboptimality):
    problem = locally_optimal_problem(
        np.random.default_rng(seed),
        n_demos=20,
        n_samples=300,
        n_features=8,
        sigma=0.05,
        suboptimality=suboptimality,
    )
    result = pi_irl_from_differences(problem.delta_phi)
    assert result.converged, result.message
    assert _recovery(problem, result) >= 0.95
    # The bar means something: weights spread evenly over the identifiable features miss it.
    uniform = result.identifiable.astype(float)
    truth = problem.true_weights * result.normaliser
    assert _cosine(uniform[result.identifiable], truth[result.identifiable]) < 0.95


def test_large_lambda_collapses_the_direction():
    """The DESIGN's failure mode: a cold fit sees only each feature's mean increase."""
    problem = locally_optimal_problem(np.random.default_rng(0), n_demos=20, n_samples=300, sigma=0.05)
    cold = pi_irl_from_differences(problem.delta_phi, lam=0.3)
    hot = pi_irl_from_differences(problem.delta_phi, lam=DEFAULT_LAM)
    assert _recovery(problem, cold) < 0.9 < _recovery(problem, hot)


def test_feature_that_never_changes_is_not_identifiable_and_gets_no_weight():
    problem = locally_optimal_problem(np.random.default_rng(3), n_demos=20, n_samples=300, n_constant=2)
    result = pi_irl_from_differences(problem.delta_phi)
    assert_array_equal(result.identifiable, [True] * 6 + [False] * 2)
    assert problem.true_weights[6:].min() > 0  # a true weight exists, the data cannot see it
    assert_array_equal(result.weights[6:], 0.0)
    assert_array_equal(result.weights_original[6:], 0.0)
    assert_array_equal(result.normaliser[6:], 1.0)


def test_normalising_features_recovers_at_least_as_well_when_units_differ():
    normalised, raw = [], []
    for seed in range(8):
        problem = locally_optimal_problem(np.random.default_rng(seed), n_demos=20, n_samples=300, unit_spread=3.0)
        fit = pi_irl_from_differences(problem.delta_phi)
        fit_raw = pi_irl_from_differences(problem.delta_phi, normalise=False)
        truth = (problem.true_weights * fit.normaliser)[fit.identifiable]
        normalised.append(_recovery(problem, fit))
        raw.append(_cosine((fit_raw.weights_original * fit.normaliser)[fit.identifiable], truth))
    assert np.all(np.array(normalised) >= np.array(raw) - 1e-3)
    assert min(raw) < 0.9 and min(normalised) >= 0.95


# --- choosing λ by held-out likelihood ---------------------------------------------------------


def test_select_lambda_scores_every_candidate_on_held_out_demonstrations(problem):
    phi = np.concatenate([np.zeros((20, 1, 8)), problem.delta_phi], axis=1)
    lams = [1.5, 1e-1, 1e-3]
    selection = select_lambda(phi, lams, holdout=0.25, seed=0)
    assert_array_equal(selection.lams, lams)
    # λ above λ_max gives w = 0, whose likelihood is uniform over the demonstration and its K samples.
    assert_allclose(selection.heldout_nll[0], np.log(301.0))
    assert selection.lam == 1e-3 and selection.heldout_nll[2] < selection.heldout_nll[1] < np.log(301.0)
    result = pi_irl(phi, lam=lams)
    assert result.lam == selection.lam and result.heldout_nll == selection.heldout_nll[2]


# --- bad input ---------------------------------------------------------------------------------


def test_bad_input_names_the_field():
    with pytest.raises(InputError, match="phi: expected shape"):
        pi_irl(np.zeros((3, 1, 2)))
    phi = np.zeros((2, 4, 3))
    phi[1, 2, 0] = np.nan
    with pytest.raises(InputError, match="demonstration 1, sample 2, feature 0"):
        pi_irl(phi)
    delta_phi = np.ones((30, 300, 34))  # the check runs by blocks of 24 such demonstrations
    delta_phi[27, 5, 33] = np.inf
    with pytest.raises(InputError, match="delta_phi: non-finite value at demonstration 27, sample 5, feature 33"):
        pi_irl_from_differences(delta_phi)
    with pytest.raises(InputError, match="delta_phi: no feature changes across the samples"):
        pi_irl(np.ones((2, 4, 3)))  # every sample is its demonstration
    with pytest.raises(InputError, match="lam"):
        pi_irl(np.ones((2, 4, 3)), lam=-1.0)
    with pytest.raises(InputError, match="scale"):
        pi_irl(np.ones((2, 4, 3)), scale="sphere")
    with pytest.raises(InputError, match="holdout"):
        pi_irl(np.arange(24.0).reshape(2, 4, 3), holdout=0.1)  # features that change: the split is what is refused


def test_identifiability_is_judged_per_feature_not_against_other_units():
    rng = np.random.default_rng(0)
    phi = np.zeros((3, 11, 3))
    phi[..., 0] = 1e9 + rng.normal(scale=1e6, size=(3, 11))  # a jerk-like feature, huge changes
    phi[..., 1] = 0.5 + rng.normal(scale=1e-7, size=(3, 11))  # a distance-like feature, tiny changes
    phi[..., 2] = 0.25  # never changes
    result = pi_irl(phi)
    assert_array_equal(result.identifiable, [True, True, False])
