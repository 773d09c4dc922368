import numpy as np
import pandas as pd
import pytest

from pipeline.errors import InputError
from pipeline.segment.tables import Person, marker_track, side_marker


def test_side_marker_swaps_a_leading_r_for_left_arms():
    assert side_marker("RFTP", left=True) == "LFTP" and side_marker("rwrist", left=True) == "lwrist"
    assert side_marker("RFTP", left=False) == "RFTP" and side_marker("STRN", left=True) == "STRN"


def test_marker_track_follows_the_persons_frames_and_occlusions():
    person = Person(
        "p",
        np.array([3, 4, 5, 6]),
        np.arange(4) * 10,
        np.zeros((4, 15)),
        np.ones(4, bool),
        None,
        np.zeros((4, 11, 3)),
        False,
    )
    markers = pd.DataFrame(
        {
            "take": "t",
            "subject": "p",
            "marker": "RFTP",
            "frame": [4, 5, 6, 7],
            "x": [1.0, 2, 3, 4],
            "y": 0.0,
            "z": 0.0,
            "occluded": [False, True, False, False],
        }
    )
    track = marker_track(markers, "t", person, "RFTP")
    np.testing.assert_array_equal(track[:, 0], [np.nan, 1.0, np.nan, 3.0])
    with pytest.raises(InputError, match="has no marker 'LFTP'"):
        marker_track(markers, "t", person, "LFTP")
