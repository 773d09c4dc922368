"""The normaliser's moments: summed block after block (take by take) they give the bits of the whole array's,
and the normaliser of :func:`difference_normaliser`."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_array_equal

from pipeline.errors import InputError
from pipeline.ioc.difference_scale import difference_moments, difference_normaliser


def _phi(seed: int, d: int, k: int = 12, f: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    phi = rng.standard_normal((d, k + 1, f)) * rng.uniform(1e-3, 1e3, f)  # features of unrelated units
    phi[:, :, 0] = 5.0  # one that never changes: not identifiable
    return phi


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.lists(st.integers(1, 9), min_size=1, max_size=6))
def test_moments_summed_block_by_block_are_the_whole_arrays_to_the_bit(seed, sizes):
    phi = _phi(seed, sum(sizes))
    moments = None
    for block in np.split(phi, np.cumsum(sizes)[:-1]):
        moments = difference_moments(block, moments)
    whole = difference_moments(phi)
    assert moments.differences == whole.differences == phi.shape[0] * (phi.shape[1] - 1)
    assert moments.values == whole.values == phi.shape[0] * phi.shape[1]
    assert_array_equal(moments.difference_squares, whole.difference_squares)
    assert_array_equal(moments.value_squares, whole.value_squares)
    # the normaliser the fit used before the moments, on the whole array: the same bits
    expected = difference_normaliser(
        phi[:, 1:] - phi[:, :1], magnitude=np.sqrt(np.mean(phi.reshape(-1, phi.shape[-1]) ** 2, axis=0))
    )
    for got, want in zip(moments.normaliser(), expected):
        assert_array_equal(got, want)
    assert not expected[1][0] and expected[1][1:].all()


def test_moments_refuse_a_non_finite_or_misshapen_phi_by_position():
    phi = _phi(0, 3)
    phi[2, 4, 1] = np.nan
    with pytest.raises(InputError, match="demonstration 2, sample 4, feature 1"):
        difference_moments(phi)
    with pytest.raises(InputError, match="K ≥ 1"):
        difference_moments(np.zeros((3, 1, 2)))
