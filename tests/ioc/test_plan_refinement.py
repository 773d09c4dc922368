import numpy as np
import pytest
from numpy.testing import assert_allclose

from pipeline.features import FEATURE_NAMES, PARTNER_FEATURES, Context
from pipeline.human.joints import BODY_JOINTS, LOWER, REST, UPPER
from pipeline.ioc.matching import _indices
from pipeline.ioc.plan_refinement import plan_sensitivity, plans_loss, refine_on_plans
from pipeline.ioc.quadratic_model import NB, quadratic_model
from pipeline.ioc.trajectory_matching import MatchingSettings, fit_matching, refines
from tests.ioc.test_trajectory_matching import SETTINGS, _problem

N, DT = 14, 0.05
FEATURES = np.array(
    [
        FEATURE_NAMES.index(n)
        for n in ("smoothness/joint-acceleration", "smoothness/wrist-velocity", "distance/wrist-pelvis")
    ]
)


def _reach() -> tuple[np.ndarray, Context]:
    goal = REST.copy()
    goal[BODY_JOINTS] = REST[BODY_JOINTS] + 0.4 * (0.5 * (LOWER + UPPER) - REST)[BODY_JOINTS]
    s = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, N))[:, None]
    q = REST + s * (goal - REST)
    q[:, BODY_JOINTS] += 0.03 * np.sin(np.linspace(0, 4, N))[:, None]
    passive = REST.copy()
    passive[0], passive[3] = 1.0, np.pi
    return q, Context(passive_q=passive, objects=np.array([[0.4, -0.2, 0.8]]))


def test_sensitivity_is_minus_the_inverse_hessian_on_the_feature_gradients():
    """∂x̄/∂v = −H_ff⁻¹ G_f (implicit function theorem), against the dense models: free values, units, banding."""
    x, ctx = _reach()
    v = np.array([0.5, 0.3, 0.2])
    scale = np.array([2.0, 0.5, 4.0])
    g, h = quadratic_model(x, ctx, DT)
    for n_held in (1, 2):
        jac, free = plan_sensitivity(x, v, ctx, DT, FEATURES, scale, n_held)
        assert_allclose(free, _indices(N, n_held)[1])
        hess = np.tensordot(v / scale, h[FEATURES], axes=1)[np.ix_(free, free)]
        expected = -np.linalg.solve(hess, (g[FEATURES][:, free] / scale[:, None]).T)
        # the factor's 1e-9 relative ridge moves the stiff smoothness directions by ~0.1 %
        for k in range(len(FEATURES)):
            assert_allclose(jac[:, k], expected[:, k], rtol=1e-2, atol=1e-3 * np.abs(expected[:, k]).max())


def test_plans_loss_fits_each_subjects_offset():
    rng = np.random.default_rng(0)
    q = [rng.normal(size=(10, 15)) for _ in range(4)]
    subject = np.array([0, 1, 0, 1])
    offset = np.array([[0.01] * NB, [-0.02] * NB])
    plans = [x.copy() for x in q]
    for p, s in zip(plans, subject):
        p[:, BODY_JOINTS] -= offset[s]
    sd = np.full(NB, 0.01)
    loss, fitted = plans_loss(q, plans, subject, 2, sd, offset_std=1.0, n_held=1)
    assert_allclose(fitted, offset, rtol=1e-3)
    assert_allclose(loss, np.sum(offset**2) / (4 * 8 * NB), rtol=1e-2)  # the offsets' prior term alone
    # a constant shift is an offset; white error of one sd is a loss of ~1 per value
    noisy = [p + 0.01 * rng.normal(size=p.shape) for p in plans]
    assert 0.7 < plans_loss(q, noisy, subject, 2, sd, offset_std=1.0, n_held=1)[0] < 1.3


