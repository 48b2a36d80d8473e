"""The free cells of a grid as a graph: neighbours, BFS distance fields, components.

Every search of the pipeline runs on this graph: the assignment's distances
(:mod:`gridform.assignment`, :mod:`gridform.searches`), the paths
(:mod:`gridform.paths`) and the exact planner's networks (:mod:`gridform.optimal`).

* :class:`FreeGraph` / :func:`free_graph` — the free cells as nodes (row-major), a
  neighbour table in the fixed order :data:`NEIGHBOURS` and, on first use, a CSR
  adjacency for :mod:`scipy.sparse.csgraph`.
* :func:`bfs_distance_field`, :func:`bounded_distance_field`, :func:`box_distance_field`,
  :func:`bfs_cost_matrix`
  — shortest feasible path lengths (unweighted, i.e. BFS), from the target cells in
  chunks, so memory stays ``O(chunk * free cells)``; ``inf`` where unreachable.
* :func:`free_labels`, :func:`check_components` — the 4-connected components, and the
  exact feasibility condition of a transition (every component holds as many agents
  as targets). The baselines and :func:`gridform.verify.feasible` keep their own
  copies on purpose: they check the planner.

The assignment's searches (:mod:`gridform.searches`) and the components run in
numpy alone (``gridform._numpy_bfs``: its one code path, tested against
:mod:`scipy.sparse.csgraph` on random grids); the single-source fields of
:func:`bfs_distance_field` and :func:`bfs_cost_matrix` run on csgraph.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ._checks import as_bool_grid, as_int_cells
from ._numpy_bfs import component_labels
from ._typing import BoolGrid, Cells
from .exceptions import InfeasibleTransitionError, InvalidInputError

if TYPE_CHECKING:
    from scipy import sparse

__all__ = [
    "NEIGHBOURS",
    "NEIGHBOURS_3D",
    "FreeGraph",
    "bfs_cost_matrix",
    "bfs_distance_field",
    "bounded_distance_field",
    "box_distance_field",
    "check_components",
    "free_graph",
    "free_labels",
    "l1_cost_matrix",
    "neighbours",
]

#: neighbour offsets in the fixed order used everywhere: up, down, left, right
NEIGHBOURS = np.array([(-1, 0), (1, 0), (0, -1), (0, 1)], dtype=np.int64)

#: the 3-D order: a layer down, a layer up, then the 2-D order in the layer (axis by
#: axis, minus before plus, as in 2-D)
NEIGHBOURS_3D = np.array(
    [(-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1)], dtype=np.int64
)


def neighbours(dims: int) -> NDArray[np.int64]:
    """The neighbour offsets of a grid of dimension ``dims`` (2: :data:`NEIGHBOURS`,
    3: :data:`NEIGHBOURS_3D`), in the fixed order of the searches and paths.

    Parameters
    ----------
    dims : {2, 3}
        The grid's dimension.

    Examples
    --------
    >>> neighbours(2).tolist()
    [[-1, 0], [1, 0], [0, -1], [0, 1]]
    >>> len(neighbours(3))
    6
    """
    return NEIGHBOURS if dims == 2 else NEIGHBOURS_3D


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
    if s.shape[1] != t.shape[1]:
        raise InvalidInputError(
            f"start has cells of {s.shape[1]} coordinates, target of {t.shape[1]}"
        )
    out = np.abs(s[:, None, 0] - t[None, :, 0])
    for axis in range(1, s.shape[1]):
        out += np.abs(s[:, None, axis] - t[None, :, axis])
    return out


@dataclass(frozen=True, eq=False)
class FreeGraph:
    """The 4-connected (3-D: 6-connected) graph of the free cells only, with a
    neighbour table.

    Attributes
    ----------
    node : (R, C) or (L, R, C) int ndarray
        Node of each cell, -1 on blocked cells.
    cells : (K, 2) or (K, 3) int ndarray
        Cell of each node (nodes in C order of the cells).
    csr : scipy.sparse.csr_matrix
        The adjacency of the nodes (built on first use: the numpy searches of
        small instances need only ``nbr``).
    nbr : (K, 4) or (K, 6) int ndarray
        The up, down, left, right neighbour of each node (-1 where there is none);
        3-D: the layer below and above, then those four (:func:`neighbours`).
    """

    node: NDArray[np.int64]
    cells: Cells
    nbr: NDArray[np.int64]

    @cached_property
    def csr(self) -> sparse.csr_matrix:
        from scipy import sparse

        n = len(self.cells)
        src = np.repeat(np.arange(n), self.nbr.shape[1])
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
    free = as_bool_grid(free, "free")
    cells = np.argwhere(free).astype(np.int64)
    node = np.full(free.shape, -1, dtype=np.int64)
    node[tuple(cells.T)] = np.arange(len(cells))
    padded = np.pad(node, 1, constant_values=-1)
    at = cells + 1
    offsets = neighbours(free.ndim)
    nbr = np.stack([padded[tuple((at + off).T)] for off in offsets], axis=1)
    return FreeGraph(node=node, cells=cells, nbr=nbr.reshape(len(cells), len(offsets)))


def bfs_distance_field(
    free: BoolGrid, source: Any, graph: FreeGraph | None = None
) -> NDArray[np.float64]:
    """BFS distance from ``source`` to every cell (``inf`` where unreachable or blocked).

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.
    source : (int, int)
        The source cell.
    graph : FreeGraph, optional
        The free-cell graph of ``free`` (:func:`free_graph`), if already built.

    Examples
    --------
    >>> free = np.array([[True, True, True], [True, False, True]])
    >>> bfs_distance_field(free, (1, 0)).tolist()
    [[1.0, 2.0, 3.0], [0.0, inf, 4.0]]
    """
    free = as_bool_grid(free, "free")
    g = free_graph(free) if graph is None else graph
    at = tuple(int(v) for v in source)
    return _on_grid(g, free.shape, _node_fields(g, [g.node[at]])[0])


def _node_fields(g: FreeGraph, nodes: Any, limit: float | None = None) -> NDArray[np.float64]:
    """BFS distances from ``nodes`` (a node -1, a blocked cell, reaches nothing) to every node."""
    from scipy.sparse.csgraph import dijkstra

    nodes = np.asarray(nodes, dtype=np.int64)
    out = np.full((len(nodes), len(g.cells)), np.inf)
    ok = nodes >= 0
    if ok.any():
        lim = np.inf if limit is None else float(limit)
        out[ok] = np.atleast_2d(dijkstra(g.csr, unweighted=True, indices=nodes[ok], limit=lim))
    return out


def _on_grid(
    g: FreeGraph, shape: tuple[int, ...], values: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Node values as an (R, C) image, ``inf`` on blocked cells."""
    out = np.full(shape, np.inf)
    out[tuple(g.cells.T)] = values
    return out


