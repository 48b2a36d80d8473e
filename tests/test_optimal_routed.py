"""The routed max flow (gridform.optimal.routed): valid plans, exact trees, auto's use."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gridform import named_formation, plan_transition
from gridform.exceptions import InfeasibleTransitionError
from gridform.graph import free_graph
from gridform.optimal import methods, solve_exact
from gridform.optimal.bounds import visit_bounds
from gridform.optimal.flow import arc_flows
from gridform.optimal.network import cell_distances
from gridform.optimal.routed import _network, _Trees, _trees, route_mask, routed_plan
from gridform.validator import validate, validate_trajectory


def _blocks(rng, R, C, n, density):
    """A block of ``n`` cells near the top-left moved to one near the bottom-right
    (BFS order, the queues the trees are made for), with random obstacles."""
    from scipy import ndimage

    from gridform.graph import bfs_distance_field

    blocked = rng.random((R, C)) < density
    blocked[:2, :2] = blocked[-2:, -2:] = False
    labels, _ = ndimage.label(~blocked)
    blocked |= labels != labels[0, 0]
    free = ~blocked

    def block(centre):
        d = bfs_distance_field(free, centre)
        cells = np.argwhere(np.isfinite(d))
        order = np.lexsort((cells[:, 1], cells[:, 0], d[cells[:, 0], cells[:, 1]]))
        return cells[order[:n]].astype(np.int64)

    return block((0, 0)), block((R - 1, C - 1)), blocked


def _valid(traj, s, t, blocked, following):
    return validate_trajectory(traj, shape=blocked.shape, obstacles=blocked, start=s, target=t,
                               following=following)  # fmt: skip


def _lower(free, s, t, following):
    return visit_bounds(free, s, t, rule=not following)[-1]


def test_a_corridor_queue_by_hand():
    """Three agents packed at the left of a 1x8 corridor go to the right end.

    With following they move as a train: 5 steps (the bound). Under the rule each
    waits for the cell ahead to be free a step: the optimum is 7; the phased
    network's plans wait for their colour, so the routed plan is at least that.
    Both ends are queues (a start tree and a target tree of three cells each).
    """
    free = np.ones((1, 8), bool)
    s = np.array([[0, 0], [0, 1], [0, 2]])
    t = np.array([[0, 5], [0, 6], [0, 7]])
    g = free_graph(free)
    sn, tn = g.node[s[:, 0], s[:, 1]], g.node[t[:, 0], t[:, 1]]
    trees = _trees(g, route_mask(g, sn, tn, 5, following=True), sn, tn)
    assert trees.start.sum() == 3 and trees.target.sum() == 3
    fol = routed_plan(free, s, t, following=True, lower=5, upper=20)
    assert fol.makespan == 5 and _valid(fol.trajectory, s, t, ~free, True) == []
    rule = routed_plan(free, s, t, following=False, lower=_lower(free, s, t, False), upper=20)
    assert rule.makespan >= 7 and _valid(rule.trajectory, s, t, ~free, False) == []
    exact = solve_exact(free, s, t, following=False, lower=1, sum_of_costs_solver=None)
    assert exact.makespan == 7


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(2, 12),
    following=st.booleans(),
    density=st.sampled_from([0.0, 0.1, 0.2]),
)
def test_routed_plans_are_valid_and_never_below_the_optimum(seed, n, following, density):
    rng = np.random.default_rng(seed)
    s, t, blocked = _blocks(rng, 8, 9, n, density)
    if len(s) < n or len(t) < n or {tuple(c) for c in s} & {tuple(c) for c in t}:
        return
    free = ~blocked
    lb = _lower(free, s, t, following)
    res = routed_plan(free, s, t, following=following, lower=lb, upper=lb + 40)
    if res.trajectory is None:
        return  # the routes alone hold no plan below upper: allowed, never wrong
    assert _valid(res.trajectory, s, t, blocked, following) == []
    assert len(res.trajectory) - 1 == res.makespan
    exact = solve_exact(free, s, t, following=following, lower=lb, sum_of_costs_solver=None)
    assert res.makespan >= exact.makespan


def _no_trees(V):
    none = np.zeros(V, bool)
    return _Trees(np.full(V, -1, np.int64), np.full(V, -1, np.int64), none, none)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(2, 14),
    following=st.booleans(),
    extra=st.integers(0, 6),
)
def test_trees_are_exact_replacements_of_their_cells(seed, n, following, extra):
    """The network with the trees as queues has a plan exactly when the one with all
    their cells has (same routes, same makespan)."""
    rng = np.random.default_rng(seed)
    s, t, blocked = _blocks(rng, 7, 9, n, 0.1)
    if len(s) < n or len(t) < n or {tuple(c) for c in s} & {tuple(c) for c in t}:
        return
    free = ~blocked
    g = free_graph(free)
    sn, tn = g.node[s[:, 0], s[:, 1]], g.node[t[:, 0], t[:, 1]]
    lb = _lower(free, s, t, following)
    routes = route_mask(g, sn, tn, lb, following=following)
    assert routes is not None
    trees = _trees(g, routes, sn, tn)
    dist = (cell_distances(g, sn), cell_distances(g, tn))
    T = lb + extra
    with_trees = _network(free, g, dist, sn, tn, T, routes, trees, not following)
    plain = _network(free, g, dist, sn, tn, T, routes, _no_trees(len(g.cells)), not following)
    assert (arc_flows(with_trees) is None) == (arc_flows(plain) is None)
    assert with_trees.n_arcs <= plain.n_arcs


def test_trees_are_found_in_packed_blocks():
    """Blocks moved across a free grid: most starts and targets are in trees."""
    s, t, blocked = _blocks(np.random.default_rng(1), 14, 14, 16, 0.0)
    free = ~blocked
    g = free_graph(free)
    sn, tn = g.node[s[:, 0], s[:, 1]], g.node[t[:, 0], t[:, 1]]
    routes = route_mask(g, sn, tn, _lower(free, s, t, True), following=True)
    trees = _trees(g, routes, sn, tn)
    assert trees.start[sn].sum() >= 8 and trees.target[tn].sum() >= 8
    assert not (trees.start & trees.target).any()


def test_route_mask_refuses_a_refuted_makespan():
    g = free_graph(np.ones((1, 3), bool))
    assert route_mask(g, np.array([0]), np.array([2]), 1, following=True) is None


def test_the_arc_budget_is_kept():
    s, t, blocked = _blocks(np.random.default_rng(2), 12, 12, 20, 0.1)
    free = ~blocked
    lb = _lower(free, s, t, False)
    full = routed_plan(free, s, t, following=False, lower=lb, upper=lb + 60)
    assert full.n_arcs > 0
    small = routed_plan(free, s, t, following=False, lower=lb, upper=lb + 60,
                        max_arcs=full.n_arcs // 3)  # fmt: skip
    assert small.n_arcs <= full.n_arcs // 3 and len(small.tried) < len(full.tried)


@pytest.mark.parametrize("following", [False, True])
def test_the_screen_stops_before_the_routes_only_far_over_the_budget(monkeypatch, following):
    """The bound's OR-Tools flow screens the routed flow: its network far over the
    budget returns no plan without solving the routes (route_mask is never called);
    within the factor the search is the one without a screen."""
    import gridform.optimal.routed as routed_mod
    from gridform.optimal.bounds import visit_bounds as bounds_of

    s, t, blocked = _blocks(np.random.default_rng(3), 12, 12, 20, 0.1)
    free = ~blocked
    flows: dict = {}
    lb = bounds_of(free, s, t, rule=not following, flows=flows)[-1]
    screen = flows[(lb, following)] > 0
    plain = routed_plan(free, s, t, following=following, lower=lb, upper=lb + 60)
    assert plain.n_arcs > 0
    # a budget the screen's network exceeds more than SCREEN_FACTOR times
    g = free_graph(free)
    sn, tn = g.node[s[:, 0], s[:, 1]], g.node[t[:, 0], t[:, 1]]
    dist = (routed_mod.cell_distances(g, sn), routed_mod.cell_distances(g, tn))
    trial = routed_mod._network(free, g, dist, sn, tn, lb, screen,
                                routed_mod._trees(g, screen, sn, tn), not following)  # fmt: skip
    tight = trial.n_arcs // (routed_mod.SCREEN_FACTOR + 1)
    loose = plain.n_arcs * 10
    same = routed_plan(free, s, t, following=following, lower=lb, upper=lb + 60,
                       max_arcs=loose, screen=screen)  # fmt: skip
    assert same.tried == routed_plan(free, s, t, following=following, lower=lb, upper=lb + 60,
                                     max_arcs=loose).tried  # fmt: skip

    def never(*args, **kwargs):
        raise AssertionError("the routes were solved")

    monkeypatch.setattr(routed_mod, "route_mask", never)
    stopped = routed_plan(free, s, t, following=following, lower=lb, upper=lb + 60,
                          max_arcs=tight, screen=screen)  # fmt: skip
    assert stopped.trajectory is None and stopped.tried == () and stopped.n_arcs == 0


@pytest.mark.parametrize("following", [False, True])
def test_auto_uses_the_routed_flow_on_big_networks(monkeypatch, following):
    """With AUTO_FLOW_ARCS below the network's size (and no windowed repair, which
    comes first under following=True), auto takes the routed flow: valid, never
    worse than the pipeline, the same plan twice."""
    s, t, blocked = _blocks(np.random.default_rng(3), 16, 16, 40, 0.1)
    try:
        pipe = plan_transition(s, t, blocked, following=following, method="pipeline")
    except InfeasibleTransitionError:  # pragma: no cover - the draw is fixed
        pytest.fail("the fixed instance must be solvable")
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS", 100)
    monkeypatch.setattr(methods, "AUTO_WINDOW_ARCS", 0)
    calls = []
    real = methods._routed
    monkeypatch.setattr(methods, "_routed", lambda *a: calls.append(a) or real(*a))
    one = plan_transition(s, t, blocked, following=following)
    two = plan_transition(s, t, blocked, following=following)
    assert calls, "the routed flow was not tried"
    assert validate(one) == [] and one.metrics.makespan <= pipe.metrics.makespan
    assert one.metrics.makespan < pipe.metrics.makespan  # this instance gains
    assert np.array_equal(one.trajectory, two.trajectory)


@pytest.mark.parametrize("seed", [0, 5])
def test_auto_tries_the_routed_flow_when_no_exact_search_fits_above_the_bound(monkeypatch, seed):
    """The paper's rule, the full network at the bound within the flow cap (so the
    first routed step is skipped) but the phased flow's shortest plan above the
    makespans the cap admits and no SAT model small enough: auto still tries the
    routed flow from the proven bound (den312d, a 64-agent block: 212 -> 132 steps,
    bound 130), rather than keeping the pipeline's plan."""
    s, t, blocked = _blocks(np.random.default_rng(seed), 16, 16, 40, 0.1)
    pipe = plan_transition(s, t, blocked, following=False, method="pipeline")
    free = ~blocked
    lb = visit_bounds(free, pipe.start, pipe.target, lower=pipe.metrics.lb_makespan,
                      upper=pipe.metrics.makespan, rule=True)[-1]  # fmt: skip
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS", methods.estimate_arcs(free, s, t, lb))
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS_PER_AGENT", 0)
    monkeypatch.setattr(methods, "AUTO_MAX_ARCS", 10)  # no SAT model fits
    calls = []
    real = methods._routed
    monkeypatch.setattr(methods, "_routed", lambda *a: calls.append(a[2]) or real(*a))
    one = plan_transition(s, t, blocked, following=False)
    assert calls == [one.metrics.lb_makespan] and one.metrics.lb_makespan >= lb
    assert validate(one) == [] and one.metrics.makespan < pipe.metrics.makespan
    assert np.array_equal(one.trajectory, plan_transition(s, t, blocked).trajectory)


