"""ΔΦ written block by block to a file and mapped back: the bytes and the magnitude of the whole array's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_array_equal

from pipeline.errors import InputError
from pipeline.ioc import feature_differences
from pipeline.ioc.difference_file import DifferenceFile


@settings(max_examples=25, deadline=None)
@given(cuts=st.lists(st.integers(0, 7), max_size=4), seed=st.integers(0, 2**31 - 1))
def test_blocks_map_back_to_the_whole_arrays_differences_and_magnitude_to_the_bit(tmp_path_factory, cuts, seed):
    rng = np.random.default_rng(seed)
    phi = rng.standard_normal((7, 6, 5)) * rng.uniform(1e-4, 1e4, 5)
    file = DifferenceFile(tmp_path_factory.mktemp("scratch"))
    bounds = [0, *sorted(cuts), 7]
    for start, stop in zip(bounds[:-1], bounds[1:]):
        file.add(phi[start:stop])
    delta = file.array()
    assert isinstance(delta, np.memmap) and not delta.flags.writeable
    assert_array_equal(delta, feature_differences(phi))
    assert_array_equal(file.magnitude(), np.sqrt(np.mean(phi.reshape(-1, 5) ** 2, axis=0)))  # pi_irl's expression


def test_no_block_gives_no_array_and_blocks_of_other_shapes_are_refused(tmp_path):
    empty = DifferenceFile(tmp_path)
    empty.add(np.zeros((0, 4, 3)))
    assert empty.array() is None and empty.magnitude() is None
    file = DifferenceFile(tmp_path)
    file.add(np.ones((2, 4, 3)))
    with pytest.raises(InputError, match=r"blocks of \(5, 3\) samples × features after \(3, 3\)"):
        file.add(np.ones((1, 5, 3)))
    with pytest.raises(InputError, match="expected shape"):
        file.add(np.ones((2, 1, 3)))
    assert file.path != empty.path and file.path.parent == tmp_path
