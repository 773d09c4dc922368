"""fit_matching end to end on a small problem: the choice among minima, the NLLs, an empty held-out set."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from pipeline.features import FEATURE_NAMES, Context
from pipeline.human.joints import BODY_JOINTS, LOWER, MOTION_RANGE, REST, UPPER
from pipeline.ioc.sampling import PerturbationNoise, perturbation_features
from pipeline.ioc.trajectory_matching import MatchingSettings, Reaches, fit_matching, refinement_reaches
from pipeline.planning.reach import PLANNER_DEFAULTS
from pipeline.stages.learn import DEFAULTS, PLANNER_KEYS


def _reach(seed: int, n: int = 24) -> tuple[np.ndarray, Context]:
    rng = np.random.default_rng(seed)
    goal = REST.copy()
    goal[BODY_JOINTS] += rng.uniform(0.2, 0.5) * (0.5 * (LOWER + UPPER) - REST)[BODY_JOINTS]
    s = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, n))[:, None]
    q = REST + s * (goal - REST)
    q[:, BODY_JOINTS] += rng.normal(0, 0.005, (n, len(BODY_JOINTS)))
    passive = REST.copy()
    passive[0], passive[3] = 1.0, np.pi
    return q, Context(passive_q=passive)


def _problem(n_train: int, n_heldout: int):
    reaches = [_reach(k) for k in range(n_train + n_heldout)]
    sigma = 1e-5 * MOTION_RANGE
    sigma[:6] = 0.0
    rng = np.random.default_rng(0)
    phi = np.stack(
        [
            perturbation_features(q, ctx, 0.05, 8, sigma, rng, PerturbationNoise(len(q), 5, 2))[0]
            for q, ctx in reaches[:n_train]
        ]
    )

    def part(rs, offset):
        return Reaches(
            q=[q for q, _ in rs],
            dt=[0.05] * len(rs),
            ctx=[c for _, c in rs],
            subject=[("take", "A" if (k + offset) % 2 else "B") for k in range(len(rs))],
        )

    return phi, part(reaches[:n_train], 0), part(reaches[n_train:], n_train)


SETTINGS = MatchingSettings(
    trim=(1, 1),
    iterations=5,
    select_tolerance=1.0,
    select_max_reaches=2,
    planner={**PLANNER_DEFAULTS, "stomp_iterations": 5, "polish_iterations": 5},
    refine="none",  # matching alone; the refinement on the plans has its own tests (test_plan_refinement.py)
)


@pytest.fixture(scope="module")
def fitted():
    phi, train, heldout = _problem(3, 2)
    return fit_matching(phi, train, heldout, SETTINGS)


def test_the_chosen_minimum_is_the_compared_one_with_the_closest_plans(fitted):
    r = fitted
    assert r.chosen == min(r.planned_dtw, key=r.planned_dtw.get)
    assert set(r.planned_dtw) <= {run.start for run in r.runs}
    assert r.weights.shape == (len(FEATURE_NAMES),)
    assert_allclose(r.weights.sum(), 1.0)
    assert np.all(r.weights[~r.identifiable] == 0.0)
    assert_allclose(r.weights[r.identifiable], r.run.weights)
    assert r.loss == pytest.approx(r.run.loss / r.n_values)
    assert r.n_train == 3 and r.n_heldout == 2
    assert np.isfinite(r.train_nll) and np.isfinite(r.heldout_nll) and np.isfinite(r.uniform_nll)


def test_an_empty_heldout_set_scores_none_and_learns_the_same(fitted):
    phi, train, _ = _problem(3, 2)
    empty = Reaches(q=[], dt=[], ctx=[], subject=[])
    r = fit_matching(phi, train, empty, SETTINGS)
    assert r.heldout_nll is None and r.uniform_nll is None and r.n_heldout == 0
    assert r.chosen == fitted.chosen
    assert_allclose(r.weights, fitted.weights, rtol=1e-12)
    assert r.train_nll == pytest.approx(fitted.train_nll, rel=1e-12)


def test_workers_give_the_same_fit(fitted):
    phi, train, heldout = _problem(3, 2)
    r = fit_matching(phi, train, heldout, MatchingSettings(**{**SETTINGS.__dict__, "workers": 2}))
    assert r.chosen == fitted.chosen
    # the models are built in the workers, whose arrays may round sums differently at the last bits
    assert_allclose(r.weights, fitted.weights, rtol=1e-9)
    assert r.planned_dtw == pytest.approx(fitted.planned_dtw, rel=1e-6)


def test_the_learn_stage_planner_defaults_are_the_planners():
    assert {k: DEFAULTS[k] for k in PLANNER_KEYS} == PLANNER_DEFAULTS


def test_beyond_start_reaches_the_subsets_minima_race_and_only_the_chosen_goes_on_to_all_reaches():
    phi, train, heldout = _problem(3, 2)
    r = fit_matching(phi, train, heldout, MatchingSettings(**{**SETTINGS.__dict__, "start_reaches": 2}))
    assert len(r.planned_dtw) > 1  # the subset's minima raced
    values_per_reach = r.n_values // r.n_train
    # every start searched J of the two subset reaches, the chosen one then J of all three
    assert r.run.n_values == r.n_values == 3 * values_per_reach
    assert {run.n_values for run in r.runs if run.start != r.chosen} == {2 * values_per_reach}
    assert r.run.loss / r.n_values == pytest.approx(r.loss)
    assert_allclose(r.weights.sum(), 1.0)


def test_the_race_keeps_the_minimum_with_the_closest_plans_on_the_reaches_it_planned():
    phi, train, heldout = _problem(3, 2)
    everything = fit_matching(phi, train, heldout, MatchingSettings(**{**SETTINGS.__dict__, "select_race_z": np.inf}))
    assert len(everything.planned_dtw) > 1  # a race to run
    assert set(everything.planned_reaches.values()) == {2}  # z infinite: every minimum on every reach
    # z = 0 drops every minimum behind the leader after select_min_reaches = 2: the argmin of the means on
    # those two reaches, all that the plain comparison above planned
    raced = fit_matching(
        phi, train, heldout, MatchingSettings(**{**SETTINGS.__dict__, "select_race_z": 0.0, "select_min_reaches": 2})
    )
    assert raced.chosen == everything.chosen
    assert raced.planned_dtw[raced.chosen] == pytest.approx(everything.planned_dtw[everything.chosen], rel=1e-12)
    assert raced.planned_reaches[raced.chosen] == 2


@given(
    st.lists(st.sampled_from(["ann", "bo", "cy", "di"]), min_size=1, max_size=80),
    st.integers(1, 40),
    st.integers(0, 3),
)
def test_the_refinement_plans_a_seeded_subset_spread_over_the_people(subject, n, seed):
    chosen = refinement_reaches(subject, n, seed)
    assert len(chosen) == min(n, len(subject))
    np.testing.assert_array_equal(chosen, np.unique(chosen))  # sorted, each reach once
    np.testing.assert_array_equal(chosen, refinement_reaches(subject, n, seed))
    if len(subject) <= n:
        np.testing.assert_array_equal(chosen, np.arange(len(subject)))
    counts = {p: subject.count(p) for p in set(subject)}
    kept = [subject[i] for i in chosen]
    fair = len(chosen) // len(counts)  # the people take turns: each keeps a fair share or all of their reaches
    for person, count in counts.items():
        assert kept.count(person) >= min(count, fair)
