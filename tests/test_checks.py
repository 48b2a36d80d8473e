"""The argument checks of gridform._checks, and the public kernels that use them."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gridform import _checks as C
from gridform.assignment import assign_targets, bottleneck_assignment, constrained_assignment
from gridform.exceptions import InvalidFormationError, InvalidInputError
from gridform.graph import l1_cost_matrix
from gridform.grid import as_cells
from gridform.transition import plan_transition


@pytest.mark.parametrize(
    ("value", "minimum", "match"),
    [
        (True, None, "n must be an integer, got True"),
        (2.0, None, r"n must be an integer, got 2\.0"),
        ("3", 0, "n must be an integer >= 0, got '3'"),
        (-1, 0, "n must be an integer >= 0, got -1"),
        (None, 1, "n must be an integer >= 1, got None"),
    ],
)
def test_as_int_refuses(value, minimum, match):
    with pytest.raises(InvalidInputError, match=match):
        C.as_int(value, "n", minimum=minimum)


@given(st.integers(min_value=-(10**30), max_value=10**30))
def test_as_int_keeps_every_python_integer(v):
    assert C.as_int(v, "n") == v
    if v >= 1:
        assert C.as_positive_int(v, "n") == v
    else:
        with pytest.raises(InvalidInputError, match="n must be a positive integer"):
            C.as_positive_int(v, "n")


def test_as_int_uses_the_error_class_given():
    with pytest.raises(InvalidFormationError, match="x must be an integer >= 1, got 0"):
        C.as_int(0, "x", minimum=1, error=InvalidFormationError)


@pytest.mark.parametrize("bad", ["true", 1, 0, None, np.array([True])])
def test_as_bool_refuses_non_booleans(bad):
    with pytest.raises(InvalidInputError, match="following must be True or False"):
        C.as_bool(bad, "following")
    assert C.as_bool(np.bool_(True), "following") is True


def test_as_choice_lists_the_choices():
    assert C.as_choice("a", "mode", ("a",)) == "a"
    with pytest.raises(InvalidInputError, match="mode must be 'a', got 'b'"):
        C.as_choice("b", "mode", ("a",))
    with pytest.raises(InvalidInputError, match=r"mode must be 'a', 'b' or 'c', got \['a'\]"):
        C.as_choice(["a"], "mode", ("a", "b", "c"))


@pytest.mark.parametrize(
    ("shape", "match"),
    [
        (5, r"shape must be a pair \(rows, cols\), got 5"),
        ((1, 2, 3), r"shape must be a pair \(rows, cols\), got \(1, 2, 3\)"),
        ((2.5, 3), "of integers, got"),
        (("2", 3), "of integers, got"),
        ((True, 3), "of integers, got"),
        ((1j, 3), "of integers, got"),
        ((float("nan"), 3), "of integers, got"),
        ((0, 3), r"shape must be positive, got \(0, 3\)"),
    ],
)
def test_as_shape_refuses(shape, match):
    with pytest.raises(InvalidInputError, match=match):
        C.as_shape(shape)


def test_as_shape_accepts_huge_and_integral_floats():
    assert C.as_shape((10**18, 10**18)) == (10**18, 10**18)
    assert C.as_shape((np.int32(3), 4.0)) == (3, 4)


@pytest.mark.parametrize("bad", [0, -1, float("nan"), float("inf"), "1", True])
def test_as_time_limit_refuses(bad):
    with pytest.raises(InvalidInputError, match="t must be a number of seconds > 0"):
        C.as_time_limit(bad, "t")


def test_as_time_limit_accepts():
    assert C.as_time_limit(None) is None
    assert C.as_time_limit(np.float32(0.5)) == 0.5


@pytest.mark.parametrize("bad", [0, -2, 1.0, True, "2"])
def test_as_workers_refuses(bad):
    with pytest.raises(InvalidInputError, match="--workers must be a positive integer or -1"):
        C.as_workers(bad, "--workers")


def test_as_workers_minus_one_is_every_cpu():
    assert C.as_workers(-1) == (os.cpu_count() or 1)
    assert C.as_workers(3) == 3


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ([["a", "b"]], "start must be a numeric array"),
        (None, "start must be a numeric array, got None"),
        ([[1, 2], [3]], "start must be a numeric array"),
        ([[10**30, 0]], "start must be a numeric array"),
        ([[1 + 2j, 0]], "start must hold real numbers, got complex values"),
        ({"a": 1}, "start must be a numeric array"),
    ],
)
def test_as_real_array_refuses(value, match):
    with pytest.raises(InvalidInputError, match=match):
        C.as_real_array(value, "start")


def test_as_real_array_output_is_long_input_cut_to_one_short_line():
    with pytest.raises(InvalidInputError) as info:
        C.as_real_array([["x"] * 1000], "start")
    assert len(str(info.value)) < 120 and "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("cost", "match"),
    [
        ([], "cost must be a non-empty 2-D matrix, got shape"),
        ([1.0, 2.0], r"cost must be a non-empty 2-D matrix, got shape \(2,\)"),
        ([[1.0, 2.0]], r"cost must be a square \(N, N\) matrix, got shape \(1, 2\)"),
        ([[1.0, np.nan], [0, 0]], r"cost has NaN at \(0, 1\)"),
        ([[1.0, 0], [-2.0, 0]], r"cost has a negative value -2\.0 at \(1, 0\)"),
        ([[1.0, 0], [-np.inf, 0]], r"cost has a negative value -inf at \(1, 0\)"),
        ([["a"]], "cost must be a numeric array"),
        ([[1j]], "cost must hold real numbers"),
    ],
)
def test_public_kernels_refuse_bad_costs(cost, match):
    for kernel in (assign_targets, bottleneck_assignment, constrained_assignment):
        with pytest.raises(InvalidInputError, match=match):
            kernel(cost)


def test_kernels_keep_inf_as_a_forbidden_pair():
    c = np.array([[1.0, np.inf], [np.inf, 2.0]])
    assert assign_targets(c).tolist() == [0, 1]
    assert bottleneck_assignment(c) == 2.0
    assert constrained_assignment(c, objective="balanced").tolist() == [0, 1]


def test_kernels_check_the_cells_beside_the_costs():
    c = np.zeros((2, 2))
    with pytest.raises(InvalidInputError, match="target has 3 cells, the cost matrix has 2"):
        assign_targets(c, [[0, 0], [0, 1], [0, 2]])
    with pytest.raises(InvalidInputError, match="start cells must be integers"):
        assign_targets(c, [[0, 0], [0, 1]], start=[[0.5, 0], [1, 1]])
    with pytest.raises(InvalidInputError, match="lower must be a number or None"):
        bottleneck_assignment(c, lower="1")


@pytest.mark.parametrize(
    ("start", "match"),
    [
        ([[0, 0, 0]], r"start must be a non-empty \(N, 2\) array, got shape \(1, 3\)"),
        (np.zeros((0, 2)), r"start must be a non-empty \(N, 2\) array"),
        ([[0.5, 0]], "start cells must be integers"),
        ([[1e30, 0]], r"start cells must be below 2\*\*62"),
        ([[np.nan, 0]], "start cells must be integers"),
    ],
)
def test_l1_cost_matrix_refuses_bad_cells(start, match):
    with pytest.raises(InvalidInputError, match=match):
        l1_cost_matrix(start, [[0, 0]])


@given(
    st.lists(st.tuples(st.integers(-50, 50), st.integers(-50, 50)), min_size=1, max_size=8),
    st.lists(st.tuples(st.integers(-50, 50), st.integers(-50, 50)), min_size=1, max_size=8),
)
def test_l1_cost_matrix_is_the_l1_distance(a, b):
    got = l1_cost_matrix(a, b)
    want = [[abs(p[0] - q[0]) + abs(p[1] - q[1]) for q in b] for p in a]
    assert got.tolist() == want


# ---------------------------------------------------- the API examples


def test_plan_transition_refuses_strings_none_and_complex():
    with pytest.raises(InvalidFormationError, match="start must be a numeric array"):
        plan_transition([["a", "b"]] * 5, [[0, 0]] * 5)
    with pytest.raises(InvalidFormationError, match="start must be a numeric array, got None"):
        plan_transition(None, [[0, 0]])
    with pytest.raises(InvalidFormationError, match="target must be a numeric array, got None"):
        plan_transition([[0, 0]], None, shape=(2, 2))
    with pytest.raises(InvalidFormationError, match="start must hold real numbers"):
        plan_transition([[1 + 0j, 0]], [[0, 0]], shape=(2, 2))
    with pytest.raises(InvalidFormationError, match="formation must hold real numbers"):
        as_cells(np.array([[1j, 0]]))


def test_plan_transition_refuses_bad_obstacles_early():
    from gridform.exceptions import InvalidObstaclesError

    with pytest.raises(InvalidObstaclesError, match="obstacles must be a numeric array"):
        plan_transition([[0, 0]], [[0, 1]], [["#"]], shape=(2, 2))


@pytest.mark.parametrize("bad", [math.nan, -1])
def test_plan_transition_time_limit_is_checked(bad):
    with pytest.raises(InvalidInputError, match="time_limit must be a number of seconds > 0"):
        plan_transition([[0, 0]], [[0, 1]], shape=(1, 2), time_limit=bad)


# ------------------------------------------- any value at the API boundary

_scalars = st.one_of(
    st.integers(-3, 6),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.booleans(),
    st.none(),
    st.text(max_size=2),
    st.complex_numbers(max_magnitude=5, allow_nan=False, allow_infinity=False),
)
_values = st.recursive(_scalars, lambda kids: st.lists(kids, max_size=4), max_leaves=12)
_shapes = st.one_of(st.none(), st.tuples(_scalars, _scalars), _values)


@given(_values, _values, st.one_of(st.none(), _values), _shapes)
def test_plan_transition_gives_a_plan_or_a_gridform_error(start, target, obstacles, shape):
    """Whatever the arguments, a valid plan or an exception of the package's tree."""
    from gridform.exceptions import GridformError
    from gridform.validator import validate

    try:
        plan = plan_transition(start, target, obstacles, shape=shape, max_memory=1 << 27)
    except GridformError:
        return
    assert validate(plan) == []


_coord = st.sampled_from([-1, 0, 1, 2, 3, 4, 5, 0, 1, 2, 3, 4])  # now and then off the grid
_cell = st.tuples(_coord, _coord).map(list)
_near_cells = st.lists(_cell, min_size=0, max_size=5, unique_by=tuple) | st.lists(_cell, max_size=3)
_near_shapes = st.none() | st.tuples(st.integers(0, 7), st.integers(0, 7))


@given(_near_cells, _near_cells, st.one_of(st.none(), _near_cells), _near_shapes)
def test_plan_transition_on_near_valid_input(start, target, obstacles, shape):
    """Cells a little off (negative, off the grid, duplicates, on obstacles, unequal
    counts): a plan the validator accepts, or an exception of the package's tree."""
    from gridform.exceptions import GridformError
    from gridform.validator import validate

    try:
        plan = plan_transition(start, target, obstacles, shape=shape)
    except GridformError:
        return
    assert validate(plan) == []
