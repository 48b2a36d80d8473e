"""Distances and target assignment (Section III-A of the paper).

Pipeline position: *assignment* → paths → balancing → scheduling.

* :func:`l1_cost_matrix` — eq. (1), ``d(a, t) = |i-k| + |j-l|``, for an open grid.
* :func:`grid_graph`, :func:`bfs_distance_field`, :func:`bfs_cost_matrix` — shortest
  feasible path lengths on the 4-connected graph of free cells, computed with
  :func:`scipy.sparse.csgraph.shortest_path` (unweighted, i.e. BFS) from the target
  cells in chunks, so memory stays ``O(chunk * R * C)``.
* :func:`assign_targets` — Kuhn–Munkres (:func:`scipy.optimize.linear_sum_assignment`)
  minimising the total distance; a target that no agent can reach raises
  :class:`~gridform.exceptions.InfeasibleTransitionError` naming the cell.
* :func:`bottleneck_assignment` — the min–max assignment value, the makespan lower
  bound, by binary search over the distinct costs with
  :func:`scipy.sparse.csgraph.maximum_bipartite_matching`.

Unreachable pairs have cost ``inf`` in every cost matrix.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import maximum_bipartite_matching, shortest_path

from ._typing import BoolGrid, Cells
from .exceptions import InfeasibleTransitionError

__all__ = [
    "assign_targets",
    "bfs_cost_matrix",
    "bfs_distance_field",
    "bottleneck_assignment",
    "grid_graph",
    "l1_cost_matrix",
]

#: neighbour offsets in the fixed order used everywhere: up, down, left, right
NEIGHBOURS = np.array([(-1, 0), (1, 0), (0, -1), (0, 1)], dtype=np.int64)


def l1_cost_matrix(start: Cells, target: Cells) -> NDArray[np.float64]:
    """L1 distances ``C[n, m] = d(start[n], target[m])`` (eq. 1).

    Examples
    --------
    >>> l1_cost_matrix(np.array([[0, 0], [1, 1]]), np.array([[0, 2], [2, 0]])).tolist()
    [[2.0, 2.0], [2.0, 2.0]]
    """
    s = np.asarray(start, dtype=np.int64)
    t = np.asarray(target, dtype=np.int64)
    return np.abs(s[:, None, :] - t[None, :, :]).sum(axis=2).astype(np.float64)


def grid_graph(free: BoolGrid) -> sparse.csr_matrix:
    """The 4-connected graph of the free cells, as a CSR adjacency over flat indices.

    Node ``r * C + c`` is cell ``(r, c)``; blocked cells are isolated nodes.

    Examples
    --------
    >>> g = grid_graph(np.array([[True, True], [False, True]]))
    >>> g.nnz  # edges (0,0)-(0,1) and (0,1)-(1,1), both directions
    4
    """
    free = np.asarray(free, dtype=bool)
    rows, cols = free.shape
    idx = np.arange(rows * cols).reshape(rows, cols)
    right = free[:, :-1] & free[:, 1:]
    down = free[:-1, :] & free[1:, :]
    a = np.concatenate([idx[:, :-1][right], idx[:-1, :][down]])
    b = np.concatenate([idx[:, 1:][right], idx[1:, :][down]])
    data = np.ones(2 * len(a), dtype=np.int8)
    n = rows * cols
    return sparse.csr_matrix((data, (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(n, n))


def bfs_distance_field(
    free: BoolGrid, source: Any, graph: sparse.csr_matrix | None = None
) -> NDArray[np.float64]:
    """BFS distance from ``source`` to every cell (``inf`` where unreachable or blocked).

    Examples
    --------
    >>> free = np.array([[True, True, True], [True, False, True]])
    >>> bfs_distance_field(free, (1, 0)).tolist()
    [[1.0, 2.0, 3.0], [0.0, inf, 4.0]]
    """
    free = np.asarray(free, dtype=bool)
    g = grid_graph(free) if graph is None else graph
    r, c = int(source[0]), int(source[1])
    d = shortest_path(g, method="D", unweighted=True, indices=r * free.shape[1] + c)
    d = np.asarray(d, dtype=np.float64).reshape(free.shape)
    d[~free] = np.inf
    return d


def _fields_chunks(free: BoolGrid, sources: Cells, graph: sparse.csr_matrix, chunk: int) -> Any:
    cols = free.shape[1]
    flat = sources[:, 0] * cols + sources[:, 1]
    for lo in range(0, len(flat), chunk):
        d = shortest_path(graph, method="D", unweighted=True, indices=flat[lo : lo + chunk])
        yield lo, np.atleast_2d(d)


def bfs_cost_matrix(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    graph: sparse.csr_matrix | None = None,
    chunk: int = 64,
) -> NDArray[np.float64]:
    """Shortest feasible path lengths ``C[n, m]`` from ``start[n]`` to ``target[m]``.

    Examples
    --------
    >>> free = np.ones((3, 3), dtype=bool); free[1, 1] = False
    >>> bfs_cost_matrix(free, np.array([[0, 1]]), np.array([[2, 1], [0, 2]])).tolist()
    [[4.0, 1.0]]
    """
    free = np.asarray(free, dtype=bool)
    s = np.asarray(start, dtype=np.int64)
    t = np.asarray(target, dtype=np.int64)
    g = grid_graph(free) if graph is None else graph
    sflat = s[:, 0] * free.shape[1] + s[:, 1]
    out = np.empty((len(s), len(t)), dtype=np.float64)
    for lo, d in _fields_chunks(free, t, g, chunk):
        out[:, lo : lo + d.shape[0]] = d[:, sflat].T
    return out


def assign_targets(cost: NDArray[np.float64], target: Cells | None = None) -> NDArray[np.int64]:
    """Kuhn–Munkres min-sum assignment: ``perm[n]`` is the target index of agent ``n``.

    Parameters
    ----------
    cost : (N, N) array
        Distances, ``inf`` for unreachable pairs.
    target : (N, 2) array, optional
        Target cells, used to name a cell in the error message.

    Raises
    ------
    InfeasibleTransitionError
        No assignment of finite cost exists (some target cannot be reached).

    Examples
    --------
    >>> assign_targets(np.array([[1.0, 5.0], [2.0, 1.0]])).tolist()
    [0, 1]
    """
    cost = np.asarray(cost, dtype=np.float64)
    n = cost.shape[0]
    finite = np.isfinite(cost)

    def _name(m: int) -> str:
        if target is None:
            return f"target {m}"
        return f"target cell ({int(target[m][0])}, {int(target[m][1])})"

    dead = np.flatnonzero(~finite.any(axis=0))
    if len(dead):
        raise InfeasibleTransitionError(f"{_name(int(dead[0]))} cannot be reached by any agent")
    big = (np.nanmax(np.where(finite, cost, 0.0)) + 1.0) * (n + 1)
    rows, cols = linear_sum_assignment(np.where(finite, cost, big))
    perm = np.empty(n, dtype=np.int64)
    perm[rows] = cols
    bad = ~finite[np.arange(n), perm]
    if bad.any():
        m = int(perm[np.flatnonzero(bad)[0]])
        raise InfeasibleTransitionError(
            f"{_name(m)} cannot be matched: too few agents can reach the targets around it"
        )
    return perm


def bottleneck_assignment(cost: NDArray[np.float64]) -> float:
    """The bottleneck value ``min over assignments of max cost`` (a makespan lower bound).

    Examples
    --------
    >>> bottleneck_assignment(np.array([[1.0, 5.0], [2.0, 9.0]]))
    5.0
    """
    cost = np.asarray(cost, dtype=np.float64)
    n = cost.shape[0]
    values = np.unique(cost[np.isfinite(cost)])
    lo, hi = 0, len(values) - 1
    if hi < 0:
        raise InfeasibleTransitionError("no target can be reached by any agent")

    def perfect(th: float) -> bool:
        m = sparse.csr_matrix(cost <= th)
        match = maximum_bipartite_matching(m, perm_type="column")
        return bool((match >= 0).sum() == n)

    if not perfect(values[hi]):
        raise InfeasibleTransitionError("the targets cannot all be matched to agents")
    while lo < hi:
        mid = (lo + hi) // 2
        if perfect(values[mid]):
            hi = mid
        else:
            lo = mid + 1
    return float(values[lo])