def _linear_planner(n_reaches: int, k: int, seed: int, sign: float = 1.0):
    """Plans linear in v, x̄_d(v) = b_d + A_d v, for ``refine_on_plans`` (``sign`` −1: a wrong sensitivity)."""
    rng = np.random.default_rng(seed)
    base = [rng.normal(size=(N, 15)) for _ in range(n_reaches)]
    slope = [rng.normal(size=(N * NB, k)) for _ in range(n_reaches)]
    calls = []

    def plans(v):
        out = []
        for b, a in zip(base, slope):
            p = b.copy()
            p[:, BODY_JOINTS] += (a @ v).reshape(N, NB)
            out.append(p)
        return out

    def plan_map(v, boundary, sensitivity):
        calls.append(boundary)
        _, free = _indices(N, 1 if boundary == "ends" else 2)
        return [(p, sign * a[free], free) for p, a in zip(plans(v), slope)]

    return plans, plan_map, calls


def test_refinement_recovers_the_weights_of_linear_plans_stage_by_stage():
    k, n_reaches = 5, 6
    plans, plan_map, calls = _linear_planner(n_reaches, k, 1)
    v_true = np.array([0.4, 0.3, 0.2, 0.1, 0.0])
    q = plans(v_true)
    subject = np.zeros(n_reaches, dtype=int)
    v0 = np.full(k, 0.2)
    out = refine_on_plans(v0, q, subject, 1, np.full(NB, 0.1), 0.1, [("fit", 2), ("ends", 2)], plan_map)
    assert_allclose(out.weights, v_true, atol=1e-3)
    assert out.weights.min() >= 0 and np.isclose(out.weights.sum(), 1.0)
    assert out.loss < 1e-4 * out.start_loss["fit"]
    assert calls[0] == "fit" and calls[-1] == "ends"
    accepted = [s.loss for s in out.steps if s.accepted]
    assert accepted == sorted(accepted, reverse=True)


def test_a_step_that_does_not_lower_the_loss_is_never_taken():
    k, n_reaches = 4, 5
    plans, plan_map, _ = _linear_planner(n_reaches, k, 2, sign=-1.0)
    q = plans(np.array([0.1, 0.2, 0.3, 0.4]))
    v0 = np.full(k, 0.25)
    out = refine_on_plans(v0, q, np.zeros(n_reaches, dtype=int), 1, np.full(NB, 0.1), 0.1, [("fit", 2)], plan_map)
    assert not any(s.accepted for s in out.steps)
    assert all(s.loss >= out.start_loss["fit"] for s in out.steps)
    assert_allclose(out.weights, v0)


def test_fit_matching_refines_its_chosen_minimum_on_the_plans():
    phi, train, heldout = _problem(3, 1)
    plain = fit_matching(phi, train, heldout, SETTINGS)
    refined = fit_matching(
        phi,
        train,
        heldout,
        MatchingSettings(
            **{**SETTINGS.__dict__, "refine": "plans", "refine_iterations": 1, "refine_boundary_iterations": 2}
        ),
    )
    assert plain.refinement is None and refined.chosen == plain.chosen
    r = refined.refinement
    assert list(r.start_loss) == [SETTINGS.planner["boundary"], "ends"]
    # each stage its own number of steps: every step leaves at least one trial
    assert {s.iteration for s in r.steps if s.boundary == "ends"} == {0, 1}
    assert {s.iteration for s in r.steps if s.boundary != "ends"} == {0}
    assert_allclose(refined.weights[refined.identifiable], r.weights)
    for boundary, start in r.start_loss.items():
        taken = [s.loss for s in r.steps if s.boundary == boundary and s.accepted]
        assert all(loss < start for loss in taken)
    assert r.loss <= r.start_loss["ends"]


def test_auto_refines_exactly_when_a_partner_feature_is_identifiable():
    partner = FEATURE_NAMES.index(PARTNER_FEATURES[0])
    alone = np.array([i for i, n in enumerate(FEATURE_NAMES) if n not in PARTNER_FEATURES])
    assert refines("auto", np.append(alone, partner)) and not refines("auto", alone)
    assert not refines("auto", np.array([], dtype=int))
    assert refines("plans", alone) and not refines("none", np.append(alone, partner))
    with pytest.raises(ValueError, match="refine: expected one of auto, none, plans, got 'always'"):
        refines("always", alone)
