"""PI-IRL at library scale: 500 demonstrations × K = 300 samples × 34 features (float64).

Prints the wall time of `pi_irl` (target ≤ 5 s) and the loss/gradient throughput, each against a baseline
run in the same process: the same L-BFGS-B fit with scipy's default 2-point finite-difference gradient
(what `minimize` does without `jac`), and a per-demonstration Python loop for the loss and gradient.

    uv run python benchmarks/bench_pi_irl.py
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import approx_fprime, minimize
from scipy.special import logsumexp

from pipeline.ioc import loss_and_gradient, negative_log_likelihood, pi_irl
from pipeline.ioc.synthetic import locally_optimal_problem

N_DEMOS, N_SAMPLES, N_FEATURES = 500, 300, 34


def per_demo_loop(w: np.ndarray, delta_phi: np.ndarray, lam: float) -> tuple[float, np.ndarray]:
    """Baseline: the same loss and gradient, one demonstration at a time."""
    loss, gradient = lam * float(w.sum()), np.full_like(w, lam)
    for demo in delta_phi:
        z = np.concatenate([[0.0], -(demo @ w)])
        log_partition = logsumexp(z)
        loss += log_partition
        gradient -= np.exp(z[1:] - log_partition) @ demo
    return loss, gradient


def seconds_per_call(fn, repeats: int) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - start) / repeats


def main() -> None:
    problem = locally_optimal_problem(
        np.random.default_rng(0),
        n_demos=N_DEMOS,
        n_samples=N_SAMPLES,
        n_features=N_FEATURES,
        n_perturbation=12,
        n_constant=4,
        sigma=0.05,
        suboptimality=0.03,
    )
    phi = np.concatenate([np.zeros((N_DEMOS, 1, N_FEATURES)), problem.delta_phi], axis=1)
    delta_phi = problem.delta_phi
    print(f"D={N_DEMOS} K={N_SAMPLES} F={N_FEATURES}: phi {phi.nbytes / 1e6:.0f} MB float64")

    start = time.perf_counter()
    result = pi_irl(phi)
    fit_seconds = time.perf_counter() - start
    truth = problem.true_weights * result.normaliser
    ok = result.identifiable
    cosine = truth[ok] @ result.weights[ok] / (np.linalg.norm(truth[ok]) * np.linalg.norm(result.weights[ok]))
    print(
        f"pi_irl: {fit_seconds:.2f} s (target ≤ 5 s), {result.n_iterations} L-BFGS-B iterations, "
        f"converged={result.converged}, |projected grad|={result.grad_norm:.1e}, "
        f"{int(ok.sum())}/{N_FEATURES} identifiable, cosine to truth {cosine:.3f}"
    )

    # Baseline fit: same objective (per demonstration, normalised units, same λ), no analytic gradient.
    normalised = delta_phi / result.normaliser
    lam_per_demo = result.lam_total / N_DEMOS

    def loss_per_demo(u: np.ndarray) -> float:
        return negative_log_likelihood(u, normalised) + lam_per_demo * float(u.sum())

    start = time.perf_counter()
    baseline = minimize(
        loss_per_demo,
        ok / ok.sum(),
        method="L-BFGS-B",
        bounds=[(0.0, None) if f else (0.0, 0.0) for f in ok],
        options={"maxiter": 1000, "gtol": 1e-8},
    )
    baseline_seconds = time.perf_counter() - start
    direction = baseline.x / baseline.x.sum()
    print(
        f"  vs L-BFGS-B with finite-difference gradient: {baseline_seconds:.2f} s, {baseline.nit} iterations, "
        f"{baseline.nfev} loss evaluations -> {baseline_seconds / fit_seconds:.1f}x slower; "
        f"max |Δ direction| {np.abs(direction - result.weights).max():.1e}"
    )

    w = np.random.default_rng(1).uniform(0.0, 1.0, N_FEATURES) / problem.feature_units
    vectorised = seconds_per_call(lambda: loss_and_gradient(w, delta_phi, 1.0), repeats=20)
    looped = seconds_per_call(lambda: per_demo_loop(w, delta_phi, 1.0), repeats=3)
    assert np.allclose(loss_and_gradient(w, delta_phi, 1.0)[1], per_demo_loop(w, delta_phi, 1.0)[1])
    finite_difference = seconds_per_call(
        lambda: approx_fprime(w, lambda v: negative_log_likelihood(v, delta_phi) * N_DEMOS + float(v.sum()), 1e-8),
        repeats=2,
    )
    rows = N_DEMOS * N_SAMPLES
    print(
        f"loss+gradient: {vectorised * 1e3:.1f} ms/eval = {rows / vectorised / 1e6:.1f} M samples/s "
        f"({rows * N_FEATURES * 8 / vectorised / 1e9:.1f} GB/s of ΔΦ)"
    )
    print(f"  vs per-demo Python loop: {looped * 1e3:.1f} ms/eval -> {looped / vectorised:.1f}x faster")
    print(
        f"  vs 2-point finite-difference gradient (scipy default without jac): "
        f"{finite_difference * 1e3:.0f} ms/gradient -> {finite_difference / vectorised:.1f}x faster"
    )
    print(
        f"  whole fit = {fit_seconds / vectorised:.0f} evaluation-equivalents "
        f"(differences, normaliser, λ_max and {result.n_iterations} iterations)"
    )


if __name__ == "__main__":
    main()