def bounded_distance_field(
    free: BoolGrid, source: Any, radius: float
) -> tuple[NDArray[np.float64], tuple[int, ...]]:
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
    at = [int(v) for v in source]
    k = int(min(radius, sum(free.shape)))
    lo = [max(0, a - k) for a in at]
    hi = [min(n, a + k + 1) for n, a in zip(free.shape, at)]
    return _window_field(free, at, lo, hi, radius), tuple(lo)


def _window_field(
    free: BoolGrid, at: list[int], lo: list[int], hi: list[int], limit: float
) -> NDArray[np.float64]:
    """BFS distances from cell ``at`` up to ``limit`` on the free cells of the window
    ``lo <= cell < hi`` (only paths inside it), as an image of the window."""
    win = np.asarray(free[tuple(slice(a, b) for a, b in zip(lo, hi))], dtype=bool)
    g = free_graph(win)
    d = _node_fields(g, [g.node[tuple(a - o for a, o in zip(at, lo))]], limit=limit)[0]
    return _on_grid(g, win.shape, d)


def box_distance_field(
    free: BoolGrid, source: Any, toward: Any, margin: int
) -> tuple[NDArray[np.float64], tuple[int, ...]] | None:
    """BFS distances from ``source`` on the bounding box of ``source`` and ``toward``
    grown by ``margin``, exact on every shortest path between the two, or None when
    ``toward`` is not within ``L1 + 2 margin`` of ``source``.

    A path between the two cells that leaves the box grown by ``m`` is at least
    ``L1 + 2 (m + 1)`` long, so when the distance found inside the box is at most
    ``L1 + 2 m`` (the search's limit) it is the distance on the whole grid, and every
    shortest path between them, with every cell's distance to ``source`` along it,
    lies in the box. A path allocation can then descend on it as on the whole field:
    the cells one step closer to ``source`` on a shortest path are the same. Where
    obstacles are few the box is much smaller than :func:`bounded_distance_field`'s
    window (in 3-D, its cube of side ``2 radius + 1`` covers most volumes).

    Parameters
    ----------
    free : (R, C) or (L, R, C) bool ndarray
        True on free cells.
    source, toward : tuple of int
        The cells; the field holds the distances to ``source``.
    margin : int
        How far the box reaches past the two cells' bounding box.

    Returns
    -------
    (field, origin) or None
        The distances on the box (``inf`` beyond the limit and on blocked cells) and
        the grid cell of its first corner; None when ``toward`` is farther than the
        limit (or not reachable inside the box).

    Examples
    --------
    >>> free = np.ones((5, 6), dtype=bool); free[1:4, 2] = False
    >>> box_distance_field(free, (2, 0), (2, 4), 1) is None  # the wall is in the way
    True
    >>> field, origin = box_distance_field(free, (2, 0), (2, 4), 2)
    >>> origin, int(field[2 - origin[0], 4 - origin[1]])  # around the wall: L1 + 4
    ((0, 0), 8)
    """
    a = [int(v) for v in source]
    b = [int(v) for v in toward]
    m = int(margin)
    lo = [max(0, min(x, y) - m) for x, y in zip(a, b)]
    hi = [min(n, max(x, y) + m + 1) for n, x, y in zip(free.shape, a, b)]
    limit = float(sum(abs(x - y) for x, y in zip(a, b)) + 2 * m)
    field = _window_field(free, a, lo, hi, limit)
    if not np.isfinite(field[tuple(y - o for y, o in zip(b, lo))]):
        return None
    return field, tuple(lo)


