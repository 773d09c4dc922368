"""Path-integral inverse reinforcement learning (PI-IRL; Kalakrishnan et al. 2013, as used by Mainprice 2014).

Each demonstration d is compared with K perturbed copies of itself through the feature differences
ΔΦ_{d,k} = Φ_{d,k} − Φ_d. With a linear cost C = wᵀΦ and the demonstration inside the partition,

    L(w) = Σ_d log(1 + Σ_k exp(−wᵀΔΦ_{d,k})) + λ Σ_f w_f,    w ≥ 0,

is the negative log-likelihood of the demonstrations under P ∝ exp(−C) plus an L1 term (for w ≥ 0,
‖w‖₁ = Σ_f w_f). It is convex; it is minimised with L-BFGS-B and its analytic gradient

    ∇L = −Σ_d Σ_k P_{d,k} ΔΦ_{d,k} + λ,    P_{d,k} = exp(−wᵀΔΦ_{d,k}) / (1 + Σ_j exp(−wᵀΔΦ_{d,j})).

Scale. Locally optimal demonstrations identify the direction of w, not its length: writing w = s·v with
v on the simplex (Σv = 1), the L1 term is exactly λ·s, so λ sets the temperature s and the fit at a given λ
is the simplex-constrained optimum at temperature s(λ). The result reports the direction v = w/Σw
(``scale="simplex"``) or w itself (``scale="l1"``). :func:`pi_irl` takes λ as a fraction of λ_max, the
smallest λ at which w = 0 is optimal (:data:`DEFAULT_LAM`), and can choose it by held-out likelihood
(:func:`select_lambda`); :func:`loss_and_gradient` takes the absolute λ of the formula above.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import minimize

from pipeline.errors import InputError
from pipeline.ioc.difference_scale import difference_normaliser

DEFAULT_LAM = 1e-4
"""Default λ as a fraction of λ_max, the smallest λ at which w = 0 is optimal.

λ_max = max_f Σ_d Σ_k ΔΦ_{d,k,f} / (K+1) (the gradient of the likelihood at w = 0, in normalised units)
grows with the perturbation size σ, with D and with the features' units; a fraction of it does not, as
glmnet's ``lambda.min.ratio``. Why this value: a large λ keeps the temperature low, where only each
feature's mean increase counts and w collapses onto the features every perturbation increases
(smoothness); a small λ lets the fit run hot, where the variance of each feature's first-order change
dominates and points w at the demonstrations' local optimum. On the synthetic locally-optimal problems
(:mod:`pipeline.ioc.synthetic`: 20 demonstrations, K = 300, σ from 1e-3 to 0.3, demonstrations exact
optima or off by a first-order residual up to 0.3 of ‖J‖) the cosine with the true direction rises as λ
falls from 1 to 1e-6, and at 1e-4 is within 0.005 of the best of the sweep, while the temperature stays
finite even for perfectly separable data (λ = 0 has no minimiser there). Held-out likelihood
(:func:`select_lambda`, over 1 … 1e-6) matched this fixed value at σ ≥ 0.01 but picked far worse
directions at σ = 1e-3 (mean cosine 0.6 against 0.997), so it is offered, not the default.
"""

DEFAULT_HOLDOUT = 0.25


@dataclass(frozen=True)
class IrlResult:
    """Learned weights and how the optimisation ended.

    weights: (F,) in normalised feature units — the direction on the simplex for ``scale="simplex"``,
        w itself for ``scale="l1"``; 0 for features that are not identifiable.
    weights_original: (F,) the same weights in the features' own units, weights / normaliser.
    normaliser: (F,) spread of each feature's differences (1 if ``normalise=False`` or not identifiable).
    identifiable: (F,) features whose differences are not all zero.
    temperature: s = Σ_f w_f of the fitted w in normalised units (the scale the simplex removes).
    lam: λ as a fraction of λ_max (the chosen one when several were given).
    lam_total: the λ of :func:`loss_and_gradient` on the normalised differences ΔΦ/normaliser, lam · λ_max.
    loss: L(w) there, at the fitted w = temperature · direction, regulariser included.
    n_iterations, grad_norm, converged, message: L-BFGS-B's count, the norm of the projected gradient of
        the per-demonstration loss L/D at the end, whether it stopped on a tolerance, and its message.
    heldout_nll: per held-out demonstration, of the fit on the training split with λ = lam
        (None when no split was made).
    loss_history: L(w) after each L-BFGS-B iteration of the final fit (the learning curve).
    """

    weights: np.ndarray
    weights_original: np.ndarray
    normaliser: np.ndarray
    identifiable: np.ndarray
    temperature: float
    lam: float
    lam_total: float
    loss: float
    n_iterations: int
    grad_norm: float
    converged: bool
    message: str
    heldout_nll: float | None = None
    loss_history: np.ndarray | None = None


@dataclass(frozen=True)
class LambdaSelection:
    """λ (fraction of λ_max) with the lowest held-out negative log-likelihood, and every candidate's score."""

    lam: float
    lams: np.ndarray
    heldout_nll: np.ndarray


