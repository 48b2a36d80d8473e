"""The large-N path in 3-D (issue 25): sparse assignment, transfer layers, auto's budget.

Small instances are forced through the paths that large ones take (``SPARSE_ABOVE``,
``AUTO_STATIC_ARCS`` lowered) and compared with the dense path: the same bottleneck
value and the same objective value over the pairs <= b (the dense path's optimum),
paths that are shortest, plans that pass the validator.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

import gridform._sparse_assignment as sa
import gridform.assignment as asg
import gridform.optimal.methods as methods
import gridform.transition as tr
from gridform import plan_transition
from gridform.graph import bfs_cost_matrix, check_components, free_graph, l1_cost_matrix
from gridform.paths import allocate_paths, l1_path, transfer_fractions
from gridform.validator import validate
from test_assignment import threshold_bottleneck
from test_assignment_sparse import objective_value, random_instance, sparse_equals_dense


def _instance(seed: int, n: int, holes: float, shape=(4, 5, 6)):
    return random_instance(seed, n, holes, shape)


@settings(max_examples=30, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 20),
    st.sampled_from([0.0, 0.2, 0.35]),
    st.sampled_from(["balanced", "bottleneck"]),
    st.booleans(),
)
def test_sparse_equals_dense_in_3d(seed, n, holes, objective, tiny_radius):
    free, s, t = _instance(seed, n, holes)
    full, perm, cost, cache = sparse_equals_dense(free, s, t, objective, not tiny_radius)
    r, c, d = cost.triples()
    assert np.array_equal(d, full[r, c])
    rr, cc = linear_sum_assignment(full)
    assert cache.minsum_total <= full[rr, cc].sum()
    # the paths read off the 3-D window fields are shortest walks on free cells
    paths = allocate_paths(s, t[perm], free, cache=cache, target_index=perm, spread=True)
    for k, p in enumerate(paths):
        assert len(p) - 1 == full[k, perm[k]]
        assert free[tuple(p.T)].all()
        assert (np.abs(np.diff(p, axis=0)).sum(axis=1) == 1).all()


def test_window_fields_in_3d_are_the_bfs_distances():
    free, _, t = _instance(5, 6, 0.25, shape=(5, 6, 7))
    g = free_graph(free)
    f = sa.search_windows(free, t, 3, g.cells, tile=2)
    assert f.data.shape[1:] == (5, 6, 7)
    every = bfs_cost_matrix(free, g.cells, t)  # (cells, targets)
    got = f[np.arange(len(t))[:, None], np.arange(len(g.cells))[None, :]].astype(float)
    want = np.where(every.T <= 3, every.T, f.unreached)
    assert np.array_equal(got, want)


def test_path_fields_are_skipped_when_too_big(monkeypatch):
    free, s, t = _instance(2, 8, 0.1)
    bfs = sa.SparseSearch(free, t)
    monkeypatch.setattr(sa, "FIELDS_3D_BYTES", 10)
    monkeypatch.setattr(sa, "WINDOW_WORK", 0.0)  # no window search of all pairs first
    monkeypatch.setattr(sa, "WINDOW_WORK_FEW", 0.0)
    assert sa.path_fields(bfs, 4.0, lambda fn, jobs: [fn(j) for j in jobs]) is None
    labels = check_components(free, s, t)
    perm, _, cache = sa.sparse_bfs_assignment(
        free, s, t, labels, "balanced", None, True, None, lambda fn, jobs: [fn(j) for j in jobs]
    )
    assert cache.fields is None and cache.searches is None
    # without fields, path allocation searches per agent: still shortest paths
    full = bfs_cost_matrix(free, s, t)
    paths = allocate_paths(s, t[perm], free, cache=cache, target_index=perm)
    assert [len(p) - 1 for p in paths] == full[np.arange(len(s)), perm].tolist()


@pytest.mark.parametrize("objective", ["balanced", "bottleneck"])
def test_open_3d_grid_assigns_on_pairs_as_the_dense_path(objective, monkeypatch):
    rng = np.random.default_rng(7)
    shape = (5, 6, 6)
    cells = np.argwhere(np.ones(shape, bool))
    s = cells[rng.choice(len(cells), 30, replace=False)]
    t = cells[rng.choice(len(cells), 30, replace=False)]
    opts = tr._Settings("safe", "auto", False, True, objective, 3, 1, False)
    perm, _, cache = tr._open_pairs(s, t, opts, True, None)
    full = l1_cost_matrix(s, t)
    dense = asg.constrained_assignment(full, objective=objective)
    assert cache.bottleneck == threshold_bottleneck(full) == full[np.arange(30), perm].max()
    assert objective_value(full, perm, objective) == objective_value(full, dense, objective)
    assert cache.fields is None  # the paths are L1 paths
    # the pipeline takes this path above SPARSE_ABOVE agents: a valid plan, the bound
    monkeypatch.setattr(tr, "SPARSE_ABOVE", 10)
    monkeypatch.setattr(asg, "SPARSE_ABOVE", 10)
    plan = plan_transition(s, t, shape=shape, objective=objective, method="pipeline")
    assert plan.done and validate(plan) == []
    assert plan.metrics.lb_makespan == threshold_bottleneck(full)


def test_voxels_3d_plan_on_the_sparse_path_validates(monkeypatch):
    monkeypatch.setattr(tr, "SPARSE_ABOVE", 10)
    monkeypatch.setattr(asg, "SPARSE_ABOVE", 10)
    free, s, t = _instance(3, 25, 0.15, shape=(5, 6, 6))
    for following in (False, True):
        plan = plan_transition(
            s, t, ~free, shape=free.shape, following=following, method="pipeline"
        )
        assert plan.done and validate(plan) == []
        assert plan.metrics.lb_makespan == threshold_bottleneck(bfs_cost_matrix(free, s, t))


def test_transfer_layers_keep_l1_paths_shortest():
    rng = np.random.default_rng(1)
    cells = np.argwhere(np.ones((6, 5, 5), bool))
    s = cells[rng.choice(len(cells), 40, replace=False)]
    t = cells[rng.choice(len(cells), 40, replace=False)]
    paths = allocate_paths(s, t)
    f = transfer_fractions(len(s))
    for k, p in enumerate(paths):
        assert len(p) - 1 == np.abs(s[k] - t[k]).sum()
        assert (np.abs(np.diff(p, axis=0)).sum(axis=1) == 1).all()
        via = s[k, 0] + int(round(f[k] * (t[k, 0] - s[k, 0])))
        moved = np.flatnonzero((np.abs(np.diff(p[:, 1:], axis=0)).sum(axis=1)) > 0)
        if len(moved):  # every horizontal move is made on the transfer layer
            assert (p[moved, 0] == via).all()
    assert np.array_equal(paths[0], l1_path(s[0], t[0]))  # agent 0: layers first
    # 2-D: rows, then columns, as before
    s2, t2 = np.array([[0, 0], [3, 1]]), np.array([[2, 2], [0, 0]])
    assert [p.tolist() for p in allocate_paths(s2, t2)] == [
        l1_path(a, b).tolist() for a, b in zip(s2, t2)
    ]


def test_auto_without_static_flows_keeps_the_pipeline_bound(monkeypatch):
    shape = (6, 6, 6)
    cells = np.argwhere(np.ones(shape, bool))
    s, t = cells[:40], cells[-40:]
    pipe = plan_transition(s, t, shape=shape, method="pipeline")
    assert pipe.metrics.makespan > pipe.metrics.lb_makespan  # auto has work to do

    def refuse(*args, **kwargs):
        raise AssertionError("auto ran a static flow beyond AUTO_STATIC_ARCS")

    monkeypatch.setattr(methods, "AUTO_STATIC_ARCS", 10)
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS", 10)
    monkeypatch.setattr(methods, "AUTO_FLOW_ARCS_PER_AGENT", 1)
    monkeypatch.setattr(methods, "visit_bounds", refuse)
    monkeypatch.setattr(methods, "routed_plan", refuse)
    for following in (False, True):
        base = plan_transition(s, t, shape=shape, method="pipeline", following=following)
        plan = plan_transition(s, t, shape=shape, method="auto", following=following)
        assert plan.done and validate(plan) == []
        assert plan.metrics.method == "auto"
        assert plan.metrics.makespan <= base.metrics.makespan
        assert plan.metrics.lb_makespan >= base.metrics.lb_makespan
        assert plan.metrics.lb_makespan <= plan.metrics.makespan
