"""Path allocation (the traffic-spreading tie-break ``spread=True``), loop removal and
path balancing: hand-computed cases, properties, and every kind of bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gridform.assignment import bfs_assignment
from gridform.exceptions import (
    InfeasibleTransitionError,
    InvalidFormationError,
    InvalidInputError,
    InvalidObstaclesError,
)
from gridform.graph import bfs_cost_matrix
from gridform.mapf import solve_unlabeled
from gridform.paths import allocate_paths, balance_paths, bfs_path, l1_path, remove_loops
from gridform.transition import plan_transition
from gridform.validator import validate
from test_assignment import maps
from test_transition import instances


def _check_shortest(paths, s, targets, free):
    full = bfs_cost_matrix(free, s, targets)
    for k, p in enumerate(paths):
        assert np.array_equal(p[0], s[k]) and np.array_equal(p[-1], targets[k])
        assert len(p) - 1 == full[k, k]  # shortest
        assert free[p[:, 0], p[:, 1]].all()
        assert (np.abs(np.diff(p, axis=0)).sum(axis=1) == 1).all()


@given(maps(), st.booleans())
def test_spread_paths_are_shortest_and_free(inst, kept):
    """On kept fields (all agents together) and on windows (one after the other)."""
    blocked, s, t = inst
    free = ~blocked
    perm, _, cache = bfs_assignment(free, s, t)
    if kept:
        paths = allocate_paths(s, t[perm], free, cache=cache, target_index=perm, spread=True)
    else:
        paths = allocate_paths(s, t[perm], free, spread=True)
    _check_shortest(paths, s, t[perm], free)


def _two_gaps(rows: int = 9, cols: int = 21):
    """A wall down the middle with a gap near the top and one near the bottom; a row
    of agents in the middle row on the left goes to the middle row on the right."""
    blocked = np.zeros((rows, cols), dtype=bool)
    blocked[:, cols // 2] = True
    blocked[[1, rows - 2], cols // 2] = False
    mid = rows // 2
    s = np.array([[mid, c] for c in range(cols // 2 - 1)])
    t = np.array([[mid, c] for c in range(cols // 2 + 2, cols)])[: len(s)]
    return blocked, s[: len(t)], t


def test_spread_sends_agents_through_both_gaps():
    blocked, s, t = _two_gaps()
    gap_rows = []
    for spread in (False, True):
        plan = plan_transition(s, t, blocked, spread=spread, method="pipeline")
        assert validate(plan) == []
        gap_rows.append({int(r) for p in plan.paths for r, c in p if c == blocked.shape[1] // 2})
        assert plan.metrics.makespan >= plan.metrics.lb_makespan
    fixed, spread_rows = gap_rows
    assert fixed == {1}  # up first: every agent takes the upper gap
    assert spread_rows == {1, 7}
    # and under the paper's rule the schedule is shorter (26 -> 22 steps when written):
    # one queue at each gap instead of one long queue
    m_fixed = plan_transition(s, t, blocked, method="pipeline").metrics.makespan
    m_spread = plan_transition(s, t, blocked, spread=True, method="pipeline").metrics.makespan
    assert m_spread < m_fixed


def test_solve_unlabeled_spreads_for_safe_only():
    blocked, s, t = _two_gaps()
    safe = solve_unlabeled(s, t, blocked)
    assert safe.metrics.makespan == solve_unlabeled(s, t, blocked, spread=True).metrics.makespan
    paper = solve_unlabeled(s, t, blocked, policy="paper")
    fixed = solve_unlabeled(s, t, blocked, policy="paper", spread=False)
    assert np.array_equal(paper.trajectory, fixed.trajectory)
    assert validate(safe) == [] and validate(paper) == []


@given(instances(dense=True), st.booleans(), st.sampled_from(["safe", "paper"]))
def test_property_spread_plans_are_valid(inst, following, policy):
    """Every plan with spread paths passes the validator; ``safe`` always completes."""
    s, t, O = inst
    try:
        plan = plan_transition(s, t, O, following=following, policy=policy, spread=True)
    except InfeasibleTransitionError:
        return
    assert validate(plan) == []
    assert plan.status == "done" or policy == "paper"
    assert plan.metrics.makespan >= plan.metrics.lb_makespan


def P(*cells):
    return np.array(cells, dtype=np.int64).reshape(-1, 2)


# ------------------------------------------------------------------ remove_loops
@pytest.mark.parametrize(
    ("path", "expected"),
    [
        # no loop: unchanged
        (P((0, 0), (0, 1), (1, 1)), P((0, 0), (0, 1), (1, 1))),
        # one cell
        (P((3, 4)), P((3, 4))),
        # back to the start, then on: the loop through (0, 1) is cut
        (P((0, 0), (0, 1), (0, 0), (1, 0)), P((0, 0), (1, 0))),
        # nested: (0,0) is seen again at index 4, then (0,1) at 5 -> keep 0, jump to 5, 6
        (
            P((0, 0), (0, 1), (1, 1), (1, 0), (0, 0), (0, 1), (0, 2)),
            P((0, 0), (0, 1), (0, 2)),
        ),
        # two separate loops
        (
            P((0, 0), (1, 0), (0, 0), (0, 1), (1, 1), (0, 1), (0, 2)),
            P((0, 0), (0, 1), (0, 2)),
        ),
        # a wait is a loop of length 0
        (P((0, 0), (0, 0), (0, 1)), P((0, 0), (0, 1))),
        # ends where it started: only the start is left
        (P((2, 2), (2, 3), (2, 2)), P((2, 2))),
    ],
)
def test_remove_loops_by_hand(path, expected):
    out = remove_loops(path)
    assert out.tolist() == expected.tolist()
    assert path.shape[0] >= out.shape[0]  # the input is not changed


_MOVES = [(0, 1), (1, 0), (0, -1), (-1, 0), (0, 0)]


@given(
    st.tuples(st.integers(-5, 5), st.integers(-5, 5)),
    st.lists(st.sampled_from(_MOVES), max_size=40),
)
def test_property_remove_loops(first, moves):
    """From the same start to the same end, a walk of 4-neighbour moves through no cell
    twice, made of the walk's cells in their order, never longer."""
    path = np.cumsum(np.array([first, *moves], dtype=np.int64).reshape(-1, 2), axis=0)
    out = remove_loops(path)
    assert out[0].tolist() == path[0].tolist() and out[-1].tolist() == path[-1].tolist()
    assert len(out) <= len(path)
    assert (np.abs(np.diff(out, axis=0)).sum(axis=1) == 1).all()
    assert len({tuple(c) for c in out.tolist()}) == len(out)
    # a subsequence of the input, in order
    it = iter(path.tolist())
    assert all(any(c == d for d in it) for c in out.tolist())


