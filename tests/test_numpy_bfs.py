"""The numpy BFS and components (gridform._numpy_bfs) against scipy's csgraph."""

from __future__ import annotations

from unittest import mock

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components, dijkstra

import gridform.assignment as asg
import gridform.graph as graph
import gridform.searches as searches
from gridform._numpy_bfs import component_labels, level_fields
from gridform.graph import free_graph


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.1, 0.3, 0.5]), st.sampled_from([2, 5, np.inf]))
def test_level_fields_equal_dijkstra(seed, holes, limit):
    rng = np.random.default_rng(seed)
    free = rng.random((int(rng.integers(1, 12)), int(rng.integers(1, 12)))) > holes
    if not free.any():
        free[0, 0] = True
    g = free_graph(free)
    src = rng.integers(0, len(g.cells), size=int(rng.integers(1, 6)))
    want = np.atleast_2d(dijkstra(g.csr, unweighted=True, indices=src, limit=float(limit)))
    got = level_fields(g.nbr, src, limit, np.uint16).astype(np.float64)
    got[got == 65535] = np.inf
    assert np.array_equal(got, want)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.2, 0.4, 0.6]))
def test_component_labels_partition_like_csgraph(seed, holes):
    free = np.random.default_rng(seed).random((13, 9)) > holes
    if not free.any():
        return
    g = free_graph(free)
    root = component_labels(g.nbr)
    _, comp = connected_components(g.csr, directed=False)
    # the same partition, each part named by its smallest node
    for part in np.unique(comp):
        members = np.flatnonzero(comp == part)
        assert (root[members] == members.min()).all()


def test_a_maze_component_needs_many_hooks():
    # a serpentine corridor: one component whose cells are far apart in node order
    free = np.zeros((9, 9), dtype=bool)
    free[::2, :] = True
    free[1::4, -1] = True
    free[3::4, 0] = True
    root = component_labels(free_graph(free).nbr)
    assert (root == 0).all()


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["sum", "balanced"]))
def test_bfs_assignment_and_labels_the_same_with_either_search(seed, objective):
    rng = np.random.default_rng(seed)
    free = rng.random((10, 12)) > 0.25
    cells = rng.permutation(np.argwhere(free))
    n = min(8, len(cells) // 2)
    start, target = cells[:n], cells[n : 2 * n]
    out = []
    for work in (graph.NUMPY_SEARCH_WORK, 0):  # numpy, then csgraph, for both
        with (
            mock.patch.object(graph, "NUMPY_SEARCH_WORK", work),
            mock.patch.object(searches, "NUMPY_SEARCH_WORK", work),
        ):
            try:
                labels = graph.free_labels(free)
                perm, cost, _ = asg.bfs_assignment(free, start, target, objective=objective)
                out.append((labels, perm, np.asarray(cost)))
            except asg.InfeasibleTransitionError as err:
                out.append((str(err),))
    assert len(out[0]) == len(out[1])
    for a, b in zip(out[0], out[1]):
        assert np.array_equal(a, b)


def test_the_search_is_chosen_by_the_instance_alone():
    """numpy or csgraph by the size of the instance, never by what the process
    imported or searched before (the csgraph module is imported by now)."""
    import sys

    assert "scipy.sparse.csgraph" in sys.modules
    free = np.ones((6, 6), dtype=bool)
    s, t = np.array([[0, 0], [5, 5]]), np.array([[5, 0], [0, 5]])
    assert searches.TargetSearches(free, s, t).numpy_bfs  # 2 targets x 36 cells: numpy
    big = np.ones((100, 100), dtype=bool)
    with mock.patch.object(searches, "NUMPY_SEARCH_WORK", 2 * 10_000 - 1):
        assert not searches.TargetSearches(big, s, t).numpy_bfs
    with mock.patch.object(searches, "NUMPY_SEARCH_WORK", 2 * 10_000):
        assert searches.TargetSearches(big, s, t).numpy_bfs
