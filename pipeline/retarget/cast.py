"""Calibrated anatomical systems technique (CAST, Cappozzo et al. 1995): landmarks carried by marker clusters.

A cluster is ≥ 3 markers rigid on one segment. In the static trial a landmark l (seen only there) and the
cluster's markers s_i are measured together; the cluster's mean static shape s̄_i is its reference. In each motion
frame the rigid motion (R, t) that best maps the reference onto the seen markers x_i,

    min_{R ∈ SO(3), t}  Σ_i ‖R s̄_i + t − x_i‖²        (Kabsch / SVD, over the markers seen in the frame)

rebuilds the landmark as the virtual marker R l̄ + t, with l̄ its static mean. The fit's RMS residual
``sqrt(Σ_i ‖R s̄_i + t − x_i‖² / n)`` is the cluster's rigidity residual: skin and soft tissue move markers
against each other, and a mislabelled or swapped marker shows up there first.
"""

from __future__ import annotations

import numpy as np


def rigid_fit(reference: np.ndarray, world: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per frame, R (n, 3, 3), t (n, 3) minimising Σ_i ‖R s̄_i + t − x_i‖², and the RMS residual (n,).

    ``reference`` s̄ (M, 3); ``world`` x (n, M, 3), NaN where a marker is not seen. Frames with fewer than three
    markers seen (or with the seen ones collinear) get NaN.
    """
    reference = np.asarray(reference, dtype=float)
    world = np.asarray(world, dtype=float)
    seen = np.isfinite(world).all(axis=-1) & np.isfinite(reference).all(axis=-1)[None]
    w = seen.astype(float)
    count = w.sum(axis=1)
    x = np.where(seen[..., None], world, 0.0)
    s = np.where(np.isfinite(reference), reference, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        cs = (w[..., None] * s[None]).sum(axis=1) / count[:, None]
        cx = (w[..., None] * x).sum(axis=1) / count[:, None]
    ok = count >= 3
    cs, cx = np.where(ok[:, None], cs, 0.0), np.where(ok[:, None], cx, 0.0)
    cov = np.einsum("nm,nmi,nmj->nij", w, x - cx[:, None], s[None] - cs[:, None])
    u, sv, vt = np.linalg.svd(cov)
    d = np.sign(np.linalg.det(u @ vt))
    d = np.where(d == 0, 1.0, d)
    u[:, :, -1] *= d[:, None]
    R = u @ vt
    t = cx - np.einsum("nij,nj->ni", R, cs)
    ok &= sv[:, 1] > 1e-12 * np.maximum(sv[:, 0], 1e-300)  # collinear markers leave a rotation free
    fitted = np.einsum("nij,mj->nmi", R, s) + t[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt((w * np.sum((fitted - x) ** 2, axis=-1)).sum(axis=1) / count)
    R[~ok] = np.nan
    t[~ok] = np.nan
    rms[~ok] = np.nan
    return R, t, rms


def static_mean(x: np.ndarray) -> np.ndarray:
    """Mean position of each point over the static frames where it is seen, (n, K, 3) → (K, 3); NaN if never."""
    x = np.asarray(x, dtype=float)
    seen = np.isfinite(x).all(axis=-1)
    count = seen.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(seen[..., None], x, 0.0).sum(axis=0) / count[:, None]
    return np.where(count[:, None] > 0, mean, np.nan)


def rebuild(reference: np.ndarray, landmarks: np.ndarray, cluster: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Landmarks l̄ (K, 3), fixed to a cluster of reference shape s̄ (M, 3), in the frames of ``cluster`` (n, M, 3).

    Returns the virtual markers R l̄ + t (n, K, 3), NaN where the cluster cannot be fitted, and the cluster's
    rigidity residual (n,).
    """
    R, t, rms = rigid_fit(reference, cluster)
    return np.einsum("nij,kj->nki", R, np.asarray(landmarks, dtype=float)) + t[:, None], rms


def joint_centre_tracks(static: dict[str, np.ndarray], motion: dict[str, np.ndarray],
                        clusters: dict[str, tuple[str, ...]],
                        centres: list[tuple[str, tuple[str, ...], np.ndarray, str]],
                        ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Joint centres in the static and the motion frames, and each cluster's rigidity residual in the motion.

    ``static`` / ``motion``: point name → (n_s, 3) / (n, 3), NaN where not seen; ``clusters``: cluster → its
    markers; ``centres``: (name, parts, shift, cluster), the centre being the static mean of its parts (points,
    or clusters standing for their centroid) plus ``shift``. Raises ValueError naming what the static trial lacks.
    """
    refs = {}
    for cluster, names in clusters.items():
        ref = static_mean(np.stack([static[n] for n in names], axis=1)) if all(n in static for n in names) else None
        if ref is not None and np.isfinite(ref).all(axis=1).sum() >= 3:
            refs[cluster] = (names, ref)
    on_static, on_motion, rigidity = {}, {}, {}
    for name, parts, shift, cluster in centres:
        if cluster not in refs:
            raise ValueError(f"joint centre {name}: fewer than 3 markers of cluster {cluster} seen in the static trial")
        missing = [p for p in parts if p not in refs and (p not in static or not np.isfinite(static[p]).all(axis=-1).any())]
        if missing:
            raise ValueError(f"joint centre {name}: {', '.join(missing)} never seen in the static trial")
        where = [np.nanmean(refs[p][1], axis=0) if p in refs else static_mean(static[p][:, None])[0] for p in parts]
        point = np.mean(where, axis=0) + np.asarray(shift, float)
        names, ref = refs[cluster]
        on_static[name] = rebuild(ref, point[None], np.stack([static[n] for n in names], axis=1))[0][:, 0]
        track, rms = rebuild(ref, point[None], np.stack([motion[n] for n in names], axis=1))
        on_motion[name] = track[:, 0]
        rigidity[cluster] = rms
    return on_static, on_motion, rigidity