@pytest.mark.parametrize(
    ("path", "exc", "msg"),
    [
        (
            P((0, 0), (1, 1)),
            InvalidInputError,
            r"path is not a walk of 4-neighbour moves and "
            r"waits: \(0, 0\) to \(1, 1\) at index 0",
        ),
        (
            np.zeros((0, 2), dtype=int),
            InvalidInputError,
            r"path must be a non-empty \(N, 2\) array, got shape \(0, 2\)",
        ),
        (
            [0, 1, 2],
            InvalidInputError,
            r"path must be a non-empty \(N, 2\) array, got shape \(3,\)",
        ),
        ([[0.5, 1]], InvalidInputError, "path cells must be integers"),
        ([["a", "b"]], InvalidInputError, "path must be a numeric array"),
    ],
)
def test_remove_loops_bad_input(path, exc, msg):
    with pytest.raises(exc, match=msg):
        remove_loops(path)


# ----------------------------------------------------------------- balance_paths
def test_balance_paths_goal_rule_by_hand():
    # agent 1 is on its goal (0, 2) after 1 move; agent 0 passes it at index 2 (2 > 1):
    # agent 0 stops there and agent 1 takes agent 0's old tail to (0, 3)
    p = [P((0, 0), (0, 1), (0, 2), (0, 3)), P((1, 2), (0, 2))]
    for mode in ("paper", "safe"):
        new, swaps = balance_paths(p, mode=mode)
        assert swaps == 1
        assert [q.tolist() for q in new] == [
            [[0, 0], [0, 1], [0, 2]],
            [[1, 2], [0, 2], [0, 3]],
        ]
    assert p[0].tolist() == [[0, 0], [0, 1], [0, 2], [0, 3]]  # the input is not changed


