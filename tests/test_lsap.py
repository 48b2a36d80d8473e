"""gridform._lsap (numpy) returns scipy's linear_sum_assignment, entry for entry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from gridform import _lsap
from gridform import assignment as asg
from gridform.graph import l1_cost_matrix


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 14),
    st.sampled_from([2, 3, 10, 1000]),
    st.sampled_from([0.0, 0.3, 0.7]),
)
def test_same_assignment_as_scipy(seed, n, spread, forbidden):
    rng = np.random.default_rng(seed)
    cost = rng.integers(0, spread, size=(n, n)).astype(np.float64)
    cost[rng.random((n, n)) < forbidden] = np.inf
    try:
        rows, cols = linear_sum_assignment(cost)
    except ValueError:
        with pytest.raises(ValueError, match="infeasible"):
            _lsap.linear_sum_assignment(cost)
        return
    assert np.array_equal(_lsap.linear_sum_assignment(cost)[rows], cols)


def test_large_weights_stay_exact():
    # lap's LAPJV took entries >= 1e6 as infinite and got this one wrong
    cost = np.array([[1e12 + 1, 5e12], [2e12, 1e12 + 3]])
    assert _lsap.linear_sum_assignment(cost).tolist() == [0, 1]


@pytest.mark.parametrize(
    "bad", [np.array([[np.nan, 1.0], [1.0, 1.0]]), np.array([[-np.inf, 1.0], [1.0, 1.0]])]
)
def test_invalid_entries(bad):
    with pytest.raises(ValueError, match="invalid numeric entries"):
        _lsap.linear_sum_assignment(bad)


def test_not_square():
    with pytest.raises(ValueError, match=r"square matrix, got shape \(2, 3\)"):
        _lsap.linear_sum_assignment(np.zeros((2, 3)))


def test_assign_targets_is_the_same_either_way(monkeypatch):
    rng = np.random.default_rng(3)
    start = rng.integers(0, 12, size=(30, 2))
    target = rng.permutation(np.argwhere(np.ones((12, 12), bool)))[:30]
    cost = l1_cost_matrix(start, target)
    with_numpy = asg.assign_targets(cost, target, start=start)  # 30 <= NUMPY_ASSIGNMENT_MAX
    monkeypatch.setattr(asg, "NUMPY_ASSIGNMENT_MAX", 0)
    with_scipy = asg.assign_targets(cost, target, start=start)
    assert np.array_equal(with_scipy, with_numpy)


@settings(max_examples=6, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(150, 200))
def test_same_assignment_as_scipy_up_to_the_threshold(seed, n):
    """The largest matrices the numpy copy takes: grid distances, many ties."""
    assert n <= asg.NUMPY_ASSIGNMENT_MAX
    rng = np.random.default_rng(seed)
    start, target = rng.integers(0, 20, size=(n, 2)), rng.integers(0, 20, size=(n, 2))
    cost = l1_cost_matrix(start, target)
    rows, cols = linear_sum_assignment(cost)
    assert np.array_equal(_lsap.linear_sum_assignment(cost)[rows], cols)
