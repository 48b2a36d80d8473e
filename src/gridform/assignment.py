"""Distances and target assignment (Section III-A of the paper).

Pipeline position: *assignment* → paths → balancing → scheduling.

* :func:`l1_cost_matrix` — eq. (1), ``d(a, t) = |i-k| + |j-l|``, for an open grid.
* :func:`grid_graph`, :func:`bfs_distance_field`, :func:`bfs_cost_matrix` — shortest
  feasible path lengths on the 4-connected graph of free cells, computed with
  :func:`scipy.sparse.csgraph.shortest_path` (unweighted, i.e. BFS) from the target
  cells in chunks, so memory stays ``O(chunk * R * C)``.
* :func:`assign_targets` — Kuhn–Munkres (:func:`scipy.optimize.linear_sum_assignment`,
  or for small matrices its numpy copy ``gridform._lsap``, which spares the
  import) minimising the total distance; a target that no agent can reach raises
  :class:`~gridform.exceptions.InfeasibleTransitionError` naming the cell.
* :func:`bfs_assignment` — the same assignments on BFS distances without the full
  matrix: one :func:`scipy.sparse.csgraph.dijkstra` search per target on the
  free-cell graph, stopped at a radius (``limit``), with lower bounds beyond it and
  a certificate that the chosen pairs are exact; the radii grow until it holds.
  A :class:`FieldCache` carries the searches to the paths and to re-plans;
  ``workers`` threads share the searches (:func:`check_workers`).
* :func:`bottleneck_assignment` — the min–max assignment value, the makespan lower
  bound, by the threshold algorithm with augmenting paths (vectorised BFS).

Unreachable pairs have cost ``inf`` in every cost matrix.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, TypeGuard

import numpy as np
from numpy.typing import NDArray

from ._checks import as_cost_matrix, as_int_cells, as_workers
from ._typing import BoolGrid, Cells
from .exceptions import GridformError, InfeasibleTransitionError, InvalidInputError

if TYPE_CHECKING:
    from scipy import sparse

    from ._sparse_assignment import SparseCosts, SparseSearch, WindowFields

__all__ = [
    "FieldCache",
    "FreeGraph",
    "assign_targets",
    "bfs_assignment",
    "bfs_cost_matrix",
    "bfs_distance_field",
    "bottleneck_assignment",
    "bounded_distance_field",
    "check_components",
    "check_workers",
    "constrained_assignment",
    "free_graph",
    "free_labels",
    "grid_graph",
    "l1_cost_matrix",
]

#: neighbour offsets in the fixed order used everywhere: up, down, left, right
NEIGHBOURS = np.array([(-1, 0), (1, 0), (0, -1), (0, 1)], dtype=np.int64)


def l1_cost_matrix(start: Cells, target: Cells) -> NDArray[np.float64]:
    """L1 distances ``C[n, m] = d(start[n], target[m])`` (eq. 1).

    Parameters
    ----------
    start : (N, 2) int array
        The agents' cells.
    target : (M, 2) int array
        The target cells.

    Examples
    --------
    >>> l1_cost_matrix(np.array([[0, 0], [1, 1]]), np.array([[0, 2], [2, 0]])).tolist()
    [[2.0, 2.0], [2.0, 2.0]]
    """
    s = as_int_cells(start, "start").astype(np.float64)
    t = as_int_cells(target, "target").astype(np.float64)
    out = np.abs(s[:, None, 0] - t[None, :, 0])
    out += np.abs(s[:, None, 1] - t[None, :, 1])
    return out


def grid_graph(free: BoolGrid) -> sparse.csr_matrix:
    """The 4-connected graph of the free cells, as a CSR adjacency over flat indices.

    Node ``r * C + c`` is cell ``(r, c)``; blocked cells are isolated nodes.

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.

    Examples
    --------
    >>> g = grid_graph(np.array([[True, True], [False, True]]))
    >>> g.nnz  # edges (0,0)-(0,1) and (0,1)-(1,1), both directions
    4
    """
    from scipy import sparse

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

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.
    source : (int, int)
        The source cell.
    graph : scipy.sparse.csr_matrix, optional
        The free-cell graph (:func:`grid_graph`), if already built.

    Examples
    --------
    >>> free = np.array([[True, True, True], [True, False, True]])
    >>> bfs_distance_field(free, (1, 0)).tolist()
    [[1.0, 2.0, 3.0], [0.0, inf, 4.0]]
    """
    from scipy.sparse.csgraph import shortest_path

    free = np.asarray(free, dtype=bool)
    g = grid_graph(free) if graph is None else graph
    r, c = int(source[0]), int(source[1])
    d = shortest_path(g, method="D", unweighted=True, indices=r * free.shape[1] + c)
    d = np.asarray(d, dtype=np.float64).reshape(free.shape)
    d[~free] = np.inf
    return d


def bounded_distance_field(
    free: BoolGrid, source: Any, radius: float
) -> tuple[NDArray[np.float64], tuple[int, int]]:
    """BFS distances from ``source`` up to ``radius``, on the window that can hold them.

    Every path of length <= ``radius`` stays inside the L1 ball around the source, so
    searching the free cells of the square window ``source ± radius`` gives the
    exact distance of every cell within ``radius``; farther cells are ``inf``.

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.
    source : (int, int)
        The source cell.
    radius : float
        The largest distance searched.

    Returns
    -------
    field : (h, w) array
        Distances on the window (``inf`` beyond ``radius``, on blocked cells and
        outside the reach).
    origin : (int, int)
        Grid cell of the window's top-left corner.

    Examples
    --------
    >>> field, origin = bounded_distance_field(np.ones((5, 5), dtype=bool), (2, 2), 1)
    >>> origin, field.tolist()
    ((1, 1), [[inf, 1.0, inf], [1.0, 0.0, 1.0], [inf, 1.0, inf]])
    """
    from scipy.sparse.csgraph import dijkstra

    rows, cols = free.shape
    r, c = int(source[0]), int(source[1])
    k = int(min(radius, rows + cols))
    r0, r1 = max(0, r - k), min(rows, r + k + 1)
    c0, c1 = max(0, c - k), min(cols, c + k + 1)
    win = free[r0:r1, c0:c1]
    g = grid_graph(win)
    src = (r - r0) * (c1 - c0) + (c - c0)
    d = dijkstra(g, unweighted=True, indices=src, limit=float(radius))
    d = np.asarray(d, dtype=np.float64).reshape(win.shape)
    d[~win] = np.inf
    return d, (r0, c0)


