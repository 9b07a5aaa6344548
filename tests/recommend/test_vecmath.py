"""The vectorisable log and exp of the compiled kernels against numpy's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_array_equal

from rotorbase.sizing.recommend import _vecmath as V


def test_log_over_the_whole_double_range():
    rng = np.random.default_rng(0)
    x = np.exp(rng.uniform(-700.0, 700.0, 200_000))
    x = np.concatenate([x, rng.uniform(0.5, 2.0, 50_000), [5e-324, 1e-310, 2.2250738585072014e-308, 1.0, 1.7976931348623157e308]])
    ref = np.log(x)
    # Relative 5e-16 away from 1 (about 2 ulp), absolute 3e-16 near 1 where log -> 0.
    assert np.all(np.abs(V.log_array(x) - ref) <= np.maximum(5e-16 * np.abs(ref), 3e-16))


def test_exp_over_its_range():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-708.0, 709.4, 200_000), rng.uniform(-1.0, 1.0, 50_000), [0.0, -0.0, 1e-300, -1e-300]])
    ref = np.exp(x)
    assert np.all(np.abs(V.exp_array(x) / ref - 1.0) <= 3e-16)  # about 1.5 ulp
    top = np.linspace(709.4, 709.78, 1000)  # the last 0.38 below overflow: the series is longer
    assert np.all(np.abs(V.exp_array(top) / np.exp(top) - 1.0) <= 1e-13)


def test_special_values_follow_ieee():
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x = np.array([0.0, -0.0, -1.0, -np.inf, np.inf, np.nan])
        assert_array_equal(V.log_array(x), np.log(x))
        y = np.array([-np.inf, np.inf, np.nan, 710.0, 1e6, -1e6, -709.0])
        assert_array_equal(V.exp_array(y), np.array([0.0, np.inf, np.nan, np.inf, np.inf, 0.0, 0.0]))


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=1e-300, max_value=1e300))
def test_log_exp_round_trip(x):
    # exp(log x) returns x to a few ulp of log's magnitude (the error of log x times x).
    y = V.exp_array([V.log_array([x])[0]])[0]
    assert y == pytest.approx(x, rel=2e-16 * max(1.0, abs(np.log(x))) * 4)


def test_kernels_compile_without_a_writable_cache(monkeypatch):
    """A read-only install: numba finds no cache location and the function is compiled
    in memory instead of being refused at import."""
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None)
    if impl is None or not hasattr(impl, "_locator_classes"):
        pytest.skip("this numba keeps its cache locators elsewhere: the read-only case cannot be simulated")
    monkeypatch.setattr(impl, "_locator_classes", [])  # no writable cache location anywhere

    @V.compiled(cache=True, error_model="numpy")
    def twice(x):
        return 2.0 * x

    assert twice(1.5) == 3.0