def test_balance_paths_no_swap_when_the_goal_is_reached_later():
    # agent 1 reaches its goal (0, 1) after 3 moves, agent 0 passes it after 1: no swap
    p = [P((0, 0), (0, 1), (0, 2), (0, 3), (0, 4)), P((2, 2), (2, 1), (1, 1), (0, 1))]
    new, swaps = balance_paths(p)
    assert swaps == 0 and [q.tolist() for q in new] == [q.tolist() for q in p]


def test_balance_paths_ties_exchange_nothing():
    # goal rule: agent 0 passes (0, 2) after 2 moves, agent 1 is on it after 2 moves too;
    # start rule: agent 0 passes agent 2's start (3, 1) with 2 moves left, agent 2 has 2
    p = [
        P((0, 0), (0, 1), (0, 2), (0, 3)),
        P((2, 2), (1, 2), (0, 2)),
        P((3, 0), (3, 1), (3, 2), (3, 3)),
        P((3, 1), (4, 1), (5, 1)),
    ]
    for mode in ("paper", "safe"):
        new, swaps = balance_paths(p, mode=mode)
        assert swaps == 0 and [q.tolist() for q in new] == [q.tolist() for q in p]


def test_balance_paths_literal_mode_swaps_back_and_forth_until_the_bound():
    # the paper's words: agent 0 has the longer path (5 > 4 cells) and crosses agent 1's
    # goal (0, 1): swap; then agent 1 is longer (7 > 2) and crosses (0, 1): swap back
    p = [P((0, 0), (0, 1), (0, 2), (0, 3), (0, 4)), P((2, 2), (2, 1), (1, 1), (0, 1))]
    swapped = [
        [[0, 0], [0, 1]],
        [[2, 2], [2, 1], [1, 1], [0, 1], [0, 2], [0, 3], [0, 4]],
    ]
    odd, n_odd = balance_paths(p, mode="literal", max_swaps=3)
    even, n_even = balance_paths(p, mode="literal", max_swaps=4)
    assert (n_odd, n_even) == (3, 4)
    assert [q.tolist() for q in odd] == swapped
    assert [q.tolist() for q in even] == [q.tolist() for q in p]
    none, n_none = balance_paths(p, mode="literal", max_swaps=0)
    assert n_none == 0 and [q.tolist() for q in none] == [q.tolist() for q in p]


def test_balance_paths_start_rule_by_hand():
    # agent 0 passes the start (0, 1) of agent 1 with 3 moves left; agent 1 has 1 move:
    # under "safe" the one in front (agent 1) takes the longer remainder, agent 0 goes
    # on to (1, 1); "paper" has no start-cell rule (and no goal is crossed)
    p = [P((0, 0), (0, 1), (0, 2), (0, 3), (0, 4)), P((0, 1), (1, 1))]
    new, swaps = balance_paths(p, mode="safe")
    assert swaps == 1
    assert [q.tolist() for q in new] == [
        [[0, 0], [0, 1], [1, 1]],
        [[0, 1], [0, 2], [0, 3], [0, 4]],
    ]
    assert balance_paths(p, mode="paper")[1] == 0


@given(maps(), st.sampled_from(["paper", "safe"]))
def test_property_balance_paths(inst, mode):
    """On min-sum BFS assignments: every agent keeps its start, the goals are the same
    set, every path stays a shortest free walk (the exchanges keep min-sum paths
    shortest), and, unless the bound stopped it, no rule applies any more."""
    blocked, s, t = inst
    free = ~blocked
    perm, _, _ = bfs_assignment(free, s, t)
    paths = allocate_paths(s, t[perm], free)
    new, swaps = balance_paths(paths, mode=mode)
    assert 0 <= swaps <= 4 * len(s)
    assert [q[0].tolist() for q in new] == s.tolist()
    goals = np.array([q[-1] for q in new])
    assert sorted(goals.tolist()) == sorted(t.tolist())
    _check_shortest(new, s, goals, free)
    assert sum(map(len, new)) == sum(map(len, paths))
    if swaps == 4 * len(s):
        return
    goal_of = {tuple(q[-1].tolist()): m for m, q in enumerate(new)}
    start_of = {tuple(q[0].tolist()): m for m, q in enumerate(new)}
    for n, q in enumerate(new):
        for k in range(1, len(q) - 1):
            m = goal_of.get(tuple(q[k].tolist()))
            assert m is None or m == n or k <= len(new[m]) - 1
            o = start_of.get(tuple(q[k].tolist()))
            if mode == "safe" and o is not None and o != n:
                assert len(q) - 1 - k <= len(new[o]) - 1


