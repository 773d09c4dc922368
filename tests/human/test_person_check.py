import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.human.markersets import available_markersets, load_markerset
from pipeline.human.person_check import check_person, landmark_levels


def test_shoulders_and_a_high_sternum_marker_pass_and_an_upside_down_person_fails():
    # a seated person of the UE ADL set: the sternum marker 2 cm below the shoulder clusters
    points = np.array([[[0.15, -0.33, 0.38], [-0.14, -0.33, 0.39], [0.0, -0.27, 0.36]]] * 5)
    labels = ["RSHO1", "LSHO1", "STRN"]
    assert check_person("t", "p", labels, points, "m", "z") is None
    with pytest.raises(InputError, match="not upright"):
        check_person("t", "p", labels, points * [1, 1, -1], "m", "z")


@pytest.mark.parametrize("name", available_markersets())
def test_every_marker_set_names_two_levels_of_landmarks(name):
    markerset = load_markerset(name)
    names = [*markerset.marker_names, *markerset.body_names]
    assert len(landmark_levels(names)) >= 2, f"{name}: the up axis would not be checked"