def feature_differences(phi: np.ndarray) -> np.ndarray:
    """ΔΦ_{d,k} = Φ_{d,k} − Φ_d: (D, K, F) from phi (D, K+1, F) whose sample 0 is the demonstration."""
    phi = _check_phi(phi)
    return phi[:, 1:, :] - phi[:, :1, :]


def loss_and_gradient(w: np.ndarray, delta_phi: np.ndarray, lam: float) -> tuple[float, np.ndarray]:
    """L(w) = Σ_d log(1 + Σ_k exp(−wᵀΔΦ_{d,k})) + λ Σ_f w_f and its gradient, for w ≥ 0.

    Args:
        w: (F,) weights in the units of delta_phi.
        delta_phi: (D, K, F) feature differences.
        lam: λ, the total L1 weight (not per demonstration).
    """
    delta_phi = np.asarray(delta_phi, dtype=np.float64)
    log_partition, gradient = _log_partition_and_gradient(np.asarray(w, dtype=np.float64), delta_phi)
    return float(log_partition.sum() + lam * np.sum(w)), gradient + lam


def negative_log_likelihood(w: np.ndarray, delta_phi: np.ndarray) -> float:
    """Mean over demonstrations of −log P(demonstration) = log(1 + Σ_k exp(−wᵀΔΦ_{d,k})); no regulariser."""
    return float(_log_partition(np.asarray(w, dtype=np.float64), np.asarray(delta_phi, dtype=np.float64)).mean())


def pi_irl(
    phi: np.ndarray,
    *,
    lam: float | Sequence[float] = DEFAULT_LAM,
    scale: Literal["simplex", "l1"] = "simplex",
    normalise: bool = True,
    max_iter: int = 1000,
    tol: float = 1e-8,
    holdout: float | None = None,
    seed: int = 0,
) -> IrlResult:
    """Learn cost weights from phi (D, K+1, F): per demonstration, its features (sample 0) and its K samples'.

    Args:
        lam: λ as a fraction of λ_max (see :data:`DEFAULT_LAM`), or several candidates, of which the one
            with the best held-out likelihood is used.
        scale: "simplex" reports the direction w/Σw; "l1" reports w.
        normalise: divide each feature by the spread of its differences before learning.
        max_iter, tol: L-BFGS-B's iteration cap and projected-gradient tolerance on the per-demo loss L/D.
        holdout: fraction of demonstrations held out to score λ (default 0.25 when lam is a sequence).
            The split only scores; the returned weights are always fitted on all demonstrations.
        seed: of the held-out split.
    """
    phi = _check_phi(phi)
    return pi_irl_from_differences(
        feature_differences(phi),
        lam=lam,
        scale=scale,
        normalise=normalise,
        max_iter=max_iter,
        tol=tol,
        holdout=holdout,
        seed=seed,
        magnitude=np.sqrt(np.mean(phi.reshape(-1, phi.shape[-1]) ** 2, axis=0)),
    )