def test_auto_flow_cap_grows_with_the_agents(monkeypatch):
    """auto decides with the full max flow up to AUTO_FLOW_ARCS arcs, or
    AUTO_FLOW_ARCS_PER_AGENT per agent when that is more: with both caps too small
    for any network the pipeline's plan stays; with a per-agent cap that admits it,
    auto reaches the optimum (column -> line, N = 8: 7 steps, optimum 4)."""
    start, target = named_formation("column", 8), named_formation("line", 8)
    plan = plan_transition(start, target, following=True, method="pipeline")
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS", 10)  # too small for any network
    monkeypatch.setattr(methods, "AUTO_ROUTED_ARCS", 10)
    monkeypatch.setattr(methods, "AUTO_ROUTED_ARCS_PER_STEP", 0)
    monkeypatch.setattr(methods, "AUTO_WINDOW_ARCS", 10)
    monkeypatch.setattr(methods, "AUTO_MAX_ARCS", 10)
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS_PER_AGENT", 0)
    stuck = methods.apply_method(plan, method="auto", time_limit=None)
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS_PER_AGENT", 10**6)  # 8 agents: 8e6 arcs
    freed = methods.apply_method(plan, method="auto", time_limit=None)
    assert validate(freed) == [] and validate(stuck) == []
    free = np.ones(plan.shape, dtype=bool)
    exact = solve_exact(free, start, target, following=True, lower=1)
    assert stuck.metrics.makespan == plan.metrics.makespan > exact.makespan
    assert freed.metrics.makespan == exact.makespan