@pytest.mark.parametrize(
    ("paths", "kwargs", "msg"),
    [
        (
            [P((0, 0), (0, 1))],
            {"mode": "strict"},
            "mode must be 'paper', 'safe' or 'literal', got 'strict'",
        ),
        ([P((0, 0), (0, 1))], {"max_swaps": -1}, "max_swaps must be an integer >= 0, got -1"),
        ([P((0, 0), (0, 1))], {"max_swaps": 2.5}, "max_swaps must be an integer >= 0, got 2.5"),
        (
            [P((0, 0), (0, 2))],
            {},
            r"paths\[0\] is not a walk of 4-neighbour moves: "
            r"\(0, 0\) to \(0, 2\) at index 0",
        ),
        ([P((0, 0), (0, 0))], {}, r"paths\[0\] is not a walk of 4-neighbour moves"),
        (
            [P((0, 0), (0, 1)), P((3, 3)), P((5, 5), (5, 6), (6, 7))],
            {},
            r"paths\[2\] is not a walk of 4-neighbour moves: \(5, 6\) to \(6, 7\) at index 1",
        ),
        ([[[0, 0], [0, 1]], [[1, 1], [3, 1]]], {}, r"paths\[1\] is not a walk"),
        (
            [P((0, 0), (0, 1)), np.zeros((0, 2), int)],
            {},
            r"paths\[1\] must be a non-empty \(N, 2\) array",
        ),
        (
            [P((0, 0), (0, 1)), P((1, 1), (0, 1))],
            {},
            r"paths\[0\] and paths\[1\] end on the same cell \(0, 1\)",
        ),
        (
            [P((2, 0), (1, 0)), P((0, 0), (0, 1)), P((0, 0), (1, 0))],
            {},
            r"paths\[1\] and paths\[2\] start on the same cell \(0, 0\)",
        ),
        (7, {}, "paths must be a list of \\(L, 2\\) arrays, got 7"),
    ],
)
def test_balance_paths_bad_input(paths, kwargs, msg):
    with pytest.raises(InvalidInputError, match=msg):
        balance_paths(paths, **kwargs)


# ------------------------------------------------- l1_path, bfs_path, allocate_paths
FREE = np.ones((3, 3), dtype=bool)
FREE[1, 1] = False


@pytest.mark.parametrize(
    ("call", "exc", "msg"),
    [
        (
            lambda: l1_path([0, 0, 0, 0], [1, 1]),
            InvalidInputError,
            r"a must be a cell \(row, col\) of two integers, got \[0, 0, 0, 0\]",
        ),
        (
            lambda: l1_path([0, 0, 0], [1, 1]),
            InvalidInputError,
            r"b must be a cell \(layer, row, col\) of three integers, got \[1, 1\]",
        ),
        (
            lambda: l1_path([0, 0], [0.5, 1]),
            InvalidInputError,
            r"b must be a cell \(row, col\) of two integers, got \[0.5, 1\]",
        ),
        (lambda: l1_path([0, 0], [True, False]), InvalidInputError, "b must be a cell"),
        (
            lambda: bfs_path(FREE, [1, 1], [0, 0]),
            InvalidFormationError,
            r"a \(1, 1\) is not a free cell",
        ),
        (
            lambda: bfs_path(FREE, [-1, 0], [0, 0]),
            InvalidFormationError,
            r"a \(-1, 0\) is off the 3x3 grid",
        ),
        (
            lambda: bfs_path(FREE, [0, 0], [5, 5]),
            InvalidFormationError,
            r"b \(5, 5\) is off the 3x3 grid",
        ),
        (
            lambda: bfs_path(np.ones(3), [0, 0], [0, 1]),
            InvalidObstaclesError,
            r"free must be a non-empty \(R, C\) matrix \(True = passable\), got shape \(3,\)",
        ),
        (
            lambda: bfs_path(np.full((2, 2), 0.5), [0, 0], [0, 1]),
            InvalidObstaclesError,
            r"free must be binary \(0/1\), got 0.5 at \(0, 0\)",
        ),
        (
            lambda: bfs_path(np.array([[1, 0, 1]]), [0, 0], [0, 2]),
            InfeasibleTransitionError,
            r"b \(0, 2\) cannot be reached from a \(0, 0\)",
        ),
        (
            lambda: allocate_paths([[0, 0]], [[1, 0], [2, 2]], FREE),
            InvalidFormationError,
            "targets has 2 agents, start has 1",
        ),
        (
            lambda: allocate_paths([[0, 0], [0, 1]], [[1, 0], [1, 1]], FREE),
            InvalidFormationError,
            r"targets\[1\] \(1, 1\) is not a free cell",
        ),
        (
            lambda: allocate_paths([[0, 0], [3, 0]], [[1, 0], [0, 1]], FREE),
            InvalidFormationError,
            r"start\[1\] \(3, 0\) is off the 3x3 grid",
        ),
        (
            lambda: allocate_paths([[0, 0]], [[0, 1]], FREE, spread=1),
            InvalidInputError,
            "spread must be True or False, got 1",
        ),
        (
            lambda: allocate_paths([[0.5, 0]], [[0, 1]]),
            InvalidInputError,
            "start cells must be integers",
        ),
    ],
)
def test_path_functions_bad_input(call, exc, msg):
    with pytest.raises(exc, match=msg):
        call()