def pi_irl_from_differences(
    delta_phi: np.ndarray,
    *,
    lam: float | Sequence[float] = DEFAULT_LAM,
    scale: Literal["simplex", "l1"] = "simplex",
    normalise: bool = True,
    max_iter: int = 1000,
    tol: float = 1e-8,
    holdout: float | None = None,
    seed: int = 0,
    magnitude: np.ndarray | None = None,
) -> IrlResult:
    """:func:`pi_irl` on precomputed differences delta_phi (D, K, F), e.g. from a sampler that forms them
    without the cancellation of Φ_{d,k} − Φ_d at small perturbations."""
    delta_phi = _check_delta_phi(delta_phi)
    if scale not in ("simplex", "l1"):
        raise InputError(f"scale: expected 'simplex' or 'l1', got {scale!r}")
    lams = _check_lams(lam)
    normaliser, identifiable = _normaliser(delta_phi, normalise, magnitude)
    if not identifiable.any():  # every weight pinned to 0: nothing to fit (and L-BFGS-B would not run)
        raise InputError(
            "delta_phi: no feature changes across the samples (every difference is 0 or within round-off of the "
            "feature's size): nothing to learn from"
        )

    heldout_nll = None
    if holdout is not None or len(lams) > 1:
        selection = _select_lambda(
            delta_phi,
            lams,
            normaliser,
            identifiable,
            holdout=DEFAULT_HOLDOUT if holdout is None else holdout,
            seed=seed,
            max_iter=max_iter,
            tol=tol,
        )
        chosen = selection.lam
        heldout_nll = float(selection.heldout_nll.min())
    else:
        chosen = float(lams[0])

    fit = _fit(delta_phi, chosen, normaliser, identifiable, max_iter=max_iter, tol=tol)
    temperature = float(fit.u.sum())
    if scale == "l1":
        weights = fit.u
    else:
        weights = fit.u / temperature if temperature > 0 else np.zeros_like(fit.u)
    return IrlResult(
        weights=weights,
        weights_original=weights / normaliser,
        normaliser=normaliser,
        identifiable=identifiable,
        temperature=temperature,
        lam=chosen,
        lam_total=fit.lam_total,
        loss=fit.loss,
        n_iterations=fit.n_iterations,
        grad_norm=fit.grad_norm,
        converged=fit.converged,
        message=fit.message,
        heldout_nll=heldout_nll,
        loss_history=fit.loss_history,
    )


def select_lambda(
    phi: np.ndarray,
    lams: Sequence[float],
    *,
    holdout: float = DEFAULT_HOLDOUT,
    seed: int = 0,
    normalise: bool = True,
    max_iter: int = 1000,
    tol: float = 1e-8,
) -> LambdaSelection:
    """The λ (fraction of λ_max), among lams, whose fit on a random training split of the demonstrations
    gives the lowest mean negative log-likelihood on the held-out rest (a fraction ``holdout`` of them)."""
    delta_phi = _check_delta_phi(feature_differences(phi))
    normaliser, identifiable = _normaliser(delta_phi, normalise)
    return _select_lambda(
        delta_phi,
        _check_lams(lams),
        normaliser,
        identifiable,
        holdout=holdout,
        seed=seed,
        max_iter=max_iter,
        tol=tol,
    )


@dataclass(frozen=True)
class _Fit:
    u: np.ndarray
    lam_total: float
    loss: float
    n_iterations: int
    grad_norm: float
    converged: bool
    message: str
    loss_history: np.ndarray