def bfs_cost_matrix(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    graph: FreeGraph | None = None,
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
    graph : FreeGraph, optional
        The free-cell graph of ``free`` (:func:`free_graph`), if already built.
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
    free = as_bool_grid(free, "free")
    s = np.asarray(start, dtype=np.int64)
    t = np.asarray(target, dtype=np.int64)
    g = free_graph(free) if graph is None else graph
    s_node, t_node = g.node[tuple(s.T)], g.node[tuple(t.T)]
    out = np.full((len(s), len(t)), np.inf)
    ok = s_node >= 0
    for lo in range(0, len(t_node), chunk):
        d = _node_fields(g, t_node[lo : lo + chunk], limit)
        out[ok, lo : lo + len(d)] = d[:, s_node[ok]].T
    return out


def free_labels(free: BoolGrid) -> NDArray[np.int64]:
    """Label the 4-connected components of the free cells ``1`` to ``k`` (0 on blocked cells).

    Components are numbered in the order of their first cell (row-major), as
    :func:`scipy.ndimage.label` numbers them; computed by the numpy union-find of
    ``gridform._numpy_bfs`` on :class:`FreeGraph` (the same labels as
    :func:`scipy.sparse.csgraph.connected_components`, tested; ``scipy.ndimage``
    alone takes about 0.2 s to import).

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.

    Examples
    --------
    >>> free_labels(np.array([[True, False, True], [True, False, False]])).tolist()
    [[1, 0, 2], [1, 0, 0]]
    """
    free = as_bool_grid(free, "free")
    out = np.zeros(free.shape, dtype=np.int64)
    if not free.any():
        return out
    g = free_graph(free)
    # a component's root is its first node (row-major): its rank is its label
    _, inverse = np.unique(component_labels(g.nbr), return_inverse=True)
    out[tuple(g.cells.T)] = inverse.ravel() + 1
    return out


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
    ls = labels[tuple(start.T)]
    lt = labels[tuple(target.T)]
    n_lab = int(labels.max()) + 1
    cs = np.bincount(ls, minlength=n_lab)
    ct = np.bincount(lt, minlength=n_lab)
    short = np.flatnonzero(ct > cs)
    if len(short):
        lab = int(short[0])
        m = int(np.flatnonzero(lt == lab)[0])
        cell = "(" + ", ".join(str(int(v)) for v in target[m]) + ")"
        if cs[lab] == 0:
            raise InfeasibleTransitionError(f"target cell {cell} cannot be reached by any agent")
        raise InfeasibleTransitionError(
            f"target cell {cell} cannot be matched: its region holds {ct[lab]} target "
            f"cells but only {cs[lab]} agents"
        )
    return labels.astype(np.int64)
