import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from pipeline.retarget.cast import joint_centre_tracks, rebuild, rigid_fit, static_mean

SHAPE = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.04, 0.0], [0.01, 0.02, 0.03]])


def moved(shape, n, rng):
    R = Rotation.random(n, random_state=rng).as_matrix()
    t = rng.uniform(-1, 1, (n, 3))
    return R, t, np.einsum("nij,mj->nmi", R, shape) + t[:, None]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_rigid_fit_recovers_a_rigid_motion_with_a_marker_missing(seed):
    rng = np.random.default_rng(seed)
    R, t, x = moved(SHAPE, 5, rng)
    x[:, rng.integers(4)] = np.nan  # any three markers suffice
    R_fit, t_fit, rms = rigid_fit(SHAPE, x)
    assert_allclose(R_fit, R, atol=1e-9)
    assert_allclose(t_fit, t, atol=1e-9)
    assert_allclose(rms, 0.0, atol=1e-9)
    assert_allclose(np.linalg.det(R_fit), 1.0)


def test_rigidity_residual_grows_with_a_moved_marker_and_too_few_markers_give_nan():
    rng = np.random.default_rng(0)
    _, _, x = moved(SHAPE, 3, rng)
    x[1, 2] += [0.01, 0, 0]  # one marker slides 1 cm on the skin
    x[2, :2] = np.nan  # two markers left: no rotation
    _, t, rms = rigid_fit(SHAPE, x)
    assert rms[0] < 1e-9 and 0.002 < rms[1] < 0.01
    assert np.isnan(rms[2]) and np.isnan(t[2]).all()


def test_a_mirror_image_is_not_fitted_by_a_reflection():
    x = (SHAPE * [1, 1, -1])[None]  # the cluster's mirror image
    R, _, rms = rigid_fit(SHAPE, x)
    assert_allclose(np.linalg.det(R[0]), 1.0)
    assert rms[0] > 0.005


def test_a_landmark_rebuilt_from_its_cluster_follows_the_segment():
    rng = np.random.default_rng(1)
    landmark = np.array([[0.02, -0.03, -0.25]])  # e.g. an epicondyle, 25 cm from the cluster
    static = SHAPE + rng.normal(0, 0.0005, (20, 4, 3))  # 20 static frames, 0.5 mm noise
    R, t, x = moved(SHAPE, 50, rng)
    track, rms = rebuild(static_mean(static), landmark, x)
    truth = np.einsum("nij,kj->nki", R, landmark) + t[:, None]
    assert np.abs(track - truth).max() < 0.005  # static noise, levered 25 cm
    assert (rms < 1e-3).all()


def test_joint_centres_from_landmarks_and_what_the_static_trial_lacks():
    rng = np.random.default_rng(2)
    lep, mep = np.array([0.04, 0.0, -0.3]), np.array([-0.04, 0.0, -0.3])
    static = {f"C{i}": np.tile(SHAPE[i], (10, 1)) for i in range(4)}
    static |= {"LEP": np.tile(lep, (10, 1)), "MEP": np.tile(mep, (10, 1))}
    R, t, x = moved(SHAPE, 30, rng)
    motion = {f"C{i}": x[:, i] for i in range(4)}
    clusters = {"C": ("C0", "C1", "C2", "C3")}
    centres = [("EJC", ("LEP", "MEP"), np.zeros(3), "C"), ("TOP", ("C",), np.array([0, 0, 0.1]), "C")]
    on_static, on_motion, rigidity = joint_centre_tracks(static, motion, clusters, centres)
    assert_allclose(on_static["EJC"], np.tile([0, 0, -0.3], (10, 1)), atol=1e-12)
    assert_allclose(on_motion["EJC"], R @ [0, 0, -0.3] + t, atol=1e-9)
    assert_allclose(on_motion["TOP"], R @ (SHAPE.mean(axis=0) + [0, 0, 0.1]) + t, atol=1e-9)
    assert_allclose(rigidity["C"], 0.0, atol=1e-9)
    static["MEP"] = np.full((10, 3), np.nan)
    with pytest.raises(ValueError, match="MEP never seen in the static trial"):
        joint_centre_tracks(static, motion, clusters, centres)
    del static["C3"], static["C2"]
    with pytest.raises(ValueError, match="fewer than 3 markers of cluster C"):
        joint_centre_tracks(static, motion, clusters, centres)