def _normaliser(
    delta_phi: np.ndarray, normalise: bool, magnitude: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    normaliser, identifiable = difference_normaliser(delta_phi, magnitude=magnitude)
    return (normaliser if normalise else np.ones_like(normaliser)), identifiable


def _fit(
    delta_phi: np.ndarray,
    lam: float,
    normaliser: np.ndarray,
    identifiable: np.ndarray,
    *,
    max_iter: int,
    tol: float,
    u0: np.ndarray | None = None,
) -> _Fit:
    """Minimise the per-demonstration loss L/D over u = w·normaliser ≥ 0 (w in the data's units).

    Working in u without dividing delta_phi keeps the (D, K, F) array uncopied; features that are not
    identifiable are pinned to 0 by their bounds.
    """
    n_demos, n_samples, n_features = delta_phi.shape
    inverse_scale = 1.0 / normaliser
    flat = delta_phi.reshape(n_demos * n_samples, n_features)
    # ∇(L/D) at w = 0 is −Σ_{d,k} ΔΦ̃_{d,k} / (D (K+1)) + λ: w = 0 is optimal from λ_max on.
    gradient_at_zero = np.ones(len(flat)) @ flat * inverse_scale / (n_demos * (n_samples + 1))
    lam_per_demo = lam * max(float(gradient_at_zero[identifiable].max(initial=0.0)), 0.0)

    def objective(u: np.ndarray) -> tuple[float, np.ndarray]:
        log_partition, gradient = _log_partition_and_gradient(u * inverse_scale, delta_phi)
        return (
            float(log_partition.sum()) / n_demos + lam_per_demo * float(u.sum()),
            gradient * inverse_scale / n_demos + lam_per_demo,
        )

    if u0 is None:
        u0 = identifiable / max(int(identifiable.sum()), 1)
    bounds = [(0.0, None) if ok else (0.0, 0.0) for ok in identifiable]
    history: list[float] = []

    def record(intermediate_result) -> None:
        history.append(float(intermediate_result.fun) * n_demos)

    result = minimize(
        objective,
        np.where(identifiable, u0, 0.0),
        jac=True,
        method="L-BFGS-B",
        bounds=bounds,
        options={"maxiter": max_iter, "gtol": tol, "ftol": 1e-15},
        callback=record,
    )
    u = np.where(identifiable, np.maximum(result.x, 0.0), 0.0)
    value, gradient = objective(u)
    projected = np.where(identifiable, np.where(u > 0, gradient, np.minimum(gradient, 0.0)), 0.0)
    return _Fit(
        u=u,
        lam_total=lam_per_demo * n_demos,
        loss=value * n_demos,
        n_iterations=int(result.nit),
        grad_norm=float(np.linalg.norm(projected)),
        converged=bool(result.success),
        message=str(result.message),
        loss_history=np.array(history),
    )


def _select_lambda(
    delta_phi: np.ndarray,
    lams: np.ndarray,
    normaliser: np.ndarray,
    identifiable: np.ndarray,
    *,
    holdout: float,
    seed: int,
    max_iter: int,
    tol: float,
) -> LambdaSelection:
    n_demos = delta_phi.shape[0]
    if not 0.0 < holdout < 1.0:
        raise InputError(f"holdout: expected a fraction in (0, 1), got {holdout}")
    n_heldout = int(round(holdout * n_demos))
    if n_heldout < 1 or n_heldout >= n_demos:
        raise InputError(f"holdout: {holdout} of {n_demos} demonstrations leaves an empty training or held-out split")
    order = np.random.default_rng(seed).permutation(n_demos)
    heldout, training = np.sort(order[:n_heldout]), np.sort(order[n_heldout:])
    train_phi, heldout_phi = delta_phi[training], delta_phi[heldout]

    # Largest λ first: each fit warm-starts the next, smaller-λ (hotter) one.
    descending = np.argsort(-lams, kind="stable")
    scores = np.empty(len(lams))
    u0 = None
    for i in descending:
        fit = _fit(train_phi, float(lams[i]), normaliser, identifiable, max_iter=max_iter, tol=tol, u0=u0)
        scores[i] = negative_log_likelihood(fit.u / normaliser, heldout_phi)
        u0 = fit.u if fit.u.sum() > 0 else None
    return LambdaSelection(lam=float(lams[int(np.argmin(scores))]), lams=lams, heldout_nll=scores)


def _log_partition(w: np.ndarray, delta_phi: np.ndarray) -> np.ndarray:
    """(D,) log(1 + Σ_k exp(−wᵀΔΦ_{d,k})), by log-sum-exp with the demonstration's 0 in the sum."""
    n_demos, n_samples, n_features = delta_phi.shape
    z = -(delta_phi.reshape(n_demos * n_samples, n_features) @ w).reshape(n_demos, n_samples)
    peak = np.maximum(z.max(axis=1), 0.0)
    return peak + np.log(np.exp(-peak) + np.exp(z - peak[:, None]).sum(axis=1))


_BLOCK_BYTES = 2_000_000


def _log_partition_and_gradient(w: np.ndarray, delta_phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(D,) log-partition per demonstration and (F,) gradient of its sum, −Σ_{d,k} P_{d,k} ΔΦ_{d,k}.

    Runs over blocks of whole demonstrations of about 2 MB: the gradient's pass over a block then reads it
    from cache, which with BLAS's single-threaded small-matrix path is 1.5–3× faster than two passes over
    the whole array (measured at 500 × 300 × 34 on 2 cores).
    """
    n_demos, n_samples, n_features = delta_phi.shape
    per_block = max(1, _BLOCK_BYTES // (n_samples * n_features * delta_phi.itemsize))
    log_partition = np.empty(n_demos)
    gradient = np.zeros(n_features)
    for start in range(0, n_demos, per_block):
        block = delta_phi[start : start + per_block].reshape(-1, n_features)
        z = -(block @ w).reshape(-1, n_samples)
        peak = np.maximum(z.max(axis=1), 0.0)
        weights = np.exp(z - peak[:, None])
        partition = np.exp(-peak) + weights.sum(axis=1)
        weights /= partition[:, None]
        log_partition[start : start + per_block] = peak + np.log(partition)
        gradient -= weights.reshape(-1) @ block
    return log_partition, gradient


def _check_phi(phi: np.ndarray) -> np.ndarray:
    phi = np.asarray(phi, dtype=np.float64)
    if phi.ndim != 3 or phi.shape[0] < 1 or phi.shape[1] < 2 or phi.shape[2] < 1:
        raise InputError(
            f"phi: expected shape (D, K+1, F) with D ≥ 1 demonstrations, K ≥ 1 samples, F ≥ 1 features, got {phi.shape}"
        )
    _check_finite(phi, "phi")
    return phi


def _check_delta_phi(delta_phi: np.ndarray) -> np.ndarray:
    delta_phi = np.ascontiguousarray(delta_phi, dtype=np.float64)
    if delta_phi.ndim != 3 or min(delta_phi.shape) < 1:
        raise InputError(f"delta_phi: expected shape (D, K, F) with D, K, F ≥ 1, got {delta_phi.shape}")
    _check_finite(delta_phi, "delta_phi")
    return delta_phi


def _check_finite(array: np.ndarray, name: str) -> None:
    # by blocks of demonstrations: a mask of the whole of a memory-mapped ΔΦ would be an eighth of it in memory
    per_block = max(1, _BLOCK_BYTES // max(array[0].nbytes, 1))
    for start in range(0, len(array), per_block):
        block = array[start : start + per_block]
        if not np.isfinite(block).all():
            d, k, f = np.argwhere(~np.isfinite(block))[0]
            raise InputError(f"{name}: non-finite value at demonstration {start + d}, sample {k}, feature {f}")


def _check_lams(lam: float | Sequence[float]) -> np.ndarray:
    lams = np.atleast_1d(np.asarray(lam, dtype=np.float64))
    if lams.ndim != 1 or len(lams) == 0 or not np.all(np.isfinite(lams)) or np.any(lams < 0):
        raise InputError(f"lam: expected one or more finite values ≥ 0, got {lam!r}")
    return lams