def test_auto_routed_budget_grows_with_the_plan(monkeypatch):
    """auto's routed flows may spend AUTO_ROUTED_ARCS arcs, or AUTO_ROUTED_ARCS_PER_STEP
    per agent-step of the plan when that is more: with every other search capped
    away, the per-step budget alone lets the routed flow shorten the plan."""
    start, target = named_formation("column", 8), named_formation("line", 8)
    plan = plan_transition(start, target, following=True, method="pipeline")
    for name in ("AUTO_FLOW_ARCS", "AUTO_ROUTED_ARCS", "AUTO_WINDOW_ARCS", "AUTO_MAX_ARCS"):
        monkeypatch.setattr(methods, name, 10)
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS_PER_AGENT", 0)
    monkeypatch.setattr(methods, "AUTO_ROUTED_ARCS_PER_STEP", 0)
    stuck = methods.apply_method(plan, method="auto", time_limit=None)
    monkeypatch.setattr(methods, "AUTO_ROUTED_ARCS_PER_STEP", 10**4)  # 44 agent-steps
    routed = methods.apply_method(plan, method="auto", time_limit=None)
    assert validate(routed) == [] and validate(stuck) == []
    assert stuck.metrics.makespan == plan.metrics.makespan > routed.metrics.makespan


def test_auto_out_of_time_after_the_bounds_keeps_the_plan(monkeypatch):
    """When the time limit passes during the visit-count bounds, auto starts no
    solver: the pipeline's plan comes back, valid, with a bound that is still true
    (column -> line, N = 8: 7 steps, optimum 4)."""
    start, target = named_formation("column", 8), named_formation("line", 8)
    plan = plan_transition(start, target, following=True, method="pipeline")
    monkeypatch.setattr(methods, "solve_exact", lambda *a, **k: pytest.fail("a solver ran"))
    monkeypatch.setattr(methods, "routed_plan", lambda *a, **k: pytest.fail("a solver ran"))
    out = methods.apply_method(plan, method="auto", time_limit=1e-9)
    assert validate(out) == [] and np.array_equal(out.trajectory, plan.trajectory)
    assert out.metrics.lb_makespan <= 4 and out.metrics.method == "auto"
