"""features_array: the features table as Φ (D, K+1, F), or an error naming the file, the demo and the feature."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_array_equal

from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES
from pipeline.ioc.sampling import features_array


def _features(demos: int = 2, samples: int = 3) -> pd.DataFrame:
    rows = [(d, 10 + d, k) for d in range(demos) for k in range(samples)]
    table = pd.DataFrame(rows, columns=["demo_id", "reach_id", "sample"])
    values = np.arange(len(table) * len(FEATURE_NAMES), dtype=float).reshape(len(table), -1)
    return pd.concat([table, pd.DataFrame(values, columns=list(FEATURE_NAMES))], axis=1)


def test_phi_is_demo_by_sample_by_feature():
    ids, reach, phi = features_array(_features(), "f.parquet")
    assert_array_equal(ids, [0, 1]) and assert_array_equal(reach, [10, 11])
    assert phi.shape == (2, 3, len(FEATURE_NAMES)) and phi[1, 2, 0] == 5 * len(FEATURE_NAMES)


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_a_non_finite_feature_is_named(value):
    """A NaN in the table reached the learner, which ran to the end and exited 0."""
    table = _features()
    table.loc[4, FEATURE_NAMES[7]] = value  # demo 1, sample 1
    with pytest.raises(InputError, match=rf"^f\.parquet: demo 1, sample 1: feature {FEATURE_NAMES[7]} is {value}$"):
        features_array(table, "f.parquet")
