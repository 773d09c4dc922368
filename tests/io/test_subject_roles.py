import numpy as np

from pipeline.io.lab_recording import MarkerStream, PoseStream, Recording
from pipeline.io.subject_roles import subject_roles


def test_roles_from_names_rigidity_and_own_body():
    rng = np.random.default_rng(1)
    corners = rng.uniform(-0.2, 0.2, (1, 4, 3))
    drift = np.cumsum(rng.normal(0, 0.01, (100, 1, 3)), axis=0)
    t = np.arange(100, dtype=np.int64)
    person = MarkerStream("p", ["head", "C7", "STRN", "LASI"], t, rng.normal(0, 0.2, (100, 4, 3)))  # not rigid
    crate = MarkerStream("thing7", ["a", "b", "c", "d"], t, corners + drift)  # rigid, unknown name
    box = MarkerStream("box", ["a"], t, drift)  # one marker: rigidity cannot tell, the name does
    q = np.tile([0.0, 0.0, 0.0, 1.0], (100, 1))
    poses = [PoseStream("stick", "stick", t, drift[:, 0], q), PoseStream("anna", "head", t, drift[:, 0], q)]
    recording = Recording("synthetic", markers=[person, crate, box], poses=poses)
    assert subject_roles(recording) == {
        "p": "person",
        "thing7": "object",
        "box": "object",
        "stick": "object",
        "anna": "person",
    }
