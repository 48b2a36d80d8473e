"""Tests of the makespan optimum of unlabeled MAPF (gridform.baselines).

The oracle is a brute-force breadth-first search over joint configurations (sets of
occupied cells) of tiny instances, enumerating every joint move allowed by each
semantics; every returned trajectory is checked by the independent validator.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gridform.baselines.flow as flow_mod
import gridform.baselines.milp as milp_mod
from gridform.baselines import OptimalPlan, bottleneck_lower_bound, optimal_makespan
from gridform.exceptions import (
    GridformError,
    InfeasibleTransitionError,
    InvalidFormationError,
    InvalidInputError,
    InvalidObstaclesError,
    SolverError,
    TimeLimitError,
)
from gridform.validator import validate_trajectory

Cell = tuple[int, int]


# ------------------------------------------------------------------ brute force


def _neighbours(free: np.ndarray, c: Cell) -> list[Cell]:
    r, k = c
    out = []
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        rr, cc = r + dr, k + dc
        if 0 <= rr < free.shape[0] and 0 <= cc < free.shape[1] and free[rr, cc]:
            out.append((rr, cc))
    return out


def _joint_moves(free: np.ndarray, config: frozenset[Cell], following: bool) -> Iterator[frozenset]:
    agents = sorted(config)
    options = [[a, *_neighbours(free, a)] for a in agents]
    for choice in itertools.product(*options):
        if len(set(choice)) < len(choice):  # vertex conflict
            continue
        moves = {(a, b) for a, b in zip(agents, choice) if a != b}
        if any((b, a) in moves for a, b in moves):  # swap
            continue
        if not following and any(b in config for _, b in moves):  # enters an occupied cell
            continue
        yield frozenset(choice)


def brute_makespan(free: np.ndarray, starts, goals, following: bool) -> int | None:
    """Least number of steps from the start set to the goal set, or None."""
    start = frozenset(map(tuple, np.asarray(starts).tolist()))
    goal = frozenset(map(tuple, np.asarray(goals).tolist()))
    seen = {start}
    layer = [start]
    depth = 0
    while layer:
        if goal in layer:
            return depth
        nxt = []
        for config in layer:
            for succ in _joint_moves(free, config, following):
                if succ not in seen:
                    seen.add(succ)
                    nxt.append(succ)
        layer = nxt
        depth += 1
    return None


def _random_instance(rng: np.random.Generator, shape: tuple[int, int], n: int, p_block: float):
    free = rng.random(shape) >= p_block
    cells = np.argwhere(free)
    if len(cells) < n:
        return None
    starts = cells[rng.choice(len(cells), n, replace=False)]
    goals = cells[rng.choice(len(cells), n, replace=False)]
    return free, starts, goals


def _assert_valid(plan: OptimalPlan, free, starts, goals, following: bool) -> None:
    free = np.asarray(free, dtype=bool)
    traj = plan.trajectory
    assert traj.shape == (plan.makespan + 1, len(starts), 2)
    assert traj.dtype == np.int64
    violations = validate_trajectory(
        traj, shape=free.shape, obstacles=~free, start=starts, target=goals, following=following
    )
    assert violations == [], [str(v) for v in violations]


# ----------------------------------------------------------------- hand examples


def test_row_shift_following_vs_strict():
    free = np.ones((1, 4), dtype=bool)
    starts = [[0, 0], [0, 1], [0, 2]]
    goals = [[0, 1], [0, 2], [0, 3]]
    loose = optimal_makespan(starts, goals, ~free, following=True)
    strict = optimal_makespan(starts, goals, ~free, following=False)
    assert (loose.makespan, strict.makespan) == (1, 3)
    assert loose.following is True and strict.following is False
    assert loose.lb_makespan == strict.lb_makespan == 1
    _assert_valid(loose, free, starts, goals, True)
    _assert_valid(strict, free, starts, goals, False)
    # the goals are a set: any order gives the same optimum
    assert optimal_makespan(starts, goals[::-1], ~free, following=False).makespan == 3


def test_already_there_is_makespan_zero():
    free = np.ones((2, 2), dtype=bool)
    for following in (True, False):
        plan = optimal_makespan([[0, 0], [1, 1]], [[1, 1], [0, 0]], ~free, following=following)
        assert plan.makespan == 0
        assert plan.trajectory.tolist() == [[[0, 0], [1, 1]]]


def test_corridor_cell_costs_more_than_the_bottleneck_bound():
    # both agents must pass the cell (1, 0): one of them waits a step
    free = np.array([[1, 0, 1], [1, 1, 1], [1, 0, 1]], dtype=bool)
    starts = [[0, 0], [2, 0]]
    goals = [[0, 2], [2, 2]]
    assert bottleneck_lower_bound(starts, goals, ~free) == 4
    plan = optimal_makespan(starts, goals, ~free)
    assert plan.lb_makespan == 4
    assert plan.makespan == brute_makespan(free, starts, goals, True) == 5
    _assert_valid(plan, free, starts, goals, True)
    strict = optimal_makespan(starts, goals, ~free, following=False)
    assert strict.makespan == brute_makespan(free, starts, goals, False) == 6
    _assert_valid(strict, free, starts, goals, False)


def test_filing_into_a_dead_end():
    free = np.array([[1, 1, 1, 1], [1, 0, 0, 0]], dtype=bool)
    starts = [[1, 0], [0, 0]]
    goals = [[0, 2], [0, 3]]
    assert optimal_makespan(starts, goals, ~free).makespan == 3  # the follower is one behind
    assert optimal_makespan(starts, goals, ~free, following=False).makespan == 4


def test_obstacles_accept_a_zero_one_matrix():
    plan = optimal_makespan([[0, 0]], [[1, 2]], [[0, 0, 1], [0, 0, 0]])
    assert plan.makespan == 3


# --------------------------------------------------------- against brute force

_TINY = [((2, 3), 2), ((2, 3), 3), ((3, 3), 2), ((3, 3), 3), ((2, 4), 3), ((3, 4), 2)]


@pytest.mark.parametrize("following", [True, False])
def test_agrees_with_brute_force_on_tiny_instances(following):
    rng = np.random.default_rng(20240611 + following)
    checked = 0
    infeasible = 0
    for _ in range(25):
        for shape, n in _TINY:
            inst = _random_instance(rng, shape, n, p_block=0.2)
            if inst is None:
                continue
            free, starts, goals = inst
            want = brute_makespan(free, starts, goals, following)
            if want is None:
                with pytest.raises(InfeasibleTransitionError, match="cannot be reached"):
                    optimal_makespan(starts, goals, ~free, following=following)
                infeasible += 1
                continue
            plan = optimal_makespan(starts, goals, ~free, following=following)
            assert plan.makespan == want, (free.astype(int).tolist(), starts, goals)
            assert plan.lb_makespan <= plan.makespan
            _assert_valid(plan, free, starts, goals, following)
            checked += 1
    assert checked > 100 and infeasible > 0


def test_strict_never_below_following():
    rng = np.random.default_rng(7)
    for _ in range(30):
        free, starts, goals = _random_instance(rng, (3, 4), 4, p_block=0.0)
        loose = optimal_makespan(starts, goals, ~free, following=True)
        strict = optimal_makespan(starts, goals, ~free, following=False)
        assert loose.lb_makespan <= loose.makespan <= strict.makespan


@settings(max_examples=25)
@given(
    seed=st.integers(0, 2**32 - 1),
    rows=st.integers(2, 6),
    cols=st.integers(2, 6),
    n=st.integers(1, 8),
    following=st.booleans(),
)
def test_trajectory_is_valid_on_small_grids(seed, rows, cols, n, following):
    rng = np.random.default_rng(seed)
    inst = _random_instance(rng, (rows, cols), min(n, rows * cols), p_block=0.15)
    if inst is None:
        return
    free, starts, goals = inst
    try:
        plan = optimal_makespan(starts, goals, ~free, following=following)
    except InfeasibleTransitionError:
        return
    assert plan.makespan >= bottleneck_lower_bound(starts, goals, ~free)
    _assert_valid(plan, free, starts, goals, following)


def test_swap_free_network_agrees_with_the_gadget_network():
    # differential: the default network (swaps removed afterwards) against Yu & LaValle's
    # edge gadget, at the optimum and one step below it
    rng = np.random.default_rng(3)
    for _ in range(40):
        shape = (int(rng.integers(2, 7)), int(rng.integers(2, 7)))
        inst = _random_instance(rng, shape, int(rng.integers(1, 9)), p_block=0.15)
        if inst is None:
            continue
        free, starts, goals = inst
        try:
            plan = optimal_makespan(starts, goals, ~free)
        except InfeasibleTransitionError:
            continue
        graph = flow_mod._build_graph(free)
        s_idx = graph.index[starts[:, 0], starts[:, 1]]
        g_idx = graph.index[goals[:, 0], goals[:, 1]]
        ds, dg = flow_mod._nearest(graph, s_idx), flow_mod._nearest(graph, g_idx)
        d = flow_mod._distances(graph, s_idx).min(axis=0)  # the super-source BFS is right
        reach = np.isfinite(d)
        assert (ds[reach] == d[reach]).all() and (ds[~reach] > 10**9).all()
        for T in (plan.makespan - 1, plan.makespan):
            if T < 0:
                continue
            got = flow_mod._flow_paths(graph, ds, dg, s_idx, g_idx, T, gadget=True)
            assert (got is not None) == (T == plan.makespan)
            if got is not None:
                gadget_plan = OptimalPlan(T, graph.cells[got], True, plan.lb_makespan)
                _assert_valid(gadget_plan, free, starts, goals, True)


def test_uncross_swaps():
    # agents 0 and 1 swap cells 0 and 1 at step 1, then go on
    paths = np.array([[0, 1, 5], [1, 0, 5], [2, 0, 6]])
    fixed = flow_mod._uncross_swaps(paths)
    assert fixed.tolist() == [[0, 1, 5], [0, 1, 5], [0, 2, 6]]


# -------------------------------------------------- never above gridform's plans


@pytest.mark.parametrize("following", [False, True])
def test_never_above_plan_transition(following):
    from gridform.transition import plan_transition  # local: keep this file's other tests apart

    rng = np.random.default_rng(99)
    compared = 0
    for _ in range(20):
        shape = (int(rng.integers(4, 8)), int(rng.integers(4, 8)))
        inst = _random_instance(rng, shape, int(rng.integers(2, 7)), p_block=0.1)
        if inst is None:
            continue
        free, starts, goals = inst
        try:
            opt = optimal_makespan(starts, goals, ~free, following=following)
        except InfeasibleTransitionError:
            continue
        try:
            plan = plan_transition(starts, goals, ~free, shape=free.shape, following=following)
        except InfeasibleTransitionError:
            continue
        if plan.status != "done":
            continue
        assert opt.makespan <= plan.metrics.makespan
        compared += 1
    assert compared >= 5


# ---------------------------------------------------------------- bottleneck


def test_bottleneck_lower_bound():
    free = np.ones((3, 3), dtype=bool)
    # min-max matching: (0,0)->(0,1) and (2,2)->(2,1) both cost 1
    assert bottleneck_lower_bound([[0, 0], [2, 2]], [[2, 1], [0, 1]], ~free) == 1
    free[1, :2] = False  # the wall forces a detour for any agent crossing it
    assert bottleneck_lower_bound([[0, 0]], [[2, 0]], ~free) == 6


# ----------------------------------------------------------------- bad input

_OPEN = np.zeros((2, 3), dtype=bool)  # no obstacles


@pytest.mark.parametrize(
    ("obstacles", "start", "target", "error", "match"),
    [
        (
            np.ones(3, dtype=bool),
            [[0, 0]],
            [[0, 1]],
            InvalidObstaclesError,
            r"obstacles must be .*\(3,\)",
        ),
        ([[0, 2, 1]], [[0, 0]], [[0, 1]], InvalidObstaclesError, "obstacles must be a binary"),
        (
            _OPEN,
            [[0, 0]],
            [[0, 1], [1, 1]],
            InvalidFormationError,
            "target has 2 cells, start has 1",
        ),
        (_OPEN, [[0, 5]], [[0, 1]], InvalidFormationError, r"start cell \(0, 5\) .* off the 2x3"),
        (_OPEN, [[0, 0]], [[-1, 1]], InvalidFormationError, r"target cell \(-1, 1\)"),
        (
            _OPEN,
            [[0, 0], [0, 0]],
            [[0, 1], [1, 1]],
            InvalidFormationError,
            r"start .* same cell \(0, 0\)",
        ),
        (_OPEN, [[[0, 0]]], [[0, 1]], InvalidFormationError, r"start must be .*\(1, 1, 2\)"),
        (_OPEN, [[0, 0]], [[0, 0.5]], InvalidFormationError, "target cells must be integers"),
        (
            [[0, 1, 0]],
            [[0, 1]],
            [[0, 2]],
            InvalidObstaclesError,
            r"start cell \(0, 1\) of agent 0 is blocked",
        ),
        (
            [[0, 1, 0]],
            [[0, 0]],
            [[0, 1]],
            InvalidObstaclesError,
            r"target cell \(0, 1\) of agent 0 is blocked",
        ),
    ],
)
def test_bad_input(obstacles, start, target, error, match):
    with pytest.raises(error, match=match):
        optimal_makespan(start, target, obstacles)
    with pytest.raises(error, match=match):
        bottleneck_lower_bound(start, target, obstacles)


def test_unreachable_goal_names_the_cell():
    free = np.array([[1, 1, 0, 1]], dtype=bool)
    with pytest.raises(InfeasibleTransitionError, match=r"target cell \(0, 3\) cannot be reached"):
        optimal_makespan([[0, 0]], [[0, 3]], ~free)
    with pytest.raises(InfeasibleTransitionError, match=r"holds 0 starts and 1 targets"):
        bottleneck_lower_bound([[0, 0], [0, 1]], [[0, 0], [0, 3]], ~free)
    with pytest.raises(InfeasibleTransitionError, match=r"target cell \(0, 3\)"):
        optimal_makespan([[0, 0], [0, 1]], [[0, 0], [0, 3]], ~free, following=False)


@pytest.mark.parametrize("bad", [-1, 2.5, True, "3"])
def test_bad_max_makespan(bad):
    with pytest.raises(InvalidInputError, match="max_makespan must be"):
        optimal_makespan([[0, 0]], [[0, 1]], _OPEN, max_makespan=bad)


@pytest.mark.parametrize("bad", [1, "yes", None])
def test_bad_following(bad):
    with pytest.raises(InvalidInputError, match="following must be True or False"):
        optimal_makespan([[0, 0]], [[0, 1]], _OPEN, following=bad)


def test_starts_as_formation_matrix():
    starts = np.array([[True, False, False], [True, False, False]])
    plan = optimal_makespan(starts, [[0, 2], [1, 2]], _OPEN)
    assert plan.makespan == 2
    assert plan.trajectory[0].tolist() == [[0, 0], [1, 0]]


def test_max_makespan_too_small():
    free = np.ones((1, 4), dtype=bool)
    starts, goals = [[0, 0], [0, 1], [0, 2]], [[0, 1], [0, 2], [0, 3]]
    # below the bottleneck bound
    with pytest.raises(InfeasibleTransitionError, match="max_makespan=0"):
        optimal_makespan(starts, goals, ~free, max_makespan=0)
    # above the bound but below the strict optimum (3)
    with pytest.raises(InfeasibleTransitionError, match="max_makespan=2"):
        optimal_makespan(starts, goals, ~free, following=False, max_makespan=2)
    assert optimal_makespan(starts, goals, ~free, following=False, max_makespan=3).makespan == 3
    assert optimal_makespan(starts, goals, ~free, max_makespan=1).makespan == 1


def test_milp_size_guard(monkeypatch):
    monkeypatch.setattr(milp_mod, "MAX_MILP_VARIABLES", 5)
    free = np.ones((1, 4), dtype=bool)
    starts, goals = [[0, 0], [0, 1], [0, 2]], [[0, 1], [0, 2], [0, 3]]
    with pytest.raises(InvalidInputError, match="more than MAX_MILP_VARIABLES=5"):
        optimal_makespan(starts, goals, ~free, following=False)
    assert optimal_makespan(starts, goals, ~free, following=True).makespan == 1


def test_plan_is_frozen():
    plan = optimal_makespan([[0, 0]], [[1, 2]], _OPEN)
    with pytest.raises(AttributeError):
        plan.makespan = 0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("status", "error"), [(1, TimeLimitError), (4, SolverError)], ids=["limit", "other"]
)
def test_milp_without_an_answer_raises_an_error_of_the_tree(monkeypatch, status, error):
    """HiGHS stopping without a solution is a gridform error (not a bare RuntimeError)."""
    from types import SimpleNamespace

    monkeypatch.setattr(
        milp_mod, "milp", lambda **kw: SimpleNamespace(status=status, x=None, message="stop")
    )
    edges = np.array([[0, 1], [1, 2]])
    ds, dg = np.array([0, 0, 1]), np.array([1, 0, 0])
    with pytest.raises(error, match="HiGHS stopped without a solution for makespan 2: stop"):
        milp_mod.rule_paths_milp(3, edges, ds, dg, np.array([0, 1]), 2)
    assert issubclass(error, GridformError)
