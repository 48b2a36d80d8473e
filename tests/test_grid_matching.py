"""The graph-based certified assignments (:mod:`gridform._grid_matching`, issue 26).

Differential tests against the dense assignment on small random instances of every
start/goal layout (uniform cells, compact blocks, blocks far apart), and the
certificates recomputed independently: the bottleneck by a dense threshold scan
with scipy's assignment, the optimality of the assignment within the bottleneck by
LP duality on the full BFS cost matrix (the dual prices are feasible for every
pair ``<= b`` and their sum equals the assignment's weight).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import dijkstra

import gridform._grid_matching as gm
import gridform._sparse_assignment as sa
from gridform.assignment import constrained_assignment
from gridform.graph import bfs_cost_matrix, free_graph
from gridform.mapf import solve_unlabeled
from gridform.validator import validate
from test_assignment import threshold_bottleneck

LAYOUTS = ("random", "clustered", "far")


def _largest_free(rng: np.random.Generator, shape: tuple[int, ...], holes: float) -> np.ndarray:
    """The largest component of a random grid with a share ``holes`` of blocked cells."""
    from scipy import ndimage

    labels, _ = ndimage.label(rng.random(shape) >= holes)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(np.argmax(sizes))


def _instance(seed: int, n: int, holes: float, layout: str, side: int = 11):
    """Starts and goals on the largest component of a random map, in ``layout``."""
    rng = np.random.default_rng(seed)
    free = _largest_free(rng, (side, side + 2), holes)
    g = free_graph(free)
    n = min(n, len(g.cells))
    if layout == "random":
        s = g.cells[rng.choice(len(g.cells), n, replace=False)]
        t = g.cells[rng.choice(len(g.cells), n, replace=False)]
        return free, s, t
    a = int(rng.integers(len(g.cells)))
    da = dijkstra(g.csr, unweighted=True, indices=a)
    b = int(np.argmax(da)) if layout == "far" else int(rng.integers(len(g.cells)))
    db = dijkstra(g.csr, unweighted=True, indices=b)
    s = g.cells[np.argsort(da, kind="stable")[:n]]
    t = g.cells[np.argsort(db, kind="stable")[:n]]
    return free, s, t


def _nodes(free, s, t):
    g = free_graph(free)
    return g, g.node[tuple(s.T)], g.node[tuple(t.T)]


def _empty() -> gm.Pairs:
    z = np.zeros(0, dtype=np.int64)
    return gm.Pairs(z, z, z)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 30),
    st.sampled_from([0.0, 0.2, 0.35]),
    st.sampled_from(LAYOUTS),
    st.sampled_from(["bottleneck", "balanced"]),
)
def test_certified_assignment_equals_dense(seed, n, holes, layout, objective):
    free, s, t = _instance(seed, n, holes, layout)
    n = len(s)
    full = bfs_cost_matrix(free, s, t)
    g, sn, tn = _nodes(free, s, t)
    b, match, pairs = gm.certified_bottleneck(g, sn, tn, _empty(), 0)
    want = threshold_bottleneck(full)
    assert b == want
    # the matching is perfect within b, every stored pair exact
    assert sorted(match.tolist()) == list(range(n))
    assert full[np.arange(n), match].max() <= b
    assert np.array_equal(pairs.dist, full[pairs.rows, pairs.cols])
    seeded = pairs.plus(np.arange(n), match, full[np.arange(n), match].astype(np.int64))
    perm, grown, _ = gm.certified_within(g, sn, tn, seeded, b, objective)
    dense = constrained_assignment(full, objective=objective)
    power = 3 if objective == "balanced" else 1
    got = full[np.arange(n), perm]
    assert sorted(perm.tolist()) == list(range(n)) and got.max() <= b
    assert (got**power).sum() == (full[np.arange(n), dense] ** power).sum()
    # the certificate, recomputed on the full matrix: dual prices feasible for every
    # pair <= b, equal in sum to the weight of the assignment (LP duality)
    w = gm.assignment_weights(grown.dist, n, objective, b)
    u, v = gm.dual_prices(grown, w, perm)
    rows, cols = np.nonzero(full <= b)
    full_w = gm.assignment_weights(full[rows, cols].astype(np.int64), n, objective, b)
    assert (u[rows] + v[cols] <= full_w).all()
    mine = gm.assignment_weights(got.astype(np.int64), n, objective, b).sum()
    assert int(u.sum() + v.sum()) == int(mine)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 25), st.sampled_from(LAYOUTS))
def test_a_lower_start_or_a_complete_radius_gives_the_same_bottleneck(seed, n, layout):
    free, s, t = _instance(seed, n, 0.2, layout)
    full = bfs_cost_matrix(free, s, t)
    g, sn, tn = _nodes(free, s, t)
    want = threshold_bottleneck(full)
    # every pair within radius 3 given as complete: thresholds up to 3 need no search
    r, c = np.nonzero(full <= 3)
    known = gm.Pairs(r, c, full[r, c].astype(np.int64))
    for pairs, complete in ((_empty(), -1), (known, 3)):
        for lower in (0, int(want)):
            b, _, _ = gm.certified_bottleneck(g, sn, tn, pairs, lower, complete=complete)
            assert b == want


def test_a_cap_below_the_bottleneck_is_proven():
    free, s, t = _instance(4, 20, 0.2, "far")
    full = bfs_cost_matrix(free, s, t)
    g, sn, tn = _nodes(free, s, t)
    want = int(threshold_bottleneck(full))
    b, match, _ = gm.certified_bottleneck(g, sn, tn, _empty(), 0, cap=want - 1)
    assert b > want - 1 and len(match) == 0
    b, match, _ = gm.certified_bottleneck(g, sn, tn, _empty(), 0, cap=want)
    assert b == want and len(match) == len(s)


def _random_grid(seed: int, dims: int, holes: float, n: int):
    """``n`` starts and goals on a random 2-D or 3-D grid's largest component (an
    open box when ``holes`` is 0)."""
    rng = np.random.default_rng(seed)
    free = _largest_free(rng, (7, 8, 9) if dims == 3 else (11, 13), holes)
    g = free_graph(free)
    n = min(n, len(g.cells))
    s = g.cells[rng.choice(len(g.cells), n, replace=False)]
    t = g.cells[rng.choice(len(g.cells), n, replace=False)]
    return free, s, t, rng


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([2, 3]), st.sampled_from([0.0, 0.25]))
def test_price_pairs_finds_every_violation_at_its_distance(seed, dims, holes):
    free, s, t, rng = _random_grid(seed, dims, holes, 12)
    full = bfs_cost_matrix(free, s, t).astype(np.int64)
    g, sn, tn = _nodes(free, s, t)
    u = rng.integers(0, 8, len(s))  # few values: many equal prices
    v = rng.integers(0, 8, len(t))
    b = int(full.max())
    found = gm.price_pairs(g, sn, tn, u, v, lambda d: d, b)
    # every violated target has pairs, each exact and violated, the first at the
    # least distance at which one is violated, no pair twice
    assert np.array_equal(found.dist, full[found.rows, found.cols])
    assert (found.dist < u[found.rows] + v[found.cols]).all()
    assert len(set(zip(found.rows.tolist(), found.cols.tolist()))) == len(found.rows)
    for j in range(len(t)):
        bad = np.flatnonzero(full[:, j] < u + v[j])
        hit = np.flatnonzero(found.cols == j)
        assert (len(bad) > 0) == (len(hit) > 0)
        if len(hit):
            assert found.dist[hit].min() == full[bad, j].min()


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.sampled_from([2, 3]),
    st.sampled_from([0.0, 0.25]),
    st.sampled_from([np.inf, 3.0]),
)
def test_nearest_sources_against_the_full_bfs(seed, dims, holes, limit):
    """The k-d tree of open boxes and the Dijkstra of other grids: each asked node's
    distance to its nearest source (inf beyond the limit), and a source at it."""
    free, s, t, _ = _random_grid(seed, dims, holes, 10)
    full = bfs_cost_matrix(free, s, t)  # full[i, j]: source i to node j
    g, sn, tn = _nodes(free, s, t)
    dist, which = gm.nearest_sources(g, sn, limit=limit, at=tn)
    want = full.min(axis=0)
    want[want > limit] = np.inf
    assert np.array_equal(dist, want)
    hit = np.isfinite(want)
    assert ((which >= 0) == hit).all()
    assert np.array_equal(full[which[hit], np.flatnonzero(hit)], want[hit])


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("windows", [True, False])
def test_solve_on_both_sparse_paths_validates(layout, windows, monkeypatch):
    import gridform.assignment as asg

    monkeypatch.setattr(asg, "SPARSE_ABOVE", 5)
    if not windows:  # the candidates grow from the nearest pairs only
        monkeypatch.setattr(sa, "WINDOW_WORK", 0.0)
        monkeypatch.setattr(sa, "WINDOW_WORK_FEW", 0.0)
    free, s, t = _instance(7, 40, 0.2, layout, side=16)
    full = bfs_cost_matrix(free, s, t)
    # the pipeline's bound is the bottleneck (auto's may be raised by its exact model)
    plan = solve_unlabeled(s, t, ~free, following=True, method="pipeline")
    assert plan.metrics.lb_makespan == threshold_bottleneck(full)
    assert validate(plan) == []
    plan = solve_unlabeled(s, t, ~free, following=True)
    assert plan.status == "done"
    assert validate(plan) == []
    assert plan.metrics.lb_makespan >= threshold_bottleneck(full)
    rr, cc = linear_sum_assignment(full)
    assert plan.metrics.lb_sum_of_costs <= full[rr, cc].sum()
    assert plan.metrics.makespan >= plan.metrics.lb_makespan


def test_weights_drop_the_tie_term_only_where_ortools_would_overflow():
    """OR-Tools refuses a weight past ORTOOLS_WEIGHT_LIMIT / n^2 (measured); the
    weights keep the tie term (fewest agents that move) below it and drop it above,
    where the objective alone is solvable and the same optimum of the objective."""
    from ortools.graph.python import linear_sum_assignment as ort

    def solves(w: np.ndarray, n: int) -> bool:
        solver = ort.SimpleLinearSumAssignment()
        r = np.arange(n)
        solver.add_arcs_with_cost(r, r, w)
        solver.add_arcs_with_cost(r, (r + 1) % n, np.ones(n, dtype=np.int64))
        return solver.solve() == solver.OPTIMAL

    n = 100_000
    for b, tie in ((14, True), (15, False)):
        d = np.full(n, b, dtype=np.int64)
        w = gm.assignment_weights(d, n, "balanced", b)
        assert (w[0] > b**3) == tie
        assert solves(w, n)
        if not tie:  # what the tie term would have given: refused
            assert not solves(d**3 * (n + 1) + 1, n)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 30), st.sampled_from(LAYOUTS))
def test_the_far_first_upper_start_is_a_perfect_matching_of_exact_pairs(seed, n, layout):
    free, s, t = _instance(seed, n, 0.2, layout)
    n = len(s)
    full = bfs_cost_matrix(free, s, t)
    g, sn, tn = _nodes(free, s, t)
    start = gm.far_first_matching(g, sn, tn)
    assert np.array_equal(start.rows, np.arange(n))
    assert sorted(start.cols.tolist()) == list(range(n))
    assert np.array_equal(start.dist, full[start.rows, start.cols])
    want = threshold_bottleneck(full)
    upper = int(start.dist.max())
    assert upper >= want
    # bisected from it: the same bottleneck as the dense scan
    b, match, _ = gm.certified_bottleneck(g, sn, tn, start, 0, upper=upper)
    assert b == want and full[np.arange(n), match].max() <= b


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 30), st.sampled_from(LAYOUTS))
def test_the_layered_search_reaches_every_target_within_the_threshold(seed, n, layout):
    """The alternating search on the graph, recomputed on the full matrix: the targets
    it reaches are within ``th`` of the agents it reaches, each by an exact pair (all
    of them when it reaches no unmatched target); the flipped paths keep a matching
    within ``th``, larger by one at least when an unmatched target is reached, else
    the agents reached are a Hall set."""
    free, s, t = _instance(seed, n, 0.2, layout)
    n = len(s)
    full = bfs_cost_matrix(free, s, t)
    g, sn, tn = _nodes(free, s, t)
    th = max(0, int(threshold_bottleneck(full)) - int(seed % 3))
    rng = np.random.default_rng(seed)
    r, c = np.nonzero(full <= th)
    keep = rng.random(len(r)) < 0.3  # a partial matching of some of the pairs
    match = gm.max_matching(gm.Pairs(r[keep], c[keep], full[r[keep], c[keep]].astype(int)), n)
    found, via, agents = gm._layers(g, sn, tn, match, th)
    assert np.array_equal(found.dist, full[found.rows, found.cols]) and (found.dist <= th).all()
    assert np.array_equal(found.rows, via[found.cols])
    near = (full[agents] <= th).any(axis=0)
    assert not ((via >= 0) & ~near).any()
    taken = np.zeros(n, dtype=bool)
    taken[match[match >= 0]] = True
    grown = gm._augment(via, match)
    ok = grown >= 0
    assert len(set(grown[ok].tolist())) == ok.sum() and (full[ok, grown[ok]] <= th).all()
    if ((via >= 0) & ~taken).any():
        assert ok.sum() > (match >= 0).sum()
    elif (match < 0).any():  # a Hall set on the full matrix
        assert np.array_equal(near, via >= 0) and near.sum() < agents.sum()
        assert th < threshold_bottleneck(full)


@settings(max_examples=80, deadline=None)
@given(
    n=st.integers(1, 12),
    density=st.floats(0.05, 0.9),
    seed=st.integers(0, 2**31 - 1),
)
def test_a_matching_grown_from_a_start_is_maximum(n, density, seed):
    """``max_matching(p, n, start)`` is a matching of the pairs of the same size as
    scipy's maximum bipartite matching, whatever matching it starts from (one of
    pairs not all in ``p`` included)."""
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import maximum_bipartite_matching

    rng = np.random.default_rng(seed)
    adj = rng.random((n, n)) < density
    r, c = np.nonzero(adj)
    p = gm.Pairs(r.astype(np.int64), c.astype(np.int64), np.ones(len(r), dtype=np.int64))
    best = int((maximum_bipartite_matching(csr_array(adj.astype(np.int8))) >= 0).sum())
    other = rng.random((n, n)) < density  # a start on other pairs, some not in p
    r2, c2 = (a.astype(np.int64) for a in np.nonzero(other))
    start = gm.max_matching(gm.Pairs(r2, c2, np.ones(len(r2), dtype=np.int64)), n)
    for begin in (None, start, gm.max_matching(p, n)):
        got = gm.max_matching(p, n, begin)
        rows = np.flatnonzero(got >= 0)
        assert adj[rows, got[rows]].all()  # pairs of p only
        assert len(set(got[rows].tolist())) == len(rows)  # each target once
        assert len(rows) == best
