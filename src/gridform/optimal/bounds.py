"""A lower bound of the makespan from how often a cell can be visited (a static flow).

In a plan of makespan ``T`` an agent can be on cell ``v`` only at the steps
``ds(v) .. T - dg(v)`` (``ds``, ``dg``: the BFS distance from the nearest start and
to the nearest target), ``L(v) = T - ds(v) - dg(v) + 1`` steps. Distinct agents
visit ``v`` at disjoint steps, so at most ``L(v)`` of them with following; under
the paper's rule a cell is entered only if it was free the step before, so two
visits are at least one free step apart and at most ``floor((L(v) + 1) / 2)``
agents visit ``v``. The walks of any plan therefore carry a flow of value N on the
grid's static graph from the starts to the targets in which cell ``v`` carries at
most that many agents. When the maximum flow is less, makespan ``T`` is
impossible.

**Packed blocks under the rule** (:func:`holds`): a cell becomes free only when its
agent moves into a cell that was free the step before, so the free cells spread at
most one cell a step from those free at the start: an agent whose start is
``h(v)`` cells from the nearest cell that is no start stays on ``v`` for the first
``h(v)`` steps at least. Its visit then takes ``h(v)`` of the ``L(v)`` steps, and the
cell passes at most ``floor((L(v) - h(v)) / 2) + 1`` agents (``h = 1`` gives the
count above). The rule is the same backwards in time (no cell is left and
entered in one step), so a target ``h(v)`` cells inside the target set holds its
last agent for the last ``h(v)`` steps. Cells that are both a start and a target
keep ``h = 1``. With following a whole column moves at once: no such delay.

The bound sees the throughput of narrow passages — a door passes one agent a
step with following and one every second step under the rule — which the
bottleneck distance cannot see: on the formation-like blocks of
``benchmarks/bench_quality.py`` it proves that the pipeline's plans on
room-64-64-8 are optimal under the rule (229 and 375 steps, where the
relaxations gave 166 and 181), and with the packed blocks it raised the bound of
random-32-32-20 with 256 agents from 70 to 80 (the best plan known: 81). It costs
one max flow on the grid (not the time-expanded network) per tried makespan.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._typing import BoolGrid, Cells
from ..graph import FreeGraph, free_graph
from ..limits import Deadline
from .flow import ortools_max_flow
from .network import cell_distances

__all__ = ["holds", "static_flow", "visit_bound", "visit_bounds"]


def holds(g: FreeGraph, start, target) -> NDArray[np.float64]:
    """``h(v)``: the steps an agent surely holds cell ``v`` under the rule (module doc).

    For a start that is no target, its BFS distance to the nearest free cell that
    is no start; for a target that is no start, to the nearest that is no target;
    1 elsewhere (``inf`` where no such cell can be reached).

    Parameters
    ----------
    g : FreeGraph
        The free cells.
    start, target : (N,) int arrays
        Start and target nodes.

    Examples
    --------
    Three agents packed at the left end of a corridor: the leftmost cannot move
    before the two in front of it have (it holds its cell for three steps).

    >>> g = free_graph(np.ones((1, 6), bool))
    >>> holds(g, np.array([0, 1, 2]), np.array([3, 4, 5])).tolist()
    [3.0, 2.0, 1.0, 1.0, 2.0, 3.0]
    """
    V = len(g.cells)
    h = np.ones(V)
    is_s, is_t = np.zeros(V, bool), np.zeros(V, bool)
    is_s[start], is_t[target] = True, True
    for inside, other in ((is_s & ~is_t, is_s), (is_t & ~is_s, is_t)):
        if inside.any():
            d = cell_distances(g, np.flatnonzero(~other)) if (~other).any() else np.full(V, np.inf)
            h[inside] = d[inside]
    return h


def static_flow(g: FreeGraph, s, tg, span, T: int, following: bool, edges: bool = True,
                 hold: NDArray[np.float64] | None = None, solver: str = "dinic"):  # fmt: skip
    """The static flow of makespan ``T`` (module doc).

    Parameters
    ----------
    g : FreeGraph
        The free cells.
    s, tg : (N,) int arrays
        Start and target nodes.
    span : (V,) float array
        Each cell's distance from the nearest start plus to the nearest target.
    T : int
        The makespan whose capacities the cells get.
    following : bool
        The capacities of following (else those of the paper's rule).
    edges : bool
        Also return the flow on each grid edge.
    hold : (V,) float array, optional
        :func:`holds`, for the rule (None: 1 everywhere).
    solver : {"dinic", "ortools"}
        Whose flow the edges are read from (see Notes).

    Returns
    -------
    value : int
        The flow's value (``N`` when ``T`` is not refuted).
    edge : (V, k) int64 array or None
        With ``edges``, the flow on each grid edge in the order of ``g.nbr`` (agents
        ``u -> v``).

    Notes
    -----
    The value alone (every test of a makespan) is OR-Tools' push-relabel
    (:func:`~gridform.optimal.flow.ortools_max_flow`): on the 1024 x 1024 map of
    100,000 agents it took 15.9 s where scipy's Dinic took 74.4 s
    (``benchmarks/bench_static_flow.py``); a max flow's value is unique. The flow on
    the edges, which :func:`gridform.optimal.routed.route_mask` turns into routes, is
    scipy's Dinic: push-relabel returns another max flow whose routes made worse
    routed plans (room-64-64-8 blocks of 64 agents under the rule: 162 steps against
    156, ``docs/benchmarks.md``, "The static flows on OR-Tools").
    """
    n, V = len(s), len(g.cells)
    steps = T - span + 1
    if hold is None:
        hold = np.ones(V)
    cap = steps if following else np.floor((steps - hold) / 2) + 1
    cap = np.clip(np.nan_to_num(cap, nan=0.0, neginf=0.0), 0, n).astype(np.int32)
    u = np.repeat(np.arange(V), g.nbr.shape[1])
    v = g.nbr.ravel()
    has = v >= 0
    source, sink = 2 * V, 2 * V + 1
    # cell v is split into 2v (in) -> 2v + 1 (out) of capacity cap[v]; every edge
    # joins its own pair of nodes
    rows = np.concatenate([2 * np.arange(V), 2 * u[has] + 1, np.full(n, source), 2 * tg + 1])
    cols = np.concatenate([2 * np.arange(V) + 1, 2 * v[has], 2 * s, np.full(n, sink)])
    vals = np.concatenate([cap, np.full(int(has.sum()), n), np.ones(2 * n)]).astype(np.int32)
    moves = slice(V, V + int(has.sum()))  # the grid's edges among all
    if edges and solver == "dinic":
        value, moved = _dinic_flow(rows, cols, vals, 2 * V + 2, moves)
    else:
        read = moves if edges else None
        value, moved = ortools_max_flow(rows, cols, vals.astype(np.int64), 2 * V + 2, read)
    if moved is None:
        return int(value), None
    edge = np.zeros(len(v), dtype=np.int64)
    edge[has] = moved
    return int(value), np.maximum(edge, 0).reshape(g.nbr.shape)


def _dinic_flow(rows, cols, vals, size: int, read: slice):
    """scipy's Dinic from node ``size - 2`` to ``size - 1``: its value and the flow on
    ``edges[read]`` (each of them joins its own pair of nodes)."""
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import maximum_flow

    graph = csr_array((vals, (rows, cols)), shape=(size, size))
    graph.sum_duplicates()
    res = maximum_flow(graph, size - 2, size - 1, method="dinic")
    moved = np.asarray(res.flow.tocsr()[rows[read], cols[read]]).ravel()
    return int(res.flow_value), moved.astype(np.int64)


#: the OR-Tools flows of the least makespan each search found feasible, by
#: ``(T, following)`` (:func:`visit_bounds`' ``flows``): the flow on each grid edge
StaticFlows = dict[tuple[int, bool], NDArray[np.int64]]


def _feasible(g: FreeGraph, s, tg, span, T: int, following: bool, hold=None,
              flows: StaticFlows | None = None) -> bool:  # fmt: skip
    """Whether the static flow of makespan ``T`` carries every agent (module doc);
    with ``flows``, the flow of the least feasible ``T`` is kept there."""
    value, edge = static_flow(g, s, tg, span, T, following, edges=flows is not None,
                              hold=hold, solver="ortools")  # fmt: skip
    if value < len(s) or flows is None or edge is None:
        return value >= len(s)
    if all(k[0] > T for k in flows if k[1] == following):
        for key in [k for k in flows if k[1] == following]:
            del flows[key]
        flows[(T, following)] = edge
    return True


def visit_bound(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    following: bool,
    lower: int = 0,
    upper: int | None = None,
) -> int:
    """The least makespan ``T >= lower`` that the visit-count flow does not refute.

    Parameters
    ----------
    free : (R, C) bool
        Passable cells.
    start, target : (N, 2) int
        Start cells and the target set (agents are interchangeable).
    following : bool
        The semantics: False is the paper's rule (a cell is entered only if it
        was free the step before).
    lower : int
        A makespan known to be impossible plus one (e.g. the bottleneck
        distance); the search starts there.
    upper : int, optional
        A makespan known to be possible (e.g. a plan's): the answer is at most
        ``upper``. Without it, the search gallops upwards from ``lower``.

    Returns
    -------
    int
        A lower bound of every plan's makespan under those semantics.

    Examples
    --------
    Two agents in a corridor each move one cell to the right. With following one
    step can suffice; under the paper's rule the middle cell would have to hold
    both agents within two steps, one step apart:

    >>> free = np.ones((1, 3), bool)
    >>> start, target = np.array([[0, 0], [0, 1]]), np.array([[0, 1], [0, 2]])
    >>> visit_bound(free, start, target, following=True)
    1
    >>> visit_bound(free, start, target, following=False)
    2
    """
    return visit_bounds(free, start, target, lower=lower, upper=upper, rule=not following)[-1]


def visit_bounds(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    lower: int = 0,
    upper: int | None = None,
    rule: bool = True,
    deadline: Deadline | None = None,
    flows: StaticFlows | None = None,
) -> tuple[int, ...]:
    """:func:`visit_bound` with following, then (``rule``) under the paper's rule.

    One graph and one pair of searches serve both; the rule's search starts at the
    following bound, which it can only exceed (its capacities are smaller). Each
    search refutes makespans from below, so when ``deadline`` passes it stops and
    returns the least makespan not refuted yet: a weaker bound, still a true one.

    Parameters
    ----------
    free, start, target, lower, upper
        As for :func:`visit_bound`.
    rule : bool
        Also the bound of the paper's rule.
    deadline : Deadline, optional
        Stop the searches when it passes (see above).
    flows : dict, optional
        Filled with the OR-Tools flow of the least makespan each search found
        feasible (``StaticFlows``: by ``(T, following)``, the flow on each grid edge;
        ``auto`` screens the routed flow with it).

    Returns
    -------
    tuple of int
        ``(following,)`` or ``(following, rule)``.

    Examples
    --------
    >>> free = np.ones((1, 3), bool)
    >>> visit_bounds(free, np.array([[0, 0], [0, 1]]), np.array([[0, 1], [0, 2]]))
    (1, 2)
    """
    g = free_graph(free)
    s = g.node[tuple(start.T)].astype(np.int64)
    tg = g.node[tuple(target.T)].astype(np.int64)
    if np.array_equal(np.sort(s), np.sort(tg)):
        return (max(lower, 0),) * (2 if rule else 1)
    span = cell_distances(g, s) + cell_distances(g, tg)
    stop = deadline if deadline is not None else _NO_DEADLINE
    found = [_search(g, s, tg, span, True, lower, upper, stop=stop, flows=flows)]
    if rule:
        hold = holds(g, s, tg)
        found.append(_search(g, s, tg, span, False, found[0], upper, hold, stop, flows))
    return tuple(found)


#: the deadline that never passes (the searches' default)
_NO_DEADLINE = Deadline(None)


def _search(g: FreeGraph, s, tg, span, following: bool, lower: int, upper: int | None,
            hold=None, stop: Deadline = _NO_DEADLINE,
            flows: StaticFlows | None = None) -> int:  # fmt: skip
    """The least ``T >= lower`` the static flow does not refute (gallop, then bisect);
    every makespan below ``lo`` is refuted, so ``lo`` is a bound when ``stop`` passes."""
    lo = max(int(lower), 1)
    if upper is None:  # gallop: lo, lo + 1, lo + 3, ... until one is not refuted
        step, ceiling = 1, len(g.cells) * len(s) + 1  # no solvable instance needs more
        while not _feasible(g, s, tg, span, lo + step - 1, following, hold, flows):
            lo, step = lo + step, 2 * step
            if lo > ceiling or stop.expired():
                return lo
        hi = lo + step - 1
    else:
        hi = max(int(upper), lo)
    while lo < hi and not stop.expired():
        mid = (lo + hi) // 2
        ok = _feasible(g, s, tg, span, mid, following, hold, flows)
        lo, hi = (lo, mid) if ok else (mid + 1, hi)
    return lo
