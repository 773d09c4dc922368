import numpy as np
import pytest

from pipeline.io.lab_recording import MarkerStream, Recording
from pipeline.io.up_axis import detect_up_axis


def _person(subject="p", up=2, n=200, seed=0):
    """A standing person's trunk landmarks, vertical along axis ``up``, swaying a little."""
    rng = np.random.default_rng(seed)
    heights = {"head": 1.7, "C7": 1.5, "STRN": 1.35, "LASI": 1.0, "RPSI": 1.0, "T10": 1.2}
    xyz = np.zeros((n, len(heights), 3))
    xyz[:, :, up] = list(heights.values())
    xyz += rng.normal(0, 0.05, (n, 1, 3)) + rng.normal(0, 0.01, xyz.shape)
    return MarkerStream(subject, list(heights), np.arange(n, dtype=np.int64) * 10_000_000, xyz)


@pytest.mark.parametrize("up", [1, 2])
def test_up_axis_is_the_trunk_direction(up):
    recording = Recording("synthetic", markers=[_person(up=up)])
    assert detect_up_axis(recording, {"p": "person"}) == "xyz"[up]


def test_up_axis_not_detected_for_a_person_lying_diagonally():
    stream = _person()
    stream.xyz = stream.xyz[:, :, [2, 2, 0]] * [1, 1, 0]  # trunk along x + y: no axis dominates
    assert detect_up_axis(Recording("synthetic", markers=[stream]), {"p": "person"}) is None
