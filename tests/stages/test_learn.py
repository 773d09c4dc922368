"""The learn stage's parameters of the plans' race are checked before any work."""

import pytest

from pipeline.errors import InputError
from pipeline.stages.learn import DEFAULTS, check_matching_params


@pytest.mark.parametrize(("key", "value"), [("select_race_z", -1.0), ("select_min_reaches", 1), ("select_race_z", "x")])
def test_a_race_parameter_out_of_range_is_refused_by_name(key, value):
    with pytest.raises(InputError, match=f"learn.{key}"):
        check_matching_params({**DEFAULTS, key: value})


def test_the_defaults_pass():
    check_matching_params(dict(DEFAULTS))