def _fields_chunks(
    free: BoolGrid,
    sources: Cells,
    graph: sparse.csr_matrix,
    chunk: int,
    limit: float | None = None,
) -> Any:
    from scipy.sparse.csgraph import dijkstra, shortest_path

    cols = free.shape[1]
    flat = sources[:, 0] * cols + sources[:, 1]
    for lo in range(0, len(flat), chunk):
        idx = flat[lo : lo + chunk]
        if limit is None:
            d = shortest_path(graph, method="D", unweighted=True, indices=idx)
        else:  # BFS that stops beyond ``limit``: inf there
            d = dijkstra(graph, unweighted=True, indices=idx, limit=float(limit))
        yield lo, np.atleast_2d(d)


def bfs_cost_matrix(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    graph: sparse.csr_matrix | None = None,
    chunk: int = 64,
    limit: float | None = None,
) -> NDArray[np.float64]:
    """Shortest feasible path lengths ``C[n, m]`` from ``start[n]`` to ``target[m]``.

    With ``limit``, the searches stop at that distance and longer pairs get ``inf``.

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.
    start : (N, 2) int array
        The agents' cells.
    target : (M, 2) int array
        The target cells.
    graph : scipy.sparse.csr_matrix, optional
        The free-cell graph (:func:`grid_graph`), if already built.
    chunk : int
        Number of sources searched per call of the shortest-path routine.
    limit : float, optional
        Stop the searches at this distance; longer pairs get ``inf``.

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
    for lo, d in _fields_chunks(free, t, g, chunk, limit):
        out[:, lo : lo + d.shape[0]] = d[:, sflat].T
    return out


def free_labels(free: BoolGrid) -> NDArray[np.int64]:
    """Label the 4-connected components of the free cells ``1`` to ``k`` (0 on blocked cells).

    Components are numbered in the order of their first cell (row-major), as
    :func:`scipy.ndimage.label` numbers them; computed with
    :func:`scipy.sparse.csgraph.connected_components` on :func:`grid_graph`, which
    the searches import anyway (``scipy.ndimage`` alone takes about 0.2 s to import),
    or on small maps before csgraph is imported by the numpy union-find of
    ``gridform._numpy_bfs`` (``NUMPY_SEARCH_WORK`` free cells at most).

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.

    Examples
    --------
    >>> free_labels(np.array([[True, False, True], [True, False, False]])).tolist()
    [[1, 0, 2], [1, 0, 0]]
    """
    free = np.asarray(free, dtype=bool)
    out = np.zeros(free.shape, dtype=np.int64)
    if not free.any():
        return out
    if _numpy_searches(int(free.sum())):
        from ._numpy_bfs import component_labels

        g = free_graph(free)
        # a component's root is its first node (row-major): its rank is its label
        _, inverse = np.unique(component_labels(g.nbr), return_inverse=True)
        out[g.cells[:, 0], g.cells[:, 1]] = inverse.ravel() + 1
        return out
    from scipy.sparse.csgraph import connected_components

    _, comp = connected_components(grid_graph(free), directed=False)
    comp = comp.reshape(free.shape)
    # renumber the components of free cells 1..k in order of first appearance
    _, first, inverse = np.unique(comp[free], return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(1, len(first) + 1)
    out[free] = rank[inverse.ravel()]
    return out


#: searches of at most this many (source, cell) pairs run in numpy
#: (``gridform._numpy_bfs``, the same distances) while ``scipy.sparse.csgraph`` is
#: not imported yet: its import costs ~0.07 s over ``scipy.sparse``'s; the numpy BFS
#: runs at about half dijkstra's speed (den520d, 100 targets, radius 94: 0.46 s
#: against 0.24 s on a loaded machine), so it pays for small searches only
NUMPY_SEARCH_WORK = 500_000


def _numpy_searches(work: float) -> bool:
    """Run a search of ``work`` (source, cell) pairs in numpy rather than scipy?"""
    return work <= NUMPY_SEARCH_WORK and "scipy.sparse.csgraph" not in sys.modules


def check_components(free: BoolGrid, start: Cells, target: Cells) -> NDArray[np.int64]:
    """Label the 4-connected free components and check each has as many starts as targets.

    Returns the label image (0 on blocked cells). This is exactly the condition for a
    transition to be feasible: a perfect matching of finite cost exists iff every
    component holds as many agents as target cells.

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.
    start : (N, 2) int array
        The agents' cells.
    target : (N, 2) int array
        The target cells.

    Raises
    ------
    InfeasibleTransitionError
        Naming a target cell of a component with too few agents (or, if targets are
        missing, a start cell whose component has too few targets).

    Examples
    --------
    >>> free = np.array([[True, False, True]])
    >>> check_components(free, np.array([[0, 0]]), np.array([[0, 2]]))
    Traceback (most recent call last):
    ...
    gridform.exceptions.InfeasibleTransitionError: target cell (0, 2) cannot be reached by any agent
    """
    labels = free_labels(free)
    ls = labels[start[:, 0], start[:, 1]]
    lt = labels[target[:, 0], target[:, 1]]
    n_lab = int(labels.max()) + 1
    cs = np.bincount(ls, minlength=n_lab)
    ct = np.bincount(lt, minlength=n_lab)
    short = np.flatnonzero(ct > cs)
    if len(short):
        lab = int(short[0])
        m = int(np.flatnonzero(lt == lab)[0])
        r, c = int(target[m, 0]), int(target[m, 1])
        if cs[lab] == 0:
            raise InfeasibleTransitionError(
                f"target cell ({r}, {c}) cannot be reached by any agent"
            )
        raise InfeasibleTransitionError(
            f"target cell ({r}, {c}) cannot be matched: its region holds {ct[lab]} target "
            f"cells but only {cs[lab]} agents"
        )
    return labels.astype(np.int64)


@dataclass(frozen=True, eq=False)
class FreeGraph:
    """The 4-connected graph of the free cells only, with a neighbour table.

    Attributes
    ----------
    node : (R, C) int ndarray
        Node of each cell, -1 on blocked cells.
    cells : (K, 2) int ndarray
        Cell of each node.
    csr : scipy.sparse.csr_matrix
        The adjacency of the nodes (built on first use: the numpy searches of
        small instances need only ``nbr``).
    nbr : (K, 4) int ndarray
        The up, down, left, right neighbour of each node (-1 where there is none).
    """

    node: NDArray[np.int64]
    cells: Cells
    nbr: NDArray[np.int64]

    @cached_property
    def csr(self) -> sparse.csr_matrix:
        from scipy import sparse

        n = len(self.cells)
        src = np.repeat(np.arange(n), 4)
        dst = self.nbr.ravel()
        ok = dst >= 0
        # float64 and int32 indices, as csgraph works on: no conversion per search
        return sparse.csr_matrix(
            (np.ones(int(ok.sum()), dtype=np.float64), (src[ok], dst[ok])), shape=(n, n)
        )


def free_graph(free: BoolGrid) -> FreeGraph:
    """Build the :class:`FreeGraph` of a free-cell mask.

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.

    Examples
    --------
    >>> g = free_graph(np.array([[True, True], [False, True]]))
    >>> g.cells.tolist(), g.nbr.tolist()
    ([[0, 0], [0, 1], [1, 1]], [[-1, -1, -1, 1], [-1, 2, 0, -1], [1, -1, -1, -1]])
    >>> g.csr.nnz
    4
    """
    free = np.asarray(free, dtype=bool)
    rows, cols = free.shape
    cells = np.argwhere(free).astype(np.int64)
    node = np.full(free.shape, -1, dtype=np.int64)
    node[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    padded = np.full((rows + 2, cols + 2), -1, dtype=np.int64)
    padded[1:-1, 1:-1] = node
    r, c = cells[:, 0] + 1, cells[:, 1] + 1
    nbr = np.stack([padded[r - 1, c], padded[r + 1, c], padded[r, c - 1], padded[r, c + 1]], axis=1)
    return FreeGraph(node=node, cells=cells, nbr=nbr.reshape(len(cells), 4))


@dataclass
class FieldCache:
    """What an assignment found on the way, kept for the next steps of the pipeline.

    :func:`bfs_assignment` keeps the fields and their graph for path allocation;
    :func:`constrained_assignment` keeps ``minsum`` and ``bottleneck`` for the lower
    bounds.

    On the sparse path (more than ``SPARSE_ABOVE`` agents) ``fields`` is a
    ``WindowFields`` (each target's field on the window of its radius, read the
    same way, ``fields[m, node]``) and ``searches`` a ``SparseSearch``.

    A cache passed again to :func:`bfs_assignment` with the same free cells and
    targets (new starts: a re-plan) reuses the searches kept in ``searches``
    instead of searching again. With ``lower_bounds=False`` the min-sum assignment
    (one more assignment, for the sum-of-costs bound only) is not computed.

    ``cap`` (a re-plan that must not be longer than the plan it may replace): on
    the sparse path, pairs costlier than ``cap`` are not read off the kept fields,
    and an assignment whose bottleneck exceeds it raises ``_BeyondCap`` (no
    plan from these starts can end within ``cap`` steps). The assignment found is
    the same as without the cap whenever its bottleneck is ``<= cap``.

    Attributes
    ----------
    graph : FreeGraph or None
        The free-cell graph the fields refer to.
    fields : ndarray of int or WindowFields or None
        Per target, the BFS distance of every free node (``unreached`` where
        unreachable), or windows of them on large maps.
    unreached : int
        The value that marks an unreachable node in ``fields``.
    minsum : ndarray of int or None
        The min-sum assignment of the final cost matrix.
    bottleneck : float or None
        The bottleneck value of the final cost matrix.
    searches : object or None
        The incremental searches behind ``fields`` (private types), reused by the
        later steps.
    lower_bounds : bool
        ``False``: skip the min-sum assignment (see above).
    cap : float or None
        The longest pair cost a re-plan may use (see above); None: no cap.
    """

    graph: FreeGraph | None = None
    fields: NDArray[np.integer] | WindowFields | None = None
    unreached: int = 0
    minsum: NDArray[np.int64] | None = None
    bottleneck: float | None = None
    searches: _Searches | SparseSearch | None = None
    lower_bounds: bool = True
    cap: float | None = None


class _BeyondCap(GridformError):
    """The bottleneck of an assignment exceeds :attr:`FieldCache.cap` (a re-plan that
    cannot end before the plan it was to improve)."""


#: keep the targets' BFS fields for path allocation when they fit in this many bytes
FIELD_CACHE_BYTES = 1 << 30

#: above this many free cells, small searches run on windows around their targets
#: (a search on the shared graph writes a dense row of all free cells per target)
WINDOWS_ABOVE = 250_000

#: ... when the search's square window holds less than this fraction of the free cells
#: (a window costs ~150 ns per cell to build; a shared-graph search ~2 ns per free
#: cell to set up its output row, measured)
WINDOW_FRACTION = 1.0 / 50.0

#: bytes of dense search output per chunk of targets on the shared graph
CHUNK_BYTES = 1 << 27

#: above this many agents, the bottleneck objectives run on pairs, not N x N matrices
#: (:mod:`gridform._sparse_assignment`; memory O(N k), see docs/architecture.md). At
#: 2000 agents the dense path was as fast or faster on brc202d (4.0 s against 4.7-5.8 s)
#: with makespans up to 3 % shorter; at 3000 the sparse one was 2-4x faster, same makespans
#: (measured, benchmarks/bench_mapf.py)
SPARSE_ABOVE = 2500


def check_workers(workers: Any) -> int:
    """The number of threads for ``workers`` (scipy's convention: ``-1`` = every CPU).

    Parameters
    ----------
    workers : int
        Positive number of threads, or ``-1`` for every CPU.

    Examples
    --------
    >>> check_workers(2)
    2
    >>> check_workers(0)
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: workers must be a positive integer or -1, got 0
    """
    return as_workers(workers, "workers")


def _run_all(fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int) -> list[Any]:
    """``[fn(job) for job in jobs]``, on ``workers`` threads when there is more than one."""
    if workers <= 1 or len(jobs) <= 1:
        return [fn(job) for job in jobs]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        return list(pool.map(fn, jobs))


class _Searches:
    """BFS fields from the targets on the free-cell graph, each up to its own radius.

    ``exact_t[m, n]`` is the distance from start n to target m where target m's
    search reached it (``inf`` elsewhere) and ``limit[m]`` the radius searched so far (-1:
    not yet); a pair beyond the radius is at least ``max(L1, limit + 1)`` away
    (:meth:`costs`). The searches are :func:`scipy.sparse.csgraph.dijkstra` with
    ``limit`` on one shared graph, in chunks of targets of similar radius, so a
    small radius costs only the cells within it. The fields are kept (as the
    smallest unsigned integers that hold the radius, ``unreached`` = their largest
    value beyond it) when they fit in
    ``FIELD_CACHE_BYTES``: a shortest path of length <= ``limit[m]`` only
    passes cells within that radius, so path allocation can read it off them.

    On maps of more than :data:`WINDOWS_ABOVE` free cells, a search whose square
    window holds less than :data:`WINDOW_FRACTION` of them runs on that window alone
    (:func:`bounded_distance_field`, exact within the radius, see there); the
    fields are then not kept (path allocation searches again, per agent).
    """

    def __init__(self, free: BoolGrid, s: Cells, t: Cells, keep: bool, chunk: int = 64):
        self.free, self.s, self.t = free, s, t
        self.graph = free_graph(free)
        n_free = len(self.graph.cells)
        self.windows = n_free > WINDOWS_ABOVE
        chunk = max(1, min(chunk, CHUNK_BYTES // (8 * max(n_free, 1))))
        self.sn = self.graph.node[s[:, 0], s[:, 1]]
        self.tn = self.graph.node[t[:, 0], t[:, 1]]
        self.whole = float(n_free)  # no distance reaches the number of free cells
        n = len(t)
        self.exact_t = np.full((n, len(s)), np.inf)  # [m, n]: target-major, rows written whole
        self.limit = np.full(n, -1.0)
        self.l1 = l1_cost_matrix(s, t)
        self.chunk = chunk
        self.spent = 0.0  # cells the searches could have visited (a cost measure)
        self.keep = keep
        self.fields: NDArray[np.unsignedinteger] | None = None
        self.unreached = 0

    def restart(self, free: BoolGrid, s: Cells, t: Cells) -> bool:
        """Reuse the kept fields for new starts ``s`` (same ``free`` and ``t``).

        Returns False (and changes nothing) when no fields are kept or the free
        cells or the targets differ.
        """
        if self.fields is None or not (
            np.array_equal(t, self.t) and np.array_equal(free, self.free)
        ):
            return False
        self.s = s
        self.sn = self.graph.node[s[:, 0], s[:, 1]]
        self.l1 = l1_cost_matrix(s, self.t)
        d = self.fields[:, self.sn]
        self.exact_t = np.where(d == self.unreached, np.inf, d.astype(np.float64))
        return True

    def _room(self, lim: float) -> None:
        """Make the kept fields able to hold distances up to ``lim`` (smallest dtype)."""
        need = self.whole if not np.isfinite(lim) else lim
        kind: type[np.unsignedinteger] = (
            np.uint8 if need < 255 else np.uint16 if need < 65535 else np.uint32
        )
        dtype = np.dtype(kind)
        if self.fields is not None and dtype.itemsize <= self.fields.dtype.itemsize:
            return
        n, n_free = len(self.tn), int(self.whole)
        if n * n_free * dtype.itemsize > FIELD_CACHE_BYTES:
            self.keep, self.fields = False, None
            return
        unreached = int(np.iinfo(kind).max)
        if self.fields is None:  # every target is searched in the first round
            self.fields = np.empty((n, n_free), dtype=dtype)
        else:
            old = self.fields
            self.fields = old.astype(dtype)
            self.fields[old == self.unreached] = unreached
        self.unreached = unreached

    def search(
        self, which: NDArray[np.int64], radius: NDArray[np.float64], workers: int = 1
    ) -> None:
        """Search targets ``which`` up to ``radius`` (each; ``>= whole`` means all).

        The chunks on the shared graph run on ``workers`` threads (the searches
        release the GIL; each chunk writes its own rows).
        """
        order = np.argsort(radius, kind="stable")
        which, radius = which[order], radius[order]
        shared: list[tuple[NDArray[np.int64], float]] = []
        for lo in range(0, len(which), self.chunk):
            idx = which[lo : lo + self.chunk]
            lim = float(radius[lo : lo + self.chunk].max())
            lim = np.inf if lim >= self.whole else lim
            if self.windows and (2.0 * lim + 1.0) ** 2 < WINDOW_FRACTION * self.whole:
                self._search_windows(idx, lim)
            else:
                shared.append((idx, lim))
        if not shared:
            return
        if self.keep:
            self._room(max(lim for _, lim in shared))
        work = sum(len(idx) * min(2.0 * lim * (lim + 1.0) + 1.0, self.whole) for idx, lim in shared)
        numpy_bfs = _numpy_searches(work)

        def run(job: tuple[NDArray[np.int64], float]) -> None:
            idx, lim = job
            if numpy_bfs:
                d = self._numpy_fields(idx, lim)
            else:
                from scipy.sparse.csgraph import dijkstra

                d = np.atleast_2d(
                    dijkstra(self.graph.csr, unweighted=True, indices=self.tn[idx], limit=lim)
                )
            self.exact_t[idx] = d[:, self.sn]
            if self.fields is not None:
                np.minimum(d, self.unreached, out=d)  # inf (beyond the radius) -> unreached
                self.fields[idx] = d

        _run_all(run, shared, workers)
        for idx, lim in shared:
            self._searched(idx, lim)

    def _numpy_fields(self, idx: NDArray[np.int64], lim: float) -> NDArray[np.float64]:
        """The rows dijkstra would give (``inf`` beyond ``lim``), by the numpy BFS."""
        from ._numpy_bfs import level_fields

        kind = np.uint16 if min(lim, self.whole) < 65535 else np.uint32
        raw = level_fields(self.graph.nbr, self.tn[idx], lim, kind)
        d = raw.astype(np.float64)
        d[raw == np.iinfo(kind).max] = np.inf
        return d

    def _searched(self, idx: NDArray[np.int64], lim: float) -> None:
        """Record that targets ``idx`` were searched up to ``lim``, and its cost."""
        self.limit[idx] = min(np.floor(lim), self.whole)  # distances are integers
        self.spent += len(idx) * min(2.0 * lim * (lim + 1.0) + 1.0, self.whole)

    def _search_windows(self, idx: NDArray[np.int64], lim: float) -> None:
        self.keep, self.fields = False, None  # windows leave no whole fields to keep
        s = self.s
        for m in idx.tolist():
            field, (r0, c0) = bounded_distance_field(self.free, self.t[m], lim)
            h, w = field.shape
            rr, cc = s[:, 0] - r0, s[:, 1] - c0
            inside = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
            row = np.full(len(s), np.inf)
            row[inside] = field[rr[inside], cc[inside]]
            self.exact_t[m] = row
        self._searched(idx, lim)

    def costs(self, apart: NDArray[np.bool_]) -> NDArray[np.float64]:
        """Exact distances where known, lower bounds elsewhere, ``inf`` across components."""
        exact = self.exact_t.T
        cost = np.maximum(self.l1, self.limit[None, :] + 1.0)
        known = np.isfinite(exact)
        cost[known] = exact[known]
        cost[apart] = np.inf
        return cost

    def exact_pairs(self, perm: NDArray[np.int64]) -> NDArray[np.bool_]:
        n = np.arange(len(perm))
        return np.isfinite(self.exact_t[perm, n]) | (self.limit[perm] >= self.whole)

    def store(self, cache: FieldCache | None) -> None:
        if cache is None:
            return
        cache.searches = self if self.fields is not None else None
        cache.graph, cache.fields, cache.unreached = self.graph, self.fields, self.unreached


def bfs_assignment(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    objective: str = "sum",
    cache: FieldCache | None = None,
    workers: int = 1,
) -> tuple[NDArray[np.int64], Any]:
    """The optimal assignment on BFS distances, searching only as far as needed.

    Every target's BFS (on the free-cell graph, :class:`FreeGraph`) stops at a
    radius ``L_m``; a pair farther than that gets the lower bound
    ``max(L_m + 1, L1 distance)`` instead of its true distance. An assignment that
    is optimal on these costs and uses only exact pairs is optimal for the true
    costs too, since every other assignment costs at least its lower bound.

    * ``objective="sum"`` (min-sum): ``L_m`` starts at 1.25 times the L1 length of
      target m's pair in the L1 assignment, plus 4; while the optimal assignment
      uses inexact pairs, their targets are searched in full (every target, when
      more than 5 % of them miss or the rounds have cost, by a simple cost model,
      as much as one full search per target).
    * ``objective="bottleneck"`` or ``"balanced"``: the least total (or least sum
      of cubes) among the assignments whose longest pair is the shortest possible
      (see :func:`constrained_assignment`). One
      radius ``L`` for all targets: if the bottleneck value ``b`` of the bounded
      costs is at most ``L``, every pair of cost <= ``b`` is exact, so ``b`` is the
      true bottleneck and the assignment on the pairs <= ``b`` is exact as
      well; otherwise the searches repeat with ``L = 1.25 b + 4`` (the bounded
      ``b`` is a lower bound of the true one), and with ``L`` at least doubled
      after a second miss. ``L`` starts at ``1.25 b1 + 4``, with ``b1`` the
      bottleneck value of the L1 distances (a lower bound too). The min-sum
      assignment kept in ``cache.minsum`` (for the sum-of-costs lower bound) is then
      the one of the bounded costs: its total is a lower bound of the true one.

    The targets' fields are kept in ``cache`` (a :class:`FieldCache`) for path
    allocation when they fit in ``FIELD_CACHE_BYTES``; the same cache passed again
    with the same ``free`` and ``target`` (a re-plan from new starts) reuses them: the
    costs are read off the fields and only radii that fall short are searched.
    ``workers`` threads run the searches (and the two assignments of the
    bottleneck objectives) side by side; the result does not depend on it
    (``-1``: every CPU).

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free (passable) cells.
    start : (N, 2) int array
        The agents' cells.
    target : (N, 2) int array
        The target cells.
    objective : {'sum', 'bottleneck', 'balanced'}
        The assignment objective (see :func:`constrained_assignment`).
    cache : FieldCache, optional
        Filled with the distance fields and the lower bounds, for path allocation.
    workers : int
        Threads for the searches (``-1``: every CPU).

    Returns
    -------
    perm : (N,) int array
        Target index of each agent.
    cost : (N, N) array or SparseCosts
        Exact BFS distances where known, lower bounds elsewhere, ``inf`` between
        different components. Good for lower bounds (see :func:`bottleneck_assignment`).
        With more than ``SPARSE_ABOVE`` agents and the ``bottleneck`` or
        ``balanced`` objective, a ``SparseCosts``
        instead (the pairs within the radius searched, memory ``O(N k)``): it reads
        like the matrix (``cost[rows, cols]``) and :func:`assign_targets` and
        :func:`bottleneck_assignment` accept it.

    Examples
    --------
    >>> free = np.ones((3, 3), dtype=bool); free[1, 1] = False
    >>> perm, cost = bfs_assignment(free, np.array([[0, 1], [2, 1]]), np.array([[2, 0], [0, 0]]))
    >>> perm.tolist(), cost[np.arange(2), perm].tolist()
    ([1, 0], [1.0, 1.0])
    >>> perm, cost = bfs_assignment(free, np.array([[0, 1], [2, 1]]), np.array([[2, 0], [0, 0]]),
    ...                             objective="bottleneck")
    >>> perm.tolist(), cost[np.arange(2), perm].tolist()
    ([1, 0], [1.0, 1.0])
    """
    _check_objective(objective)
    workers = check_workers(workers)
    free = np.asarray(free, dtype=bool)
    s = np.asarray(start, dtype=np.int64)
    t = np.asarray(target, dtype=np.int64)
    n = len(s)
    labels = check_components(free, s, t)
    if objective != "sum" and n > SPARSE_ABOVE:
        from ._sparse_assignment import sparse_bfs_assignment

        return sparse_bfs_assignment(
            free, s, t, labels, objective, cache, lambda fn, jobs: _run_all(fn, jobs, workers)
        )
    apart = labels[s[:, 0], s[:, 1]][:, None] != labels[t[:, 0], t[:, 1]][None, :]
    bfs = cache.searches if cache is not None else None
    if not isinstance(bfs, _Searches):
        bfs = None
    reused = bfs is not None and bfs.restart(free, s, t)
    if bfs is None or not reused:
        bfs = _Searches(free, s, t, keep=cache is not None)
    every = np.arange(n)
    minsum_wanted = cache is not None and cache.lower_bounds
    if objective != "sum":
        if reused:  # start from the radius already searched
            b_low, reach = None, float(bfs.limit.min())
        else:
            b_low = bottleneck_assignment(np.where(apart, np.inf, bfs.l1))
            reach = 1.25 * b_low + 4.0
        misses = 0
        while True:
            short = np.flatnonzero(bfs.limit < min(np.floor(reach), bfs.whole))
            bfs.search(short, np.full(len(short), reach), workers)
            cost = bfs.costs(apart)
            b = bottleneck_assignment(cost, lower=b_low)
            if b <= reach or reach >= bfs.whole:
                break
            # after the first miss b (> reach) says how far at least; after more, double
            grown = 2.0 * reach if misses else 0.0
            b_low, reach, misses = b, max(grown, 1.25 * b + 4.0), misses + 1
        jobs = [lambda: _within_bottleneck(cost, b, objective, t, s)]
        if minsum_wanted:  # the min-sum bound, beside it
            jobs.append(lambda: _plain_assignment(cost))
        perm, *minsum = _run_all(lambda job: job(), jobs, workers)
        if cache is not None:
            cache.minsum = minsum[0] if minsum else None
            cache.bottleneck = b
        bfs.store(cache)
        return perm, cost
    radius = np.empty(n, dtype=np.float64)
    if reused:  # start from the radii already searched
        radius[:], todo = bfs.limit, every[:0]
    else:
        perm0 = assign_targets(np.where(apart, np.inf, bfs.l1), t)
        radius[perm0] = 1.25 * bfs.l1[every, perm0] + 4.0
        todo = every
    while True:
        bfs.search(todo, radius[todo], workers)
        cost = bfs.costs(apart)
        perm = assign_targets(cost, t, start=s)
        bad = ~bfs.exact_pairs(perm)
        if not bad.any():
            break
        todo = perm[bad]
        radius[todo] = bfs.whole  # a target matched beyond its radius: search it in full
        # each round also costs an assignment, about as much as one searched cell per
        # pair (measured); when many targets miss (the next rounds would find more) or
        # the rounds have cost one full search per target, search every target in full
        bfs.spent += 1.0 * n * n
        if len(todo) > 0.05 * n or bfs.spent >= n * bfs.whole:
            todo = np.flatnonzero(bfs.limit < bfs.whole)
            radius[todo] = bfs.whole
    if cache is not None:
        cache.minsum, cache.bottleneck = perm, None
    bfs.store(cache)
    return perm, cost


def _is_sparse(cost: Any) -> TypeGuard[SparseCosts]:
    """Is ``cost`` the :class:`~gridform._sparse_assignment.SparseCosts` of the sparse path?"""
    sparse_module = sys.modules.get("gridform._sparse_assignment")  # not imported: cannot be
    return sparse_module is not None and isinstance(cost, sparse_module.SparseCosts)


#: square assignments up to this size run on :func:`gridform._lsap.linear_sum_assignment`
#: (numpy, scipy's algorithm and answer) while ``scipy.optimize`` is not imported yet:
#: importing it takes ~0.13 s, the numpy routine ~11 ms on 100 x 100 and ~40 ms on
#: 200 x 200 (scipy's: under 1 ms; measured)
NUMPY_ASSIGNMENT_MAX = 200


def _linear_sum_assignment(cost: NDArray[np.float64]) -> tuple[NDArray[Any], NDArray[Any]]:
    """``scipy.optimize.linear_sum_assignment`` of a square matrix, the same answer
    without importing scipy.optimize for small matrices (:data:`NUMPY_ASSIGNMENT_MAX`)."""
    n = cost.shape[0]
    if n <= NUMPY_ASSIGNMENT_MAX and "scipy.optimize" not in sys.modules:
        from ._lsap import linear_sum_assignment as numpy_lsa

        return np.arange(n), numpy_lsa(cost)
    from scipy.optimize import linear_sum_assignment

    return linear_sum_assignment(cost)


def _plain_assignment(cost: NDArray[np.float64]) -> NDArray[np.int64]:
    """A min-sum assignment without tie-breaking (for lower bounds)."""
    rows, cols = _linear_sum_assignment(cost)
    perm = np.empty(len(rows), dtype=np.int64)
    perm[rows] = cols
    return perm


def assign_targets(
    cost: NDArray[np.float64] | SparseCosts,
    target: Cells | None = None,
    *,
    start: Cells | None = None,
) -> NDArray[np.int64]:
    """Kuhn–Munkres min-sum assignment: ``perm[n]`` is the target index of agent ``n``.

    Among the assignments of least total distance, one that moves the fewest agents
    is chosen (an agent standing on a target cell keeps it whenever that costs
    nothing), so agents nobody needs to move stay put. When ``start`` is given too,
    the remaining ties go to the least sum of squared Euclidean displacements: a
    translated formation is then matched as a translation (on an open grid every
    matching of a block to a block below-right of it has the same L1 total).

    Parameters
    ----------
    cost : (N, N) array
        Distances, ``inf`` for unreachable pairs.
    target : (N, 2) array, optional
        Target cells, used to name a cell in the error message.
    start : (N, 2) int array, optional
        The agents' cells; breaks the remaining ties by the least sum of squared
        Euclidean displacements.

    Raises
    ------
    InfeasibleTransitionError
        No assignment of finite cost exists (some target cannot be reached).

    Examples
    --------
    >>> assign_targets(np.array([[1.0, 5.0], [2.0, 1.0]])).tolist()
    [0, 1]
    """
    if _is_sparse(cost):  # the pairs of the sparse path: lower-bound costs elsewhere
        return cost.minsum()
    cost = as_cost_matrix(cost, "cost")
    n = cost.shape[0]
    _check_cells_of(target, "target", n)
    _check_cells_of(start, "start", n)
    finite = np.isfinite(cost)

    def _name(m: int) -> str:
        if target is None:
            return f"target {m}"
        return f"target cell ({int(target[m][0])}, {int(target[m][1])})"

    dead = np.flatnonzero(~finite.any(axis=0))
    if len(dead):
        raise InfeasibleTransitionError(f"{_name(int(dead[0]))} cannot be reached by any agent")
    # lexicographic: least total distance first, then fewest agents that move
    # (an agent already on a target cell keeps it when that costs nothing extra)
    moved = (cost > 0).astype(np.float64)
    if start is not None and target is not None:
        a = np.asarray(start, dtype=np.float64)
        b = np.asarray(target, dtype=np.float64)
        # |a - b|^2 = |a|^2 + |b|^2 - 2 a.b, without an (N, N, 2) temporary
        sq = (a * a).sum(axis=1)[:, None] + (b * b).sum(axis=1)[None, :] - 2.0 * (a @ b.T)
        moved *= n * float(sq.max()) + 1.0
        moved += sq
    work = np.where(finite, cost * (n * float(moved.max()) + 1.0) + moved, np.inf)
    # (small matrices: the numpy copy of scipy's algorithm, see _linear_sum_assignment;
    # scipy.sparse.csgraph's LAPJVsp on the finite entries ran over a minute on the
    # within-bottleneck matrix of a 100-agent brc202d instance: measured, not used)
    try:  # inf entries are forbidden pairs for linear_sum_assignment
        rows, cols = _linear_sum_assignment(work)
    except ValueError:  # no assignment avoids them: name a target that loses out
        big = (float(np.where(finite, work, 0.0).max()) + 1.0) * (n + 1)
        rows, cols = _linear_sum_assignment(np.where(finite, work, big))
        bad = ~finite[rows, cols]
        m = int(cols[np.flatnonzero(bad)[0]])
        raise InfeasibleTransitionError(
            f"{_name(m)} cannot be matched: too few agents can reach the targets around it"
        ) from None
    perm = np.empty(n, dtype=np.int64)
    perm[rows] = cols
    return perm


def constrained_assignment(
    cost: NDArray[np.float64],
    target: Cells | None = None,
    *,
    objective: str = "sum",
    start: Cells | None = None,
    cache: FieldCache | None = None,
) -> NDArray[np.int64]:
    """Assignment by ``objective``: ``"sum"``, ``"bottleneck"`` or ``"balanced"``.

    ``"sum"`` is Kuhn–Munkres on the costs (the paper's). ``"bottleneck"`` first finds
    the bottleneck value b (:func:`bottleneck_assignment`) and then the min-sum
    assignment using only pairs of cost <= b: the longest path is as short as it can
    be, and the total as small as it can be given that. ``"balanced"`` keeps the
    same longest path b but minimises the sum of *cubed* costs among the pairs <= b:
    it spreads the lengths, so fewer agents have a path of length b (on crowded maps
    each such agent is a place where one step of waiting lengthens the makespan),
    at the price of a somewhat larger total.

    Parameters
    ----------
    cost : (N, N) float ndarray
        The cost matrix (``inf``: pair not allowed).
    target : (N, 2) int array, optional
        The target cells (for the tie-breaking of :func:`assign_targets`).
    objective : {'sum', 'bottleneck', 'balanced'}
        What to minimise (see above).
    start : (N, 2) int array, optional
        The agents' cells (for the tie-breaking of :func:`assign_targets`).
    cache : FieldCache, optional
        Receives the min-sum assignment and the bottleneck value.

    Examples
    --------
    Min-sum takes the pairs (0, 0) and (1, 1): total 7, longest 7; the bottleneck
    objective takes (0, 1) and (1, 0): total 8, longest 4.

    >>> c = np.array([[0.0, 4.0], [4.0, 7.0]])
    >>> constrained_assignment(c).tolist()
    [0, 1]
    >>> constrained_assignment(c, objective="bottleneck").tolist()
    [1, 0]

    Three agents with b = 3: the bottleneck objective takes lengths (3, 0, 3),
    total 6; the balanced one (1, 2, 3), also total 6, with one agent at b, not two.

    >>> c = np.array([[3.0, 1.0, 3.0], [2.0, 0.0, 4.0], [4.0, 3.0, 3.0]])
    >>> p = constrained_assignment(c, objective="bottleneck"); c[range(3), p].tolist()
    [3.0, 0.0, 3.0]
    >>> p = constrained_assignment(c, objective="balanced"); c[range(3), p].tolist()
    [1.0, 2.0, 3.0]
    """
    _check_objective(objective)
    cost = as_cost_matrix(cost, "cost")
    perm = assign_targets(cost, target, start=start)
    if cache is not None:
        cache.minsum, cache.bottleneck = perm, None
    if objective == "sum":
        return perm
    n = len(perm)
    top = float(cost[np.arange(n), perm].max())
    b = bottleneck_assignment(cost)
    if cache is not None:
        cache.bottleneck = b
    if b >= top and objective == "bottleneck":
        return perm
    return _within_bottleneck(cost, b, objective, target, start)


OBJECTIVES = ("sum", "bottleneck", "balanced")


def _check_cells_of(cells: Any, name: str, n: int) -> None:
    """``cells``, if given, must be ``n`` integer cells (one per row of the costs)."""
    if cells is not None and len(as_int_cells(cells, name)) != n:
        raise InvalidInputError(f"{name} has {len(cells)} cells, the cost matrix has {n} rows")


def _check_objective(objective: str) -> None:
    if objective not in OBJECTIVES:
        raise InvalidInputError(
            f"objective must be 'sum', 'bottleneck' or 'balanced', got {objective!r}"
        )


def _within_bottleneck(
    cost: NDArray[np.float64],
    b: float,
    objective: str,
    target: Cells | None,
    start: Cells | None,
) -> NDArray[np.int64]:
    """The assignment on the pairs of cost <= b: least total, or least sum of cubes."""
    allowed = cost <= b
    weight = cost**3 if objective == "balanced" else cost
    return assign_targets(np.where(allowed, weight, np.inf), target, start=start)


def bottleneck_assignment(
    cost: NDArray[np.float64] | SparseCosts,
    *,
    lower: float | None = None,
) -> float:
    """The bottleneck value ``min over assignments of max cost`` (a makespan lower bound).

    The threshold algorithm with augmenting paths: start at the largest row or
    column minimum (no assignment can do better; or at ``lower`` if that is
    larger, a value known not to exceed the answer) with an empty matching, and
    match the agents one by one along augmenting paths in the graph of pairs with cost <= the
    threshold (a breadth-first search, vectorised over the frontier). When an agent
    has no augmenting path, no perfect matching exists at this threshold (an
    unmatched agent without an augmenting path has none in any larger matching
    either), and the threshold rises to the cheapest pair leaving the agents that
    search reached: no threshold below it changes the search. The last threshold
    is the answer, and the matching is a bottleneck assignment.

    Each search costs at most ``O(N^2)``, and most stop at the first step; there is
    one per agent and one per rise of the threshold. (scipy's
    ``maximum_bipartite_matching`` was tried for the tests of perfection and took
    over a minute on some 2000 x 2000 threshold graphs, exactly at the answer.)

    Parameters
    ----------
    cost : (N, N) float ndarray or sparse costs
        The cost matrix (``inf``: pair not allowed).
    lower : float, optional
        A value known not to exceed the answer, to start the search from.

    Raises
    ------
    InfeasibleTransitionError
        No assignment of finite cost exists.

    Examples
    --------
    >>> bottleneck_assignment(np.array([[1.0, 5.0], [2.0, 9.0]]))
    5.0
    >>> bottleneck_assignment(np.array([[1.0, 5.0], [2.0, 9.0]]), lower=3.0)
    5.0
    >>> bottleneck_assignment(np.array([[1.0, np.inf], [np.inf, np.inf]]))
    Traceback (most recent call last):
    ...
    gridform.exceptions.InfeasibleTransitionError: the targets cannot all be matched to agents
    """
    if _is_sparse(cost):
        return cost.bottleneck()
    cost = as_cost_matrix(cost, "cost")
    if lower is not None and (isinstance(lower, bool) or not isinstance(lower, (int, float))):
        raise InvalidInputError(f"lower must be a number or None, got {lower!r}")
    n = cost.shape[0]
    finite = np.isfinite(cost)
    if not finite.any():
        raise InfeasibleTransitionError("no target can be reached by any agent")
    th: float = max(float(cost.min(axis=1).max()), float(cost.min(axis=0).max()))
    if lower is not None:
        th = max(th, float(lower))
    if not np.isfinite(th):
        raise InfeasibleTransitionError("the targets cannot all be matched to agents")
    small = _small_integers(cost, finite, th)
    work: NDArray[Any] = cost
    if small is not None:  # the same answer, from 2-8x fewer bytes per threshold test
        work, th = small, int(np.ceil(th))
    adj = work <= th
    col_of_row = np.full(n, -1, dtype=np.int64)
    row_of_col = np.full(n, -1, dtype=np.int64)
    for r in range(n):
        direct = np.flatnonzero(adj[r] & (row_of_col < 0))
        if len(direct):  # a free target within the threshold: no search needed
            col_of_row[r], row_of_col[direct[0]] = direct[0], r
            continue
        while True:
            reached = _augment(adj, col_of_row, row_of_col, r)
            if reached is None:
                break
            rows, seen = reached
            # the cheapest pair from a reached row to an unseen column (whole rows are
            # copied: far faster than a 2-D fancy index)
            th = work[rows].min(axis=0)[~seen].min() if not seen.all() else np.inf
            if th == np.inf or (small is not None and th == np.iinfo(small.dtype).max):
                raise InfeasibleTransitionError("the targets cannot all be matched to agents")
            adj = work <= th
    return float(th)


def _small_integers(
    cost: NDArray[np.float64], finite: NDArray[np.bool_], th: float
) -> NDArray[np.unsignedinteger] | None:
    """``cost`` as the smallest unsigned integers, ``inf`` as their largest value, when
    the finite costs are integers in ``[0, 65535)`` and ``th`` is below the largest
    (grid distances); None otherwise."""
    if float(cost.min()) < 0 or not np.array_equal(np.floor(cost), cost):
        return None
    top = float(np.max(cost, where=finite, initial=0.0))
    if top >= 65535 or th > top:
        return None
    kind: type[np.unsignedinteger] = np.uint8 if top < 255 else np.uint16
    return np.where(finite, cost, np.iinfo(kind).max).astype(kind)


def _flip_path(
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


def _augment(
    adj: NDArray[np.bool_],
    col_of_row: NDArray[np.int64],
    row_of_col: NDArray[np.int64],
    r0: int,
) -> tuple[NDArray[np.int64], NDArray[np.bool_]] | None:
    """Augment the matching from free row ``r0`` along a shortest augmenting path.

    Returns None on success (the matching is updated in place), else the rows and
    the columns (mask) the alternating search reached.
    """
    seen = np.zeros(adj.shape[1], dtype=bool)
    via = np.full(adj.shape[1], -1, dtype=np.int64)
    frontier = np.array([r0], dtype=np.int64)
    visited = [frontier]
    while len(frontier):
        cand = adj[frontier] & ~seen
        cols = np.flatnonzero(cand.any(axis=0))
        if not len(cols):
            break
        via[cols] = frontier[np.argmax(cand[:, cols], axis=0)]
        seen[cols] = True
        free = cols[row_of_col[cols] < 0]
        if len(free):
            _flip_path(int(free[0]), via, col_of_row, row_of_col)
            return None
        frontier = row_of_col[cols]
        visited.append(frontier)
    return np.concatenate(visited), seen
