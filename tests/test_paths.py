"""Path allocation: the traffic-spreading tie-break (``spread=True``)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from gridform.assignment import FieldCache, bfs_assignment, bfs_cost_matrix
from gridform.exceptions import InfeasibleTransitionError
from gridform.paths import allocate_paths
from gridform.solve import solve_unlabeled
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
    cache = FieldCache()
    perm, _ = bfs_assignment(free, s, t, cache=cache)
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
    safe = solve_unlabeled(blocked, s, t)
    assert safe.metrics.makespan == solve_unlabeled(blocked, s, t, spread=True).metrics.makespan
    paper = solve_unlabeled(blocked, s, t, policy="paper")
    fixed = solve_unlabeled(blocked, s, t, policy="paper", spread=False)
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
