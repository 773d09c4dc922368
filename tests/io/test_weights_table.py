"""The weights table as the planner's arrays: in FEATURE_NAMES order, every feature once, finite weights."""

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from pipeline.errors import InputError
from pipeline.features import FEATURE_NAMES, NF
from pipeline.io.weights_table import weight_arrays


def _table(order=None):
    order = np.arange(NF) if order is None else order
    return {
        "feature": [FEATURE_NAMES[k] for k in order],
        "weight": [float(k) for k in order],
        "normaliser": [1.0 + k for k in order],
        "identifiable": [k % 2 == 0 for k in order],
    }


def test_rows_in_any_order_come_back_in_feature_order():
    order = np.random.default_rng(0).permutation(NF)
    weight, identifiable, normaliser = weight_arrays(_table(order), "w")
    assert_array_equal(weight, np.arange(NF, dtype=float))
    assert_array_equal(normaliser, 1.0 + np.arange(NF))
    assert_array_equal(identifiable, np.arange(NF) % 2 == 0)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: t["weight"].__setitem__(3, float("nan")), rf"^w: feature {FEATURE_NAMES[3]}: weight nan"),
        (lambda t: t["weight"].__setitem__(3, -1.0), rf"^w: feature {FEATURE_NAMES[3]}: weight -1, expected"),
        (lambda t: t["normaliser"].__setitem__(2, 0.0), rf"^w: feature {FEATURE_NAMES[2]}: normaliser 0, expected"),
        (
            lambda t: t["feature"].__setitem__(1, FEATURE_NAMES[0]),
            rf"^w: feature\(s\) given twice: {FEATURE_NAMES[0]}$",
        ),
        (lambda t: t["feature"].__setitem__(1, "nope"), r"^w: unknown feature\(s\) nope$"),
        (lambda t: [v.pop() for v in t.values()], rf"^w: missing feature\(s\) {FEATURE_NAMES[-1]}$"),
    ],
)
def test_bad_rows_are_refused_naming_the_feature(edit, match):
    table = _table()
    edit(table)
    with pytest.raises(InputError, match=match):
        weight_arrays(table, "w")
