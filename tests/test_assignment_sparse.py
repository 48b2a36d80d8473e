"""The sparse assignment path (:mod:`gridform._sparse_assignment`) against the dense one.

Differential tests: on random maps and instances the sparse path must give the
same bottleneck value and an assignment of the same objective value (sum, or sum
of cubes, over the pairs <= b) as the dense path, also when its first radius is
far too small (the certificate must then force more searches), with OR-Tools'
matching (the only backend: no fallback, so no plan depends on the installed
packages); its plans must pass the validator.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage
from scipy.optimize import linear_sum_assignment

import gridform._sparse_assignment as sa
import gridform.assignment as asg
import gridform.graph as graph
import gridform.searches as searches
from gridform.assignment import bfs_assignment
from gridform.graph import bfs_cost_matrix, check_components
from gridform.mapf import solve_unlabeled
from gridform.paths import allocate_paths
from gridform.validator import validate
from test_assignment import threshold_bottleneck


def random_instance(seed: int, n: int, holes: float, shape: tuple[int, ...]):
    """``n`` random starts and targets on the largest face-connected free component
    of a random grid of ``shape`` (2-D or 3-D) with a fraction ``holes`` blocked."""
    rng = np.random.default_rng(seed)
    blocked = rng.random(shape) < holes
    labels, _ = ndimage.label(~blocked)  # face connectivity, as the grid's moves
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    cells = np.argwhere(labels == int(np.argmax(sizes)))
    n = min(n, len(cells))
    s = cells[rng.choice(len(cells), n, replace=False)].astype(np.int64)
    t = cells[rng.choice(len(cells), n, replace=False)].astype(np.int64)
    return ~blocked, s, t


def _instance(seed: int, n: int, holes: float, side: int = 12):
    return random_instance(seed, n, holes, (side, side + 3))


def objective_value(cost: np.ndarray, perm: np.ndarray, objective: str) -> float:
    d = cost[np.arange(len(perm)), perm]
    return float((d**3).sum() if objective == "balanced" else d.sum())


def sparse_equals_dense(free, s, t, objective: str, windows: bool = True):
    """The sparse path (with window searches, or with none: both work caps 0)
    against the dense assignment: the same bottleneck, a perfect assignment within
    it, the same objective value. Returns the full BFS matrix, the assignment, its
    cost "matrix" and the field cache."""
    full = bfs_cost_matrix(free, s, t)
    labels = check_components(free, s, t)
    orig = sa.WINDOW_WORK, sa.WINDOW_WORK_FEW
    if not windows:  # the candidates grow where a certificate needs one
        sa.WINDOW_WORK = sa.WINDOW_WORK_FEW = 0.0
    try:
        perm, cost, cache = sa.sparse_bfs_assignment(
            free, s, t, labels, objective, None, True, None, lambda fn, jobs: [fn(j) for j in jobs]
        )
    finally:
        sa.WINDOW_WORK, sa.WINDOW_WORK_FEW = orig
    dense_perm, _, _ = bfs_assignment(free, s, t, objective=objective)
    b = threshold_bottleneck(full)
    assert cache.bottleneck == b
    assert sorted(perm.tolist()) == list(range(len(s)))
    assert full[np.arange(len(s)), perm].max() == b
    assert objective_value(full, perm, objective) == objective_value(full, dense_perm, objective)
    return full, perm, cost, cache


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 25),
    st.sampled_from([0.0, 0.2, 0.35]),
    st.sampled_from(["balanced", "bottleneck"]),
    st.booleans(),
)
def test_sparse_equals_dense(seed, n, holes, objective, tiny_radius):
    free, s, t = _instance(seed, n, holes)
    full, perm, cost, cache = sparse_equals_dense(free, s, t, objective, not tiny_radius)
    # the stored pairs are exact, the others at least limit + 1 (here: 0)
    r, c, d = cost.triples()
    assert np.array_equal(d, full[r, c])
    every = np.broadcast_arrays(np.arange(len(s))[:, None], np.arange(len(s))[None, :])
    got = cost[every[0], every[1]]
    assert (got <= full).all()
    # the min-sum bound is a lower bound of the true min-sum
    rr, cc = linear_sum_assignment(full)
    assert cache.minsum is None and cache.minsum_total <= full[rr, cc].sum()
    # paths read off the window fields are shortest
    targets = t[perm]
    paths = allocate_paths(s, targets, free, cache=cache, target_index=perm, spread=True)
    for k, p in enumerate(paths):
        assert len(p) - 1 == full[k, perm[k]]
        assert free[p[:, 0], p[:, 1]].all()
        assert (np.abs(np.diff(p, axis=0)).sum(axis=1) == 1).all()


def _blocks(seed: int, n: int, holes: float, layout: str, side: int = 12):
    """Two compact groups (the ``n`` cells nearest one cell, by BFS): ``clustered``
    around two random cells, ``far`` the second around the cell farthest from the first."""
    from scipy.sparse.csgraph import dijkstra

    free, s, t = _instance(seed, n, holes, side)
    if layout == "random":
        return free, s, t
    g = graph.free_graph(free)
    rng = np.random.default_rng(seed)
    a = int(g.node[tuple(s[0])])
    da = dijkstra(g.csr, unweighted=True, indices=a)
    reach = np.flatnonzero(np.isfinite(da))
    b = (
        int(np.argmax(np.where(np.isfinite(da), da, -1)))
        if layout == "far"
        else int(rng.choice(reach))
    )
    db = dijkstra(g.csr, unweighted=True, indices=b)
    m = len(s)
    return (
        free,
        g.cells[np.argsort(da, kind="stable")[:m]],
        g.cells[np.argsort(db, kind="stable")[:m]],
    )


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 30),
    st.sampled_from([0.0, 0.2, 0.35]),
    st.sampled_from(["random", "clustered", "far"]),
    st.sampled_from(["balanced", "bottleneck"]),
)
def test_without_windows_every_layout_equals_dense(seed, n, holes, layout, objective):
    """The path without window searches (the far-first upper start, the Hall tests on
    the graph, column generation priced both ways) against the dense assignment."""
    free, s, t = _blocks(seed, n, holes, layout)
    sparse_equals_dense(free, s, t, objective, windows=False)


def test_window_searches_keep_the_memory_limit():
    """Each window search checks its fields' memory against the limit in force
    before it runs: a limit below it raises, naming the searches."""
    from gridform.exceptions import ResourceLimitError
    from gridform.limits import memory_limit, window_fields_memory

    free, s, t = _blocks(4, 30, 0.1, "random")
    labels = check_components(free, s, t)
    need = window_fields_memory(free.shape, len(t), 1)  # the smallest search
    with memory_limit(need - 1):
        with pytest.raises(ResourceLimitError, match=f"the window searches of {len(t)} targets"):
            sa.sparse_bfs_assignment(
                free,
                s,
                t,
                labels,
                "balanced",
                None,
                True,
                None,
                lambda fn, jobs: [fn(j) for j in jobs],
            )
    with memory_limit(float("inf")):  # no limit: the same call plans
        perm, _, _ = sa.sparse_bfs_assignment(
            free, s, t, labels, "balanced", None, True, None, lambda fn, jobs: [fn(j) for j in jobs]
        )
    assert sorted(perm.tolist()) == list(range(len(t)))


def test_the_window_memory_counts_every_axis_in_3d():
    """In 3-D a target's window is a cube: the estimate holds the fields searched,
    and a limit between the square's and the cube's estimate refuses the search."""
    from gridform.exceptions import ResourceLimitError
    from gridform.limits import memory_limit, window_fields_memory

    free = np.ones((12, 12, 12), dtype=bool)
    t = np.argwhere(free)[::97][:8]
    search = sa.SparseSearch(free, t)
    r = 3
    need = window_fields_memory(free.shape, len(t), r)
    assert need == 2 * len(t) * (2 * r + 1) ** 3
    square = 2 * len(t) * (2 * r + 1) ** 2  # what counting two axes gave
    with memory_limit((square + need) // 2):
        with pytest.raises(ResourceLimitError, match="the window searches"):
            search.search(r, lambda fn, jobs: [fn(j) for j in jobs])
    search.search(r, lambda fn, jobs: [fn(j) for j in jobs])
    assert search.fields is not None and 2 * search.fields.data.nbytes <= need


def test_windows_beyond_the_work_cap_only_while_the_pairs_are_few(monkeypatch):
    """Above WINDOW_WORK the windows are still searched, up to WINDOW_WORK_FEW cells,
    when few pairs lie within the radius (spread agents), not for compact groups."""
    rng = np.random.default_rng(5)
    cells = np.argwhere(np.ones((200, 200), bool))
    spread = cells[rng.choice(len(cells), 400, replace=False)]
    block = cells[(cells[:, 0] < 20) & (cells[:, 1] < 20)]  # 400 cells, all near
    work = 400 * (2 * 6.0 + 1) ** 2  # 67,600 cells at reach 6
    monkeypatch.setattr(sa, "WINDOW_WORK", work - 1)
    monkeypatch.setattr(sa, "WINDOW_PAIRS", 2_000)
    monkeypatch.setattr(sa, "WINDOW_WORK_FEW", work)
    assert sa._box_pairs(spread, spread[::-1], 6.0) <= 2_000 < sa._box_pairs(block, block, 6.0)
    assert sa._use_windows(spread, spread[::-1], 6.0, 2)
    assert not sa._use_windows(block, block, 6.0, 2)
    monkeypatch.setattr(sa, "WINDOW_WORK_FEW", work - 1)  # beyond both caps: no windows
    assert not sa._use_windows(spread, spread[::-1], 6.0, 2)
    monkeypatch.setattr(sa, "WINDOW_WORK", work)  # within the first cap: always
    assert sa._use_windows(block, block, 6.0, 2)


@given(st.integers(1, 7), st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.3, 0.6]))
def test_sparse_bottleneck_equals_dense(n, seed, holes):
    rng = np.random.default_rng(seed)
    cost = rng.integers(0, 12, size=(n, n)).astype(float)
    cost[rng.random((n, n)) < holes] = np.inf
    r, c = np.nonzero(np.isfinite(cost))
    got = sa.sparse_bottleneck(r, c, cost[r, c], n)
    want = threshold_bottleneck(cost)
    assert (got is None) == (not np.isfinite(want))
    if got is not None:
        assert got == want
        assert sa.sparse_bottleneck(r, c, cost[r, c], n, lower=want - 1) == want


@pytest.mark.parametrize("objective", ["balanced", "bottleneck"])
def test_within_bottleneck(objective):
    rng = np.random.default_rng(3)
    n = 30
    cost = rng.integers(0, 9, size=(n, n))
    b = threshold_bottleneck(cost.astype(float))
    r, c = np.nonzero(cost < 99)
    perm = sa.sparse_within(r, c, cost[r, c], n, b, objective)
    w = cost.astype(float) ** (3 if objective == "balanced" else 1)
    w[cost > b] = np.inf
    rr, cc = linear_sum_assignment(np.where(np.isfinite(w), w, 1e12))
    assert cost[np.arange(n), perm].max() <= b
    assert w[np.arange(n), perm].sum() == w[rr, cc].sum()


def test_solve_on_the_sparse_path_validates(monkeypatch):
    monkeypatch.setattr(asg, "SPARSE_ABOVE", 5)
    free, s, t = _instance(11, 40, 0.25, side=20)
    for following in (True, False):
        plan = solve_unlabeled(s, t, ~free, following=following)
        assert plan.status == "done"
        assert validate(plan) == []
        assert plan.metrics.makespan >= plan.metrics.lb_makespan
    # the sparse path's lower bound is the true bottleneck
    full = bfs_cost_matrix(free, s, t)
    assert plan.metrics.lb_makespan == threshold_bottleneck(full)


def test_window_fields_read_outside_is_unreached():
    free = np.ones((6, 6), dtype=bool)
    g = graph.free_graph(free)
    f = sa.search_windows(free, np.array([[0, 0], [5, 5]]), 2, g.cells)
    assert f.data.shape == (2, 5, 5) and f.dtype == np.uint8
    assert f[0, g.node[2, 0]].item() == 2
    assert f[0, g.node[5, 5]].item() == f.unreached
    assert f[1, g.node[4, 4]].item() == 2


@given(st.integers(0, 2**32 - 1), st.sampled_from([0.2, 0.4, 0.6]))
def test_free_labels_equal_ndimage_label(seed, holes):
    from scipy import ndimage

    free = np.random.default_rng(seed).random((9, 11)) > holes
    want, _ = ndimage.label(free)
    assert np.array_equal(graph.free_labels(free), want)


def test_minsum_bound():
    rng = np.random.default_rng(5)
    n, far = 25, 6
    full = rng.integers(0, 12, size=(n, n))
    r, c = np.nonzero(full < far)
    perm = sa.sparse_minsum_bound(r, c, full[r, c], n, far)
    lower = np.minimum(full, far).astype(float)
    rr, cc = linear_sum_assignment(lower)
    assert sorted(perm.tolist()) == list(range(n))
    assert lower[np.arange(n), perm].sum() == lower[rr, cc].sum()
    tr, tc = linear_sum_assignment(full.astype(float))
    assert lower[rr, cc].sum() <= full[tr, tc].sum()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_capped_replan_is_the_same_assignment_or_beyond_cap(seed, monkeypatch):
    monkeypatch.setattr(asg, "SPARSE_ABOVE", 5)
    free, s, t = _instance(seed, 40, 0.25, side=20)
    rng = np.random.default_rng(seed)
    labels = graph.free_labels(free)
    home = np.argwhere(labels == labels[t[0, 0], t[0, 1]])  # the component of the targets
    s2 = rng.permutation(home)[: len(s)]  # the starts of a re-plan
    # two caches primed by the same first plan
    caches = [bfs_assignment(free, s, t, objective="balanced")[2] for _ in range(2)]
    perm, cost, _ = bfs_assignment(
        free, s2, t, objective="balanced", reuse=caches[0], lower_bounds=False
    )
    b = max(cost[np.arange(len(s2)), perm])
    for cap in (b, b + 2):
        capped, *_ = bfs_assignment(
            free, s2, t, objective="balanced", reuse=caches[1], lower_bounds=False, cap=cap
        )
        assert np.array_equal(capped, perm)
    with pytest.raises(searches.BeyondCap, match="no assignment within cap"):
        bfs_assignment(free, s2, t, objective="balanced", reuse=caches[1], cap=b - 1)


@pytest.mark.parametrize("layout", ["random", "clustered", "far"])
def test_a_replan_beyond_window_pairs_is_certified(layout, monkeypatch):
    """A re-plan whose kept fields would give more than ``WINDOW_PAIRS`` pairs takes the
    path without windows: the same bottleneck and objective value as the dense path,
    and ``BeyondCap`` below the bottleneck."""
    monkeypatch.setattr(asg, "SPARSE_ABOVE", 5)
    free, s, t = _blocks(3, 30, 0.2, layout, side=16)
    cache = bfs_assignment(free, s, t, objective="balanced")[2]
    from scipy.sparse.csgraph import dijkstra

    g = graph.free_graph(free)
    d = dijkstra(g.csr, unweighted=True, indices=int(g.node[tuple(s[len(s) // 2])]))
    s2 = g.cells[np.argsort(d, kind="stable")[: len(t)]]  # a block around another cell
    full = bfs_cost_matrix(free, s2, t)
    dense, _, _ = bfs_assignment(free, s2, t, objective="balanced")
    b = threshold_bottleneck(full)
    monkeypatch.setattr(sa, "WINDOW_PAIRS", 0.0)
    monkeypatch.setattr(sa, "WINDOW_WORK", 0.0)
    for cap in (None, b):
        perm, _, got = bfs_assignment(
            free, s2, t, objective="balanced", reuse=cache, lower_bounds=False, cap=cap
        )
        assert got.bottleneck == b and full[np.arange(len(t)), perm].max() == b
        assert objective_value(full, perm, "balanced") == objective_value(full, dense, "balanced")
    with pytest.raises(searches.BeyondCap, match="no assignment within cap"):
        bfs_assignment(free, s2, t, objective="balanced", reuse=cache, cap=b - 1)