def test_allocate_paths_bad_target_index():
    s, t = np.array([[0, 0], [2, 2]]), np.array([[0, 2], [2, 0]])
    perm, _, cache = bfs_assignment(FREE, s, t)
    assert cache.fields is not None
    with pytest.raises(InvalidInputError, match=r"target_index\[1\] must be in \[0, 2\)"):
        allocate_paths(s, t[perm], FREE, cache=cache, target_index=np.array([0, 2]))
    with pytest.raises(InvalidInputError, match=r"one integer per agent \(2\), got float64"):
        allocate_paths(s, t[perm], FREE, cache=cache, target_index=np.array([0.0, 1.0]))


def test_allocate_paths_follows_a_maze_far_longer_than_the_grid_is_wide():
    # a serpentine corridor: the BFS path (220 moves) is 11x the L1 distance and
    # longer than any box the first searches try
    from gridform.graph import bfs_distance_field

    free = np.zeros((21, 21), bool)
    free[::2, :] = True
    for r in range(1, 21, 2):
        free[r, 20 if (r // 2) % 2 == 0 else 0] = True
    (path,) = allocate_paths(np.array([[0, 0]]), np.array([[20, 0]]), free)
    assert len(path) - 1 == bfs_distance_field(free, (20, 0))[0, 0] == 220
    assert free[tuple(path.T)].all() and (np.abs(np.diff(path, axis=0)).sum(axis=1) == 1).all()


@given(st.integers(0, 2**32 - 1), st.sampled_from([2, 3]), st.integers(0, 6))
def test_box_distance_field_is_exact_on_every_shortest_path(seed, dims, margin):
    """Inside the box, the distance of every cell of a shortest path is the whole
    grid's; None exactly when the grid's distance exceeds the limit L1 + 2 margin."""
    from gridform.graph import bfs_distance_field, box_distance_field

    rng = np.random.default_rng(seed)
    shape = (5, 6, 7) if dims == 3 else (9, 11)
    free = rng.random(shape) >= 0.3
    cells = np.argwhere(free)
    a, b = (tuple(int(v) for v in cells[k]) for k in rng.choice(len(cells), 2))
    to_a, to_b = bfs_distance_field(free, a), bfs_distance_field(free, b)
    d = to_a[b]
    got = box_distance_field(free, a, b, margin)
    limit = sum(abs(x - y) for x, y in zip(a, b)) + 2 * margin
    assert (got is None) == (not d <= limit)
    if got is not None:
        field, origin = got
        on_path = np.argwhere(np.isfinite(to_a) & (to_a + to_b == d))
        local = on_path - np.asarray(origin)
        assert ((local >= 0) & (local < field.shape)).all()
        assert np.array_equal(field[tuple(local.T)], to_a[tuple(on_path.T)])
