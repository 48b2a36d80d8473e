"""The visit-count bound with packed blocks under the rule (gridform.optimal.bounds.holds)."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gridform.graph import free_graph
from gridform.optimal import solve_exact
from gridform.optimal.bounds import _search, holds, visit_bound, visit_bounds
from gridform.optimal.network import cell_distances
from test_optimal_routed import _blocks


def test_holds_of_a_packed_corner_by_hand():
    """A 2x2 block in the corner of a free 3x3 grid to the opposite 2x2 block.

    (0, 0) is two cells from the nearest cell that is no start, (2, 2) two from the
    nearest that is no target; the cells that are both (1, 1) keep 1, as do the
    others (one step from a free cell).
    """
    g = free_graph(np.ones((3, 3), bool))
    s = g.node[[0, 0, 1, 1], [0, 1, 0, 1]]
    t = g.node[[1, 1, 2, 2], [1, 2, 1, 2]]
    h = holds(g, s, t).reshape(3, 3)
    assert h.tolist() == [[2, 1, 1], [1, 1, 1], [1, 1, 2]]


def _plain_and_packed(free, s, t):
    g = free_graph(free)
    sn, tn = g.node[s[:, 0], s[:, 1]], g.node[t[:, 0], t[:, 1]]
    span = cell_distances(g, sn) + cell_distances(g, tn)
    plain = _search(g, sn, tn, span, False, 1, None)
    return plain, _search(g, sn, tn, span, False, 1, None, holds(g, sn, tn))


def test_packed_blocks_raise_the_rule_bound_to_the_optimum():
    """Blocks of 12 agents on a free 7x7 grid: the plain count gives 9, the packed
    one 11, the optimum (SAT, proven)."""
    s, t, blocked = _blocks(np.random.default_rng(0), 7, 7, 12, 0.0)
    free = ~blocked
    assert _plain_and_packed(free, s, t) == (9, 11)
    assert visit_bound(free, s, t, following=False) == 11
    exact = solve_exact(free, s, t, following=False, lower=1, sum_of_costs_solver=None)
    assert exact.optimal and exact.makespan == 11


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(2, 10), density=st.sampled_from([0.0, 0.15]))
def test_the_rule_bound_never_exceeds_the_optimum_on_blocks(seed, n, density):
    """Packed blocks are where the holds matter: the bound stays below the SAT optimum,
    and never below the plain count."""
    s, t, blocked = _blocks(np.random.default_rng(seed), 6, 7, n, density)
    if len(s) < n or len(t) < n:
        return
    free = ~blocked
    plain, packed = _plain_and_packed(free, s, t)
    assert packed >= plain
    exact = solve_exact(free, s, t, following=False, lower=1, sum_of_costs_solver=None)
    assert exact.optimal and packed <= exact.makespan
    # following has no such delay: its bound is the plain count of following
    assert visit_bounds(free, s, t)[0] <= solve_exact(free, s, t, following=True, lower=1).makespan


class _ExpiresAfter:
    """A deadline that passes at its ``n``-th look (deterministic, unlike the clock)."""

    def __init__(self, n: int) -> None:
        self.looks, self.n = 0, n

    def expired(self) -> bool:
        self.looks += 1
        return self.looks > self.n


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), looks=st.integers(0, 6), gallop=st.booleans())
def test_a_passed_deadline_leaves_a_true_bound(seed, looks, gallop):
    """Stopped at any look, the searches return a bound between ``lower`` and the one
    they reach with time left: every makespan below it was refuted (so it stays below
    the SAT optimum)."""
    s, t, blocked = _blocks(np.random.default_rng(seed), 6, 7, 6, 0.15)
    if len(s) < 6 or len(t) < 6:
        return
    free = ~blocked
    upper = None if gallop else 40
    full = visit_bounds(free, s, t, lower=1, upper=upper)
    cut = visit_bounds(free, s, t, lower=1, upper=upper, deadline=_ExpiresAfter(looks))
    assert all(1 <= c <= f for c, f in zip(cut, full)) and cut[0] <= cut[1]
    exact = solve_exact(free, s, t, following=False, lower=1, sum_of_costs_solver=None)
    assert cut[1] <= exact.makespan


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(2, 12),
    density=st.sampled_from([0.0, 0.15]),
    extra=st.integers(0, 6),
    rule=st.booleans(),
)
def test_the_value_alone_is_the_value_of_the_flow_on_the_edges(seed, n, density, extra, rule):
    """The value of a makespan test (OR-Tools) is the value of scipy's Dinic, whose
    flow the routes are read from, at every makespan from the span up."""
    from gridform.optimal.bounds import static_flow

    s, t, blocked = _blocks(np.random.default_rng(seed), 6, 7, n, density)
    if len(s) < n or len(t) < n:
        return
    g = free_graph(~blocked)
    sn, tn = g.node[s[:, 0], s[:, 1]], g.node[t[:, 0], t[:, 1]]
    span = cell_distances(g, sn) + cell_distances(g, tn)
    hold = holds(g, sn, tn) if rule else None
    T = int(span[np.isfinite(span)].max(initial=0)) // 2 + extra
    value, none = static_flow(g, sn, tn, span, T, not rule, edges=False, hold=hold)
    dinic, edge = static_flow(g, sn, tn, span, T, not rule, edges=True, hold=hold)
    assert none is None and edge is not None and value == dinic
