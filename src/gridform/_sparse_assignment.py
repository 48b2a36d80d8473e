"""Sparse certified assignment on BFS distances: memory ``O(N k)``, not ``O(N^2)``.

The large-``N`` path of :func:`gridform.assignment.bfs_assignment` for the
``bottleneck`` and ``balanced`` objectives (design and certificate in
``docs/architecture.md``, "Distances and assignment on large maps"). The kernels
work on *pairs* — ``(agent, target, cost)`` triples in a CSR matrix, rows = agents
— instead of ``N x N`` matrices:

* :func:`sparse_bottleneck` — the threshold algorithm with augmenting paths of
  :func:`gridform.assignment.bottleneck_assignment`, on the pairs;
* :func:`sparse_within` — the least total (or least sum of cubes) assignment
  among the pairs of cost <= b, then the fewest agents that move, by OR-Tools'
  sparse assignment (OR-Tools is a core dependency; no dense fallback);
* :class:`WindowFields` — each target's BFS field kept on the square window of
  side ``2 L + 1`` around it (``L`` the radius searched), in the smallest unsigned
  integer type; the searches run per *tile* of targets on the free cells of the
  tile's window grown by ``L`` (every path of length <= ``L`` from a target in
  the tile stays in it), so one search costs the window, not the whole map;
* :class:`SparseCosts` — the cost "matrix" that :func:`bfs_assignment` returns on
  this path: exact distances of the pairs searched, a lower bound for the others.

This module is private: :mod:`gridform.assignment` is its public face.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._grid_matching import (
    Pairs,
    assignment_weights,
    certified_bottleneck,
    certified_within,
    far_first_matching,
    max_matching,
    min_weight_matching,
    nearest_sources,
)
from ._typing import BoolGrid, Cells
from .exceptions import InfeasibleTransitionError
from .graph import free_graph
from .limits import (
    check_expired,
    check_memory,
    deadline_now,
    transition_memory,
    window_fields_memory,
)
from .searches import BeyondCap, FieldCache

__all__ = [
    "FIELDS_3D_BYTES",
    "OPEN_NEAREST",
    "SparseCosts",
    "SparseSearch",
    "WindowFields",
    "fields_searched",
    "flip_path",
    "nearest_l1_pairs",
    "pairs_within",
    "path_fields",
    "search_windows",
    "sparse_bfs_assignment",
    "sparse_bottleneck",
    "sparse_minsum_bound",
    "sparse_within",
]


def _ranges(starts: NDArray[np.int64], lengths: NDArray[np.int64]) -> NDArray[np.int64]:
    """``concatenate([arange(a, a + k) for a, k in zip(starts, lengths)])``, vectorised."""
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    shift = np.repeat(starts - np.cumsum(lengths) + lengths, lengths)
    return shift + np.arange(total, dtype=np.int64)


def _row_sorted(
    rows: NDArray[np.int64], cols: NDArray[np.int64], cost: NDArray[Any], n: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[Any]]:
    """CSR arrays ``(indptr, cols, cost)`` with each row's pairs by increasing cost."""
    key = rows.astype(np.int64) * (int(cost.max(initial=0)) + 1) + cost.astype(np.int64)
    order = np.argsort(key, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return indptr, cols[order].astype(np.int64), cost[order]


def sparse_bottleneck(
    rows: NDArray[np.int64],
    cols: NDArray[np.int64],
    cost: NDArray[Any],
    n: int,
    *,
    lower: float | None = None,
) -> float | None:
    """The bottleneck value of the ``n x n`` assignment restricted to the given pairs.

    The threshold algorithm of :func:`gridform.assignment.bottleneck_assignment`:
    start at the largest row or column minimum (or ``lower``), match the rows one
    by one along augmenting paths in the graph of pairs ``<= threshold`` (a BFS
    over the frontier, vectorised over the frontier's pairs), and when a row has
    none, raise the threshold to the cheapest pair leaving what the search
    reached. Returns None when the pairs hold no perfect matching.

    Examples
    --------
    >>> r, c = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])
    >>> sparse_bottleneck(r, c, np.array([1.0, 5.0, 2.0, 9.0]), 2)
    5.0
    >>> sparse_bottleneck(np.array([0, 1]), np.array([0, 0]), np.array([1.0, 1.0]), 2) is None
    True
    """
    if n == 0:
        return 0.0 if lower is None else float(lower)
    deg = np.bincount(rows, minlength=n)
    if (deg == 0).any() or (np.bincount(cols, minlength=n) == 0).any():
        return None
    indptr, col, val = _row_sorted(rows, cols, cost, n)
    colmin = np.full(n, np.inf)
    np.minimum.at(colmin, col, val.astype(np.float64))
    th = max(float(val[indptr[:-1]].max()), float(colmin.max()))
    if lower is not None:
        th = max(th, float(lower))
    row_of = np.repeat(np.arange(n, dtype=np.int64), deg)
    cnt = np.bincount(row_of[val <= th], minlength=n)
    col_of_row = np.full(n, -1, dtype=np.int64)
    row_of_col = np.full(n, -1, dtype=np.int64)
    deadline = deadline_now()
    for r in range(n):
        a = int(indptr[r])
        cand = col[a : a + int(cnt[r])]
        direct = cand[row_of_col[cand] < 0]
        if len(direct):  # a free target within the threshold: no search needed
            col_of_row[r], row_of_col[direct[0]] = direct[0], r
            continue
        check_expired(deadline, what="the bottleneck assignment")  # between two searches
        while True:
            reached = _sparse_augment(indptr, col, cnt, col_of_row, row_of_col, r)
            if reached is None:
                break
            rr, seen = reached
            idx = _ranges(indptr[rr], deg[rr])
            leave = (val[idx] > th) & ~seen[col[idx]]
            if not leave.any():
                return None
            th = float(val[idx][leave].min())
            cnt = np.bincount(row_of[val <= th], minlength=n)
    return float(th)


def _sparse_augment(
    indptr: NDArray[np.int64],
    col: NDArray[np.int64],
    cnt: NDArray[np.int64],
    col_of_row: NDArray[np.int64],
    row_of_col: NDArray[np.int64],
    r0: int,
) -> tuple[NDArray[np.int64], NDArray[np.bool_]] | None:
    """Augment from free row ``r0`` along a shortest augmenting path in the pairs
    ``col[indptr[r] : indptr[r] + cnt[r]]`` of each row ``r``.

    Returns None on success (the matching is updated in place), else the rows and
    the columns (mask) the alternating search reached.
    """
    n = len(row_of_col)
    seen = np.zeros(n, dtype=bool)
    via = np.full(n, -1, dtype=np.int64)
    owner = np.empty(n, dtype=np.int64)
    frontier = np.array([r0], dtype=np.int64)
    visited = [frontier]
    while len(frontier):
        k = cnt[frontier]
        idx = _ranges(indptr[frontier], k)
        c = col[idx]
        src = np.repeat(frontier, k)
        new = ~seen[c]
        c, src = c[new], src[new]
        if not len(c):
            break
        via[c] = src  # any row that reaches a column will do as its predecessor
        pos = np.arange(len(c))
        owner[c] = pos  # one entry per column (the last written), no sort
        c = c[owner[c] == pos]
        seen[c] = True
        free = c[row_of_col[c] < 0]
        if len(free):
            flip_path(int(free[0]), via, col_of_row, row_of_col)
            return None
        frontier = row_of_col[c]
        visited.append(frontier)
    return np.concatenate(visited), seen


def sparse_within(
    rows: NDArray[np.int64],
    cols: NDArray[np.int64],
    cost: NDArray[Any],
    n: int,
    b: float,
    objective: str,
) -> NDArray[np.int64]:
    """The assignment on the pairs of cost ``<= b``: least total (``"bottleneck"``) or
    least sum of cubes (``"balanced"``); among those, the fewest agents that move.

    (The dense path breaks the remaining ties by the squared displacement too, for
    translated formations; integer weights for the sparse solver leave that out.)

    Examples
    --------
    >>> r, c = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])
    >>> sparse_within(r, c, np.array([0, 4, 4, 7]), 2, 4.0, "bottleneck").tolist()
    [1, 0]
    """
    keep = cost <= b
    r, c = rows[keep], cols[keep]
    d = cost[keep].astype(np.int64)
    # lexicographic: the objective first, then fewest agents that move
    return min_weight_matching(Pairs(r, c, d), n, assignment_weights(d, n, objective, int(b)))


def sparse_minsum_bound(
    rows: NDArray[np.int64], cols: NDArray[np.int64], cost: NDArray[Any], n: int, far: int
) -> NDArray[np.int64]:
    """A min-sum assignment of the costs ``min(C, far)``, every pair not given costing ``far``.

    Its total is a lower bound of the min-sum assignment of any costs that agree
    with the given pairs and are ``>= far`` elsewhere. Solved as one min-cost flow
    (OR-Tools): every agent reaches its given targets at their
    costs (at most ``far``) and every target through one extra node at cost
    ``far``. Agents sent that way get the leftover targets in order.

    Examples
    --------
    >>> r, c = np.array([0, 1]), np.array([0, 0])
    >>> sparse_minsum_bound(r, c, np.array([1, 2]), 2, 5).tolist()
    [0, 1]
    """
    # (imported here: ~0.15 s, and only more than SPARSE_ABOVE agents need it)
    from ortools.graph.python import min_cost_flow

    # a min-cost flow: source -> agent -> target -> sink, the pairs at their costs,
    # and every agent -> X (cost far) -> any target (cost 0), X one node: half the
    # arcs of the 2n x 2n assignment (which repeats every pair), and 3x faster on
    # 10,000 agents on den520d (7 s against 24 s, measured on a loaded machine)
    agents = np.arange(n, dtype=np.int64)
    src, sink, x = 2 * n, 2 * n + 1, 2 * n + 2
    tails = np.concatenate([np.full(n, src), rows, agents, np.full(n, x), n + agents])
    heads = np.concatenate([agents, n + cols, np.full(n, x), n + agents, np.full(n, sink)])
    unit = np.concatenate(
        [np.zeros(n), np.minimum(cost.astype(np.int64), far), np.full(n, far), np.zeros(2 * n)]
    ).astype(np.int64)
    flow = min_cost_flow.SimpleMinCostFlow()
    arcs = flow.add_arcs_with_capacity_and_unit_cost(
        tails.astype(np.int32), heads.astype(np.int32), np.ones(len(tails), np.int64), unit
    )
    flow.set_nodes_supplies(np.array([src, sink], np.int32), np.array([n, -n], np.int64))
    if flow.solve() != flow.OPTIMAL:  # X reaches every target: always feasible
        raise InfeasibleTransitionError("the targets cannot all be matched to agents")
    used = np.asarray(flow.flows(np.asarray(arcs)[n : n + len(rows)])) > 0
    perm = np.full(n, -1, dtype=np.int64)
    perm[rows[used]] = cols[used]
    taken = np.zeros(n, dtype=bool)
    taken[cols[used]] = True
    # agents sent through X (a target outside their pairs) get the leftover targets
    perm[perm < 0] = np.flatnonzero(~taken)
    return perm


# ---------------------------------------------------------------------- fields


@dataclass(frozen=True, eq=False)
class WindowFields:
    """BFS fields of the targets, each on its own window, indexable as ``fields[m, node]``.

    ``data[m]`` is target m's field on the window of ``data.shape[1:]`` cells (a
    square, 3-D a cube, clipped at the grid's edge) whose first cell is
    ``origin[m]`` (``unreached`` beyond the radius searched); ``cells`` maps the
    free-cell nodes of :class:`gridform.graph.FreeGraph` to cells.
    ``fields[m, node]`` (arrays that broadcast) reads the distance of node from
    target m, ``unreached`` outside the window: the interface path allocation
    reads (:func:`gridform.paths.allocate_paths`).
    """

    data: NDArray[np.unsignedinteger]
    origin: NDArray[np.int64]
    cells: Cells
    unreached: int
    radius: int

    def __getitem__(self, key: tuple[Any, Any]) -> NDArray[np.unsignedinteger]:
        m, node = np.broadcast_arrays(*(np.asarray(k, dtype=np.int64) for k in key))
        win = self.data.shape[1:]
        at = [self.cells[node, a] - self.origin[m, a] for a in range(len(win))]
        inside = np.ones(m.shape, dtype=bool)
        for x, size in zip(at, win):
            inside &= (x >= 0) & (x < size)
        # one flat index: a third of the time of the three-array fancy index (measured)
        flat = m
        for x, size in zip(at, win):
            flat = flat * size + np.where(inside, x, 0)
        out = np.take(self.data.reshape(-1), flat.ravel())
        out[~inside.ravel()] = self.unreached
        return out.reshape(m.shape)

    @property
    def dtype(self) -> np.dtype[Any]:
        return self.data.dtype

    @property
    def nbytes(self) -> int:
        return int(self.data.nbytes + self.origin.nbytes)


def _smallest_unsigned(top: float) -> type[np.unsignedinteger]:
    return np.uint8 if top < 255 else np.uint16 if top < 65535 else np.uint32


def search_windows(
    free: BoolGrid,
    target: Cells,
    radius: int,
    cells: Cells,
    *,
    tile: int | None = None,
    run: Callable[[Callable[[Any], Any], list[Any]], list[Any]] | None = None,
) -> WindowFields:
    """BFS fields of every target up to ``radius``, on windows (:class:`WindowFields`).

    Targets are grouped by square (3-D: cubic) tiles of side ``tile`` (default
    ``max(16, radius)``); each tile's targets are searched by
    :func:`scipy.sparse.csgraph.dijkstra` (``limit=radius``) on the free cells of
    the tile grown by ``radius`` on every side, which holds every path of length
    <= ``radius`` that starts in the tile, so the distances within the radius are
    exact. ``run(fn, jobs)`` maps the tiles (threads, or a plain loop).

    Examples
    --------
    >>> free = np.ones((4, 5), dtype=bool); free[1, 1:4] = False
    >>> from gridform.graph import free_graph
    >>> g = free_graph(free)
    >>> f = search_windows(free, np.array([[0, 0]]), 3, g.cells)
    >>> f.data.shape, f[0, g.node[2, 1]].tolist(), int(f[0, g.node[3, 4]]) == f.unreached
    ((1, 4, 5), 3, True)
    >>> free3 = np.ones((2, 3, 3), dtype=bool)
    >>> g3 = free_graph(free3)
    >>> f3 = search_windows(free3, np.array([[0, 0, 0]]), 2, g3.cells)
    >>> far = int(f3[0, g3.node[1, 2, 2]]) == f3.unreached
    >>> f3.data.shape, f3[0, g3.node[1, 1, 0]].tolist(), far
    ((1, 2, 3, 3), 2, True)
    """
    shape = np.asarray(free.shape, dtype=np.int64)
    L = int(radius)
    win = np.minimum(2 * L + 1, shape)
    origin = np.clip(target - L, 0, shape - win).astype(np.int64)
    kind = _smallest_unsigned(L)
    unreached = int(np.iinfo(kind).max)
    data = np.empty((len(target), *win.tolist()), dtype=kind)
    side = max(16, L) if tile is None else int(tile)
    key = np.zeros(len(target), dtype=np.int64)
    for a in range(len(shape)):  # the tile's number, axis by axis (rows, then columns)
        key = key * (int(shape[a]) // side + 1) + target[:, a] // side
    order = np.argsort(key, kind="stable")
    groups = np.split(order, np.flatnonzero(np.diff(key[order])) + 1)

    def one(group: NDArray[np.int64]) -> None:
        corner = target[group[0]] // side * side
        # the tile grown by L, and every target's own window (clipped at the map's edge)
        lo = np.minimum(np.maximum(0, corner - L), origin[group].min(axis=0))
        hi = np.maximum(np.minimum(shape, corner + side + L), origin[group].max(axis=0) + win)
        g = free_graph(free[tuple(slice(int(a), int(b)) for a, b in zip(lo, hi))])
        src = g.node[tuple((target[group] - lo).T)]
        for first in range(0, len(group), 64):
            part = group[first : first + 64]
            data[part] = _window_part(g, src[first : first + 64], L, unreached, kind,
                                      (origin[part] - lo, win, hi - lo))  # fmt: skip

    deadline, first = deadline_now(), groups[0] if groups else None

    def checked(group: NDArray[np.int64]) -> None:
        if group is not first:  # a time limit stops the searches between two tiles
            check_expired(deadline, what="the window searches")
        one(group)

    if run is None:
        for grp in groups:
            checked(grp)
    else:
        run(checked, groups)
    return WindowFields(data=data, origin=origin, cells=cells, unreached=unreached, radius=L)


def _window_part(
    g: Any, src: NDArray[np.int64], L: int, unreached: int, kind: Any, box: tuple[Any, Any, Any]
) -> NDArray[np.unsignedinteger]:
    """The fields of the targets at nodes ``src`` of ``g`` (a tile's grown box) up to
    ``L``, cut to each target's window: ``box`` = (the windows' first cells in the
    box, the window's shape, the box's shape)."""
    from scipy.sparse.csgraph import dijkstra

    at, win, size = box
    d = np.atleast_2d(dijkstra(g.csr, unweighted=True, indices=src, limit=float(L)))
    grid = np.full((len(src), *size.tolist()), unreached, dtype=kind)
    np.minimum(d, unreached, out=d)
    every = (slice(None), *g.cells.T)
    grid[every] = d
    dims = len(win)
    index: list[Any] = [np.arange(len(src)).reshape((-1,) + (1,) * dims)]
    for a in range(dims):  # each axis' window cells, broadcast over the others
        shape = [len(src)] + [1] * dims
        shape[1 + a] = int(win[a])
        index.append((at[:, a, None] + np.arange(int(win[a]))).reshape(shape))
    return grid[tuple(index)]


def pairs_within(
    fields: WindowFields,
    target: Cells,
    start: Cells,
    node_of_start: NDArray[np.int64],
    radius: int | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.unsignedinteger]]:
    """The ``(agent, target, distance)`` triples the fields reach (distance < unreached),
    or, with ``radius`` (at most the fields' radius), those of distance <= ``radius``.

    Candidates are the starts within Chebyshev distance ``radius`` of each target
    (:class:`scipy.spatial.cKDTree`): every cell within the radius is one, and
    inside the target's window.
    """
    from scipy.spatial import cKDTree

    top = fields.radius if radius is None else min(int(radius), fields.radius)
    pairs = cKDTree(target).sparse_distance_matrix(
        cKDTree(start), float(top), p=np.inf, output_type="ndarray"
    )
    m = pairs["i"].astype(np.int64)
    k = pairs["j"].astype(np.int64)
    d = fields[m, node_of_start[k]]
    ok = d <= top  # unreached is above every radius
    return k[ok], m[ok], d[ok]


@dataclass(frozen=True, eq=False)
class SparseCosts:
    """The costs :func:`~gridform.assignment.bfs_assignment` returns for large ``N``.

    ``rows``, ``cols``, ``cost`` are the ``(agent, target, distance)`` triples of
    the pairs within the radius searched (``limit``), exact BFS distances; every
    other pair is at least ``limit + 1`` away. ``cost[rows, cols]`` reads entries
    like a dense ``(n, n)`` matrix: the exact distance where stored, ``limit + 1``
    (a lower bound) elsewhere; :attr:`pairs` is the CSR array (built on first use).

    Examples
    --------
    >>> c = SparseCosts(np.array([0, 1]), np.array([1, 0]), np.array([3, 4]), 2, 5.0)
    >>> c[np.array([0, 0, 1]), np.array([0, 1, 0])].tolist()
    [6.0, 3.0, 4.0]
    """

    rows: NDArray[np.int64]
    cols: NDArray[np.int64]
    cost: NDArray[Any]
    n: int
    limit: float

    @property
    def shape(self) -> tuple[int, int]:
        return (self.n, self.n)

    @cached_property
    def _keys(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        keys = self.rows.astype(np.int64) * self.n + self.cols
        order = np.argsort(keys)
        return keys[order], order

    @cached_property
    def pairs(self) -> Any:
        """The stored pairs as an ``(n, n)`` :class:`scipy.sparse.csr_array`."""
        from scipy import sparse

        shape = (self.n, self.n)
        return sparse.csr_array((self.cost.astype(np.float64), (self.rows, self.cols)), shape=shape)

    def __getitem__(self, key: tuple[Any, Any]) -> NDArray[np.float64]:
        r, c = np.broadcast_arrays(*(np.asarray(k, dtype=np.int64) for k in key))
        keys, order = self._keys
        want = r.ravel() * self.n + c.ravel()
        out = np.full(len(want), self.limit + 1.0)
        if len(keys):
            pos = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
            hit = keys[pos] == want
            out[hit] = self.cost[order[pos[hit]]]
        return out.reshape(r.shape)

    def triples(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[Any]]:
        """``(rows, cols, costs)`` of the stored pairs."""
        return self.rows, self.cols, self.cost

    def bottleneck(self) -> float:
        """The bottleneck value, or ``limit + 1`` (a lower bound) if the pairs hold no
        perfect matching."""
        b = sparse_bottleneck(self.rows, self.cols, self.cost, self.n)
        return self.limit + 1.0 if b is None else b

    def minsum(self) -> NDArray[np.int64]:
        """A min-sum assignment of the lower-bound costs (:func:`sparse_minsum_bound`)."""
        return sparse_minsum_bound(self.rows, self.cols, self.cost, self.n, int(self.limit) + 1)


#: searched cells (targets x window cells) up to which the pairs are found by window
#: searches around every target (all pairs within a radius: the thresholds up to it
#: need no search); beyond it (compact groups far from their targets, whose pairs
#: within the bottleneck are nearly all N^2 of them) the candidates grow from the
#: nearest pairs where a certificate needs one (``gridform._grid_matching``)
WINDOW_WORK = 6.0e7


#: a re-plan reads every pair within the kept fields' radius off them while there are
#: at most this many (Chebyshev pairs, counted first); beyond it (compact groups:
#: nearly all N^2 pairs, 10^8 at 10,000 agents) it takes the path without windows
WINDOW_PAIRS = 2.0e7

#: ... and the window searches also run up to this many searched cells when the pairs
#: within the radius are few (at most ``WINDOW_PAIRS`` within Chebyshev distance):
#: random layouts of tens of thousands of agents, whose windows cost seconds but
#: whose Hall tests, without windows, searched the whole map thousands of times
#: (30,000 agents on random-1024-1024-20: 4,739 searches, 141 of 169 s; measured)
WINDOW_WORK_FEW = 4.0e8


def _kept_pairs(bfs: SparseSearch, start: Cells) -> int:
    """How many ``(agent, target)`` pairs lie within Chebyshev distance of the kept
    fields' radius (an upper bound of the pairs :meth:`SparseSearch.pairs` reads)."""
    return _box_pairs(bfs.t, start, float(bfs.limit))


def _box_pairs(target: Cells, start: Cells, radius: float) -> int:
    """How many ``(agent, target)`` pairs lie within Chebyshev distance ``radius``:
    an upper bound of the pairs within BFS distance ``radius``."""
    from scipy.spatial import cKDTree

    return int(cKDTree(target).count_neighbors(cKDTree(start), radius, p=np.inf))


def _use_windows(target: Cells, start: Cells, reach: float, dims: int) -> bool:
    """Search every target's window of radius ``reach``: while the searched cells
    stay within :data:`WINDOW_WORK`, or within :data:`WINDOW_WORK_FEW` when the
    pairs they hold are few (:data:`WINDOW_PAIRS`; compact groups far apart hold
    nearly all ``N^2``)."""
    work = len(start) * (2.0 * reach + 1.0) ** dims
    if work <= WINDOW_WORK:
        return True
    return work <= WINDOW_WORK_FEW and _box_pairs(target, start, reach) <= WINDOW_PAIRS


def _complete_pairs(
    bfs: SparseSearch,
    start: Cells,
    reach: float,
    cap: float | None,
    run: Callable[[Callable[[Any], Any], list[Any]], list[Any]],
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Every pair within a window radius whose pairs hold a perfect matching (the
    radius grows: ``1.25 (L + 1) + 4``, at least doubling after a second miss), or
    within ``cap`` when that is smaller."""
    n, misses = len(start), 0
    while True:
        if bfs.limit < min(np.floor(reach), bfs.n_free):
            bfs.search(reach, run)
        r, c, d = bfs.pairs(start)
        done = bfs.limit >= bfs.n_free or (cap is not None and bfs.limit >= cap)
        if done or (max_matching(Pairs(r, c, d), n) >= 0).all():
            return r, c, d.astype(np.int64)
        low = bfs.limit + 1.0
        grown = 2.0 * reach if misses else 0.0
        reach, misses = max(grown, 1.25 * low + 4.0), misses + 1


class SparseSearch:
    """The targets' searches of the sparse path, kept for re-plans (``FieldCache.searches``).

    ``fields`` (:class:`WindowFields`) holds every target's distances up to
    ``limit``; :meth:`pairs` reads the ``(agent, target, distance)`` triples of
    any start cells off them, with no search.
    """

    def __init__(self, free: BoolGrid, target: Cells) -> None:

        self.free, self.t = free, target
        self.graph = free_graph(free)
        self.n_free = float(len(self.graph.cells))
        self.limit = -1.0
        self.fields: WindowFields | None = None

    def restart(self, free: BoolGrid, target: Cells) -> bool:
        """Can the kept fields serve these free cells and targets?"""
        return (
            self.fields is not None
            and np.array_equal(target, self.t)
            and np.array_equal(free, self.free)
        )

    def search(self, reach: float, run: Callable[[Callable[[Any], Any], list[Any]], Any]) -> None:
        """Search every target up to ``reach`` (at most the number of free cells),
        within the memory limit in force (:func:`gridform.limits.check_memory`)."""
        lim = int(min(np.floor(reach), self.n_free))
        need = window_fields_memory(self.free.shape, len(self.t), lim)
        check_memory(need, what=f"the window searches of {len(self.t)} targets up to {lim}")
        self.fields = search_windows(self.free, self.t, lim, self.graph.cells, run=run)
        self.limit = float(lim)

    def pairs(
        self, start: Cells, radius: int | None = None
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[Any]]:
        """The pairs of ``start`` and the targets within the radius searched (or within
        ``radius``, if smaller)."""
        assert self.fields is not None
        node = self.graph.node[tuple(start.T)]
        return pairs_within(self.fields, self.t, start, node, radius)


def sparse_bfs_assignment(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    labels: NDArray[np.int64],
    objective: str,
    reuse: Any,
    lower_bounds: bool,
    cap: float | None,
    run: Callable[[Callable[[Any], Any], list[Any]], list[Any]],
    fields: bool = True,
) -> tuple[NDArray[np.int64], SparseCosts, Any]:
    """The bottleneck/balanced assignment of :func:`~gridform.assignment.bfs_assignment`
    without a search per target over the bottleneck's radius (issue 26).

    Candidate pairs (exact distances) start as each agent's nearest target and each
    target's nearest agent (two multi-source searches; the larger of the two
    farthest nearest distances is a lower bound ``b0`` of the bottleneck), plus, on
    a re-plan (``reuse``), every pair the kept fields reach. The bottleneck ``b`` is
    then certified on the whole graph by :func:`gridform._grid_matching.certified_bottleneck`
    (a perfect matching on pairs ``<= b``, a Hall set below it) and the assignment
    by :func:`gridform._grid_matching.certified_within` (optimal among *all* pairs
    ``<= b``, priced by a dilation over the graph), so the candidates grow only
    where a certificate needs a pair. While the window searches around every
    target up to the radius cost at most ``WINDOW_WORK`` searched cells, every
    pair within that radius is found first (then every threshold up to it is
    decided by one max flow, and the assignment is one OR-Tools assignment on all
    the pairs ``<= b``). Only then are the targets' fields searched, up to ``b``,
    for the paths. With ``lower_bounds``, ``cache.minsum_total`` is a lower bound of
    the min-sum total: the larger of the sums of every agent's nearest-target and
    every target's nearest-agent distance and, after window searches, of
    :func:`sparse_minsum_bound` (the pairs beyond the radius at radius + 1).
    Returns the assignment, its pairs (``limit = -1``: pairs not stored are only
    known to be >= 0) and a :class:`~gridform.searches.FieldCache`; ``cap`` as for
    ``bfs_assignment`` (``BeyondCap`` when the bottleneck exceeds it). The fields
    for the paths: :func:`path_fields` (``fields=False``: none, the caller's paths
    read none).
    """
    n = len(start)
    bfs = getattr(reuse, "searches", None) if reuse is not None else None
    reused = isinstance(bfs, SparseSearch) and bfs.restart(free, target)
    if not reused or not isinstance(bfs, SparseSearch):
        bfs = SparseSearch(free, target)
    g = bfs.graph
    sn, tn = g.node[tuple(start.T)], g.node[tuple(target.T)]
    to_t, near_t = nearest_sources(g, tn, at=sn)
    to_s, near_s = nearest_sources(g, sn, at=tn)
    if (near_t < 0).any() or (near_s < 0).any():  # check_components rules this out
        raise InfeasibleTransitionError("the targets cannot all be matched to agents")
    every = np.arange(n, dtype=np.int64)
    pairs = Pairs(every, near_t, to_t.astype(np.int64))
    pairs = pairs.plus(near_s, every, to_s.astype(np.int64))
    if free.all():  # an open box: its L1 distances are the BFS distances
        pairs = pairs.plus(*nearest_l1_pairs(start, target, OPEN_NEAREST))
    lower = int(max(to_t.max(), to_s.max()))
    reach = 1.25 * lower + 4.0
    few = reused and _kept_pairs(bfs, start) <= WINDOW_PAIRS
    windows = few or _use_windows(target, start, reach, free.ndim)
    if windows:  # every pair within a radius that holds a perfect matching
        r, c, d = _complete_pairs(bfs, start, reach, cap, run)
        pairs = pairs.plus(r, c, d)
    complete = int(bfs.limit) if windows else -1
    upper = complete if windows else None  # the window's pairs hold a perfect matching
    if not windows:  # a perfect matching of exact pairs: the bottleneck is bisected
        start_match = far_first_matching(g, sn, tn)
        pairs = pairs.plus(start_match.rows, start_match.cols, start_match.dist)
        upper = int(start_match.dist.max())
    first = pairs
    b, match, pairs = certified_bottleneck(g, sn, tn, pairs, lower, cap, complete, upper)
    if cap is not None and b > cap:
        raise BeyondCap(f"no assignment within cap {cap:g} of these starts")
    deadline = deadline_now()  # each of the steps below is one library call
    check_expired(deadline, what="the bottleneck assignment")
    if windows:  # every pair <= b is known: one assignment on them
        within = pairs.within(b)
        perm = sparse_within(within.rows, within.cols, within.dist, n, b, objective)
    else:  # column generation, priced on the graph, from the first pairs and the
        # matching at b: the pairs of the Hall tests (nearly all N^2 of them
        # between compact groups) made each assignment slower, not the rounds fewer
        start_pairs = first.within(b).plus(every, match, pairs.dist_of(every, match))
        perm, pairs, _ = certified_within(g, sn, tn, start_pairs, b, objective)
    total, minsum = None, None
    check_expired(deadline, what="the assignment within the bottleneck")
    if lower_bounds:  # each agent goes at least to its nearest target, and vice versa
        total = int(max(to_t.sum(), to_s.sum()))
        if windows:  # and the min-sum of the pairs, every other one at limit + 1
            far = int(complete) + 1
            minsum = sparse_minsum_bound(pairs.rows, pairs.cols, pairs.dist, n, far)
            got = SparseCosts(pairs.rows, pairs.cols, pairs.dist, n, float(complete))
            total = max(total, int(np.minimum(got[every, minsum], far).sum()))
            check_expired(deadline, what="the min-sum lower bound")
    if fields and bfs.limit < b:  # the fields the paths are read off (and the steps: >= b)
        radius = b if fields_searched(bfs, float(b)) else 0  # 3-D: else per-agent searches
        need = transition_memory(free.shape, n, bfs=True, dense_pairs=False, span=b, radius=radius)
        check_memory(need, what=f"a transition of {n} agents whose bottleneck is {b}")
    kept = path_fields(bfs, float(b), run) if fields else None
    cache = FieldCache(
        graph=g,
        fields=kept,
        unreached=kept.unreached if kept is not None else 0,
        bottleneck=float(b),
        minsum_total=total,
        searches=bfs if kept is not None else None,
    )
    return perm, SparseCosts(pairs.rows, pairs.cols, pairs.dist, n, -1.0), cache


#: on an open box (every cell free), the candidate pairs start with each agent's and
#: each target's this many nearest partners, whose L1 distances are exact: fewer
#: rounds of column generation (a block of 10,000 drones lifted in 64^3,
#: ``benchmarks/bench_3d.py``: 18 rounds with 16, 22 without; the same assignment)
OPEN_NEAREST = 16


def nearest_l1_pairs(
    start: Cells, target: Cells, k: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """``(agent, target, L1 distance)`` of each agent's ``k`` nearest targets and each
    target's ``k`` nearest agents (:class:`scipy.spatial.cKDTree`, ``p=1``; repeats
    possible).

    Examples
    --------
    >>> r, c, d = nearest_l1_pairs(np.array([[0, 0], [0, 5]]), np.array([[0, 4], [1, 0]]), 1)
    >>> r.tolist(), c.tolist(), d.tolist()
    ([0, 1, 1, 0], [1, 0, 0, 1], [1, 1, 1, 1])
    """
    from scipy.spatial import cKDTree

    k = min(int(k), len(start))
    if k < 1:
        z = np.zeros(0, dtype=np.int64)
        return z, z, z
    _, near_t = cKDTree(target).query(start, k=k, p=1)
    _, near_s = cKDTree(start).query(target, k=k, p=1)
    near_t, near_s = near_t.reshape(len(start), k), near_s.reshape(len(target), k)
    every = np.arange(len(start), dtype=np.int64)
    rows = np.concatenate([np.repeat(every, k), near_s.ravel()]).astype(np.int64)
    cols = np.concatenate([near_t.ravel(), np.repeat(every, k)]).astype(np.int64)
    dist = np.abs(start[rows] - target[cols]).sum(axis=1).astype(np.int64)
    return rows, cols, dist


#: 3-D: the window fields of the paths are searched only up to this many bytes (a
#: cube of side ``2 b + 1`` a target: 10,000 drones at b = 73 would need 32 GB); beyond
#: it path allocation searches per agent. 2-D keeps its fields whatever their size
#: (10,000 agents at b = 100: 0.4 GB).
FIELDS_3D_BYTES = 1 << 30


def path_fields(
    bfs: SparseSearch, b: float, run: Callable[[Callable[[Any], Any], list[Any]], Any]
) -> WindowFields | None:
    """The window fields up to the bottleneck ``b`` that the paths are read off
    (searched now if the fields so far are smaller), or None in 3-D when they would
    take more than :data:`FIELDS_3D_BYTES`.

    Examples
    --------
    >>> bfs = SparseSearch(np.ones((1, 4), bool), np.array([[0, 3]]))
    >>> path_fields(bfs, 2.0, lambda fn, jobs: [fn(j) for j in jobs]).data.tolist()
    [[[255, 2, 1, 0]]]
    """
    if bfs.limit < b:
        if not fields_searched(bfs, b):
            return None
        bfs.search(b, run)
    return bfs.fields


def fields_searched(bfs: SparseSearch, b: float) -> bool:
    """Does :func:`path_fields` search the window fields up to ``b`` (always in 2-D;
    in 3-D while they take at most :data:`FIELDS_3D_BYTES`)?

    Examples
    --------
    >>> fields_searched(SparseSearch(np.ones((64, 64, 64), bool), np.zeros((10_000, 3), int)), 73)
    False
    """
    window = np.minimum(2.0 * b + 1.0, np.asarray(bfs.free.shape)).prod()
    return bool(bfs.free.ndim != 3 or len(bfs.t) * window <= FIELDS_3D_BYTES)


def flip_path(
    c: int, via: NDArray[np.int64], col_of_row: NDArray[np.int64], row_of_col: NDArray[np.int64]
) -> None:
    """Flip the augmenting path that ends at free column ``c`` (in place).

    ``via[c]`` is the row the search reached column ``c`` from; the path runs back
    through each row's matched column to the free row it started from.
    """
    while c >= 0:
        r = int(via[c])
        c_prev = int(col_of_row[r])
        col_of_row[r], row_of_col[c] = c, r
        c = c_prev
