"""Certified bottleneck and min-sum assignments on a graph, without all the pairs.

The kernels of the large-``N`` assignment (issue 26) of
:func:`gridform._sparse_assignment.sparse_bfs_assignment`. They work on the
free-cell graph's node indices, its CSR adjacency and its neighbour table
(:class:`gridform.graph.FreeGraph`), never on cell offsets, and on a *candidate*
set of ``(agent, target, distance)`` pairs with exact distances that grows only
where a certificate asks for a pair:

* :func:`nearest_sources` — one multi-source search (scipy's Dijkstra,
  ``min_only``; on an open box a k-d tree by L1): the nearest source of every node
  asked for, and its distance.
* :func:`certified_bottleneck` — the bottleneck value. A threshold ``th`` is
  *feasible* when the candidate pairs ``<= th`` hold a perfect matching
  (a max flow, OR-Tools); it is
  *proven infeasible* by a Hall set: the agents ``X`` that alternating paths reach
  from the unmatched agents in the candidate graph, whose targets within ``th`` on
  the *whole graph* (one multi-source search from ``X``) are all among the matched
  targets ``Y`` those paths reach (``|Y| < |X|``). A target outside ``Y`` within
  ``th`` is a missing pair: it is added and the test repeats. The same search gives
  the next threshold worth testing (the nearest target outside ``Y``). Thresholds
  are galloped up from a lower bound and bisected.
* :func:`certified_within` — the least ``sum w(d)`` (``w`` nondecreasing: the
  distance, or its cube, times ``n + 1``, plus one per moved agent) among the
  assignments on pairs ``<= b``, by column generation: OR-Tools' assignment on
  the candidates, its dual prices by Bellman–Ford on the candidates, and pricing
  of *every* pair ``<= b`` by one max-plus dilation of the agents' prices over
  the graph, ``b`` levels (``U(x, d) = max{u_i : dist(i, x) <= d}``): a pair
  with negative reduced cost exists iff some target sees ``U(t_j, d) > w(d) - v_j``,
  and the first such level is the pair's exact distance. No violation left: the
  assignment is optimal among all pairs ``<= b``.

This module is private: :mod:`gridform.assignment` is its public face.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import InfeasibleTransitionError, SolverError
from .graph import FreeGraph
from .limits import check_expired, deadline_now

__all__ = [
    "ORTOOLS_WEIGHT_LIMIT",
    "Pairs",
    "assignment_weights",
    "certified_bottleneck",
    "certified_within",
    "dual_prices",
    "max_matching",
    "min_weight_matching",
    "nearest_sources",
    "price_pairs",
]

_NEG = np.iinfo(np.int64).min // 4  # "no agent" in the dilation (far below any price)


@dataclass(frozen=True, eq=False)
class Pairs:
    """Candidate ``(agent, target, distance)`` pairs, each distance exact."""

    rows: NDArray[np.int64]
    cols: NDArray[np.int64]
    dist: NDArray[np.int64]

    def plus(self, r: Any, c: Any, d: Any) -> Pairs:
        """These pairs and the given ones, without repeats."""
        rows = np.concatenate([self.rows, np.asarray(r, np.int64)])
        cols = np.concatenate([self.cols, np.asarray(c, np.int64)])
        dist = np.concatenate([self.dist, np.asarray(d, np.int64)])
        key = rows * (int(cols.max(initial=0)) + 1) + cols
        _, first = np.unique(key, return_index=True)
        return Pairs(rows[first], cols[first], dist[first])

    def dist_of(self, r: NDArray[np.int64], c: NDArray[np.int64]) -> NDArray[np.int64]:
        """The distances of the given pairs, each one of these (unchecked)."""
        n = int(max(self.cols.max(initial=0), c.max(initial=0))) + 1
        key = self.rows * n + self.cols
        order = np.argsort(key, kind="stable")
        return self.dist[order[np.searchsorted(key[order], r * n + c)]]

    def within(self, th: float) -> Pairs:
        keep = self.dist <= th
        return Pairs(self.rows[keep], self.cols[keep], self.dist[keep])


def nearest_sources(
    g: FreeGraph,
    sources: NDArray[np.int64],
    limit: float = np.inf,
    at: NDArray[np.int64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The distance of each node of ``at`` (default: every node) to the nearest of
    the source nodes, and which source (its index in ``sources``; -1 and ``inf``
    where none is within ``limit``).

    On the free-cell graph of a grid with no blocked cell (an open box) the
    distance is the L1 distance: a k-d tree of the sources' cells
    (:class:`scipy.spatial.cKDTree`, ``p=1``) answers at ``at`` alone, without a
    search of the whole graph (6-50x faster on a 64^3 box than the search, which
    visits every node within ``limit``: measured). Elsewhere one multi-source
    Dijkstra (scipy's, ``min_only``). Among equally near sources either may be
    named.

    Examples
    --------
    >>> from gridform.graph import free_graph
    >>> g = free_graph(np.ones((1, 5), dtype=bool))
    >>> d, k = nearest_sources(g, np.array([0, 3]))
    >>> d.tolist(), k.tolist()
    ([0.0, 1.0, 1.0, 0.0, 1.0], [0, 0, 1, 1, 1])
    >>> blocked_middle = np.array([[True, True, False, True, True]])
    >>> d, k = nearest_sources(free_graph(blocked_middle), np.array([0]), at=np.array([1, 3]))
    >>> d.tolist(), k.tolist()
    ([1.0, inf], [0, -1])
    """
    k = len(g.cells)
    where = np.arange(k, dtype=np.int64) if at is None else np.asarray(at, dtype=np.int64)
    if len(sources) == 0:
        return np.full(len(where), np.inf), np.full(len(where), -1, dtype=np.int64)
    if k == g.node.size:  # an open box: L1 distances
        return _nearest_l1(g.cells[sources], g.cells[where], limit)
    from scipy.sparse.csgraph import dijkstra  # lazy: scipy's graph routines load slowly

    dist, _, src = dijkstra(
        g.csr,
        unweighted=True,
        indices=np.asarray(sources, dtype=np.int64),
        limit=float(limit),
        min_only=True,
        return_predecessors=True,
    )
    index = np.full(k, -1, dtype=np.int64)
    index[sources] = np.arange(len(sources))
    src = src[where]
    return dist[where], np.where(src >= 0, index[np.maximum(src, 0)], -1)


def _nearest_l1(
    sources: NDArray[np.int64], cells: NDArray[np.int64], limit: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """:func:`nearest_sources` on an open box: the nearest source cell of each cell by L1."""
    from scipy.spatial import cKDTree  # lazy: only the large assignment uses it

    # distances are integers: the bound limit + 0.5 keeps those equal to the limit
    bound = float(limit) + 0.5 if np.isfinite(limit) else np.inf
    dist, which = cKDTree(sources).query(cells, k=1, p=1, distance_upper_bound=bound)
    found = np.isfinite(dist)
    return np.where(found, dist, np.inf), np.where(found, which, -1).astype(np.int64)


def max_matching(p: Pairs, n: int, start: NDArray[np.int64] | None = None) -> NDArray[np.int64]:
    """A maximum matching of the pairs: the target of each agent, -1 if unmatched.

    OR-Tools' max flow (push-relabel) from a source through the agents and the
    targets to a sink. (scipy's ``maximum_bipartite_matching`` ran 107 s on one
    threshold graph of 10,000 agents, 420,000 pairs, Paris_1_256: measured.)

    ``start``, a matching (the target of each agent, -1: none; its pairs not among
    ``p`` are dropped), is grown instead of starting empty: the flow runs on its
    residual graph (its pairs reversed, the source feeding only the agents it leaves
    unmatched, the sink taking only its unmatched targets), so the flow needed is
    only the augmenting paths missing, and the pairs the flow crosses change sides.

    Examples
    --------
    >>> p = Pairs(np.array([0, 0, 1]), np.array([0, 1, 0]), np.array([1, 1, 1]))
    >>> max_matching(p, 2).tolist() in ([0, -1], [1, 0])
    True
    >>> max_matching(p, 2, start=np.array([0, -1])).tolist()
    [1, 0]
    """
    from ortools.graph.python import max_flow  # lazy: OR-Tools loads slowly

    on = np.zeros(len(p.rows), dtype=bool) if start is None else start[p.rows] == p.cols
    free_row, free_col = np.ones(n, dtype=bool), np.ones(n, dtype=bool)
    free_row[p.rows[on]], free_col[p.cols[on]] = False, False
    rows, cols = np.flatnonzero(free_row), np.flatnonzero(free_col)
    src, sink = 2 * n, 2 * n + 1
    tails = np.concatenate([np.full(len(rows), src), np.where(on, n + p.cols, p.rows), n + cols])
    heads = np.concatenate([rows, np.where(on, p.rows, n + p.cols), np.full(len(cols), sink)])
    flow = max_flow.SimpleMaxFlow()
    arcs = flow.add_arcs_with_capacity(
        tails.astype(np.int32), heads.astype(np.int32), np.ones(len(tails), dtype=np.int64)
    )
    if flow.solve(src, sink) != flow.OPTIMAL:
        raise SolverError("OR-Tools' max flow did not solve the matching")
    crossed = np.asarray(flow.flows(np.asarray(arcs)[len(rows) : len(rows) + len(p.rows)])) > 0
    used = on != crossed  # a start pair stays unless crossed back; a new one is taken
    col_of_row = np.full(n, -1, dtype=np.int64)
    col_of_row[p.rows[used]] = p.cols[used]
    return col_of_row


def _layers(
    g: FreeGraph,
    s_nodes: NDArray[np.int64],
    t_nodes: NDArray[np.int64],
    col_of_row: NDArray[np.int64],
    th: int,
) -> tuple[Pairs, NDArray[np.int64], NDArray[np.bool_]]:
    """The alternating search on the *whole* graph at threshold ``th``, one
    multi-source search per layer.

    Layer 0 is the unmatched agents; every target within ``th`` of a layer (one
    search from its agents, truncated at ``th``) not reached before is reached
    from its nearest agent there, an exact pair; the next layer is the agents
    matched to the matched targets just reached, until a layer reaches an
    unmatched target (the shortest augmenting paths) or no new target. Returns
    those pairs (one per target reached), ``via`` (each target's agent, -1: not
    reached) and the agents reached (``X``). When no unmatched target is reached,
    the targets reached are every target within ``th`` of ``X``, all matched to
    agents of ``X``: ``X`` is a Hall set.
    """
    n = len(s_nodes)
    row_of_col = np.full(n, -1, dtype=np.int64)
    ok = col_of_row >= 0
    row_of_col[col_of_row[ok]] = np.flatnonzero(ok)
    via = np.full(n, -1, dtype=np.int64)
    reach = np.zeros(n, dtype=np.int64)
    agents = np.zeros(n, dtype=bool)
    frontier = np.flatnonzero(~ok)
    while len(frontier):
        agents[frontier] = True
        open_t = np.flatnonzero(via < 0)  # the targets not reached yet
        dt, which = nearest_sources(g, s_nodes[frontier], limit=th, at=t_nodes[open_t])
        near = dt <= th
        new = open_t[near]
        via[new] = frontier[which[near]]
        reach[new] = dt[near].astype(np.int64)
        nxt = row_of_col[new]
        if (nxt < 0).any():  # augmenting paths: the shortest ones are enough
            break
        frontier = nxt
    got = np.flatnonzero(via >= 0)
    return Pairs(via[got], got, reach[got]), via, agents


def _augment(via: NDArray[np.int64], col_of_row: NDArray[np.int64]) -> NDArray[np.int64]:
    """The matching after flipping, greedily, vertex-disjoint augmenting paths of
    the search tree ``via`` (:func:`_layers`) to the unmatched targets it reached."""
    n = len(via)
    match = col_of_row.copy()
    row_of_col = np.full(n, -1, dtype=np.int64)
    ok = match >= 0
    row_of_col[match[ok]] = np.flatnonzero(ok)
    used = np.zeros(n, dtype=bool)
    for j in np.flatnonzero((via >= 0) & (row_of_col < 0)).tolist():
        path: list[tuple[int, int]] = []
        c = j
        while True:  # back up the tree: target c <- agent via[c] <- its target
            r = int(via[c])
            if used[r]:
                path = []
                break
            path.append((r, c))
            c = int(match[r])
            if c < 0:
                break
        for r, c in path:
            used[r] = True
            match[r] = c
    return match


def _hall_next(
    g: FreeGraph,
    s_nodes: NDArray[np.int64],
    t_nodes: NDArray[np.int64],
    agents: NDArray[np.bool_],
    reached: NDArray[np.bool_],
) -> tuple[Pairs, float]:
    """The nearest agent of the Hall set ``agents`` of each target it does not reach
    within the threshold (exact pairs), and the least of those distances: the next
    threshold worth testing (inf: none reachable)."""
    xs, ys = np.flatnonzero(agents), np.flatnonzero(~reached)
    dt, which = nearest_sources(g, s_nodes[xs], at=t_nodes[ys])
    hit = np.isfinite(dt)
    found = Pairs(xs[which[hit]], ys[hit], dt[hit].astype(np.int64))
    return found, float(dt.min()) if hit.any() else np.inf


def _test(
    g: FreeGraph,
    s_nodes: NDArray[np.int64],
    t_nodes: NDArray[np.int64],
    pairs: Pairs,
    th: int,
    complete: int,
    start: NDArray[np.int64] | None = None,
) -> tuple[Pairs, NDArray[np.int64] | None, float, NDArray[np.int64]]:
    """Is threshold ``th`` feasible? Returns the pairs (with any added), the perfect
    matching (None if infeasible), when infeasible the next threshold worth
    testing (a proven lower bound of the bottleneck; inf: no perfect matching), and
    the largest matching found (for the next test's ``start``, see
    :func:`max_matching`). ``pairs`` holds every pair of distance ``<= complete``.

    From a maximum matching of the candidates ``<= th``, rounds of the alternating
    search on the whole graph (:func:`_layers`) each add a pair per target reached
    and flip disjoint augmenting paths (:func:`_augment`), until the matching is
    perfect or the search reaches no unmatched target (a Hall set).
    """
    n = len(s_nodes)
    deadline = deadline_now()
    col_of_row = max_matching(pairs.within(th), n, start)
    new: list[Pairs] = []  # merged when they outnumber the pairs (a merge sorts them all)
    while True:
        check_expired(deadline, what="the bottleneck assignment")
        if (col_of_row >= 0).all():
            return _merged(pairs, new), col_of_row, float(th), col_of_row
        if th <= complete:  # every pair <= th is known: no perfect matching exists
            return _merged(pairs, new), None, float(th + 1), col_of_row
        found, via, agents = _layers(g, s_nodes, t_nodes, col_of_row, th)
        new.append(found)
        if sum(len(p.rows) for p in new) > max(len(pairs.rows), 4 * n):  # amortised
            pairs, new = _merged(pairs, new), []
        taken = np.zeros(n, dtype=bool)
        taken[col_of_row[col_of_row >= 0]] = True
        if not ((via >= 0) & ~taken).any():  # a Hall set: nothing within th leaves Y
            more, nxt = _hall_next(g, s_nodes, t_nodes, agents, via >= 0)
            return _merged(pairs, [*new, more]), None, nxt, col_of_row
        col_of_row = _augment(via, col_of_row)


def _merged(pairs: Pairs, more: list[Pairs]) -> Pairs:
    """``pairs`` and every one of ``more``, without repeats."""
    if not more:
        return pairs
    return pairs.plus(
        np.concatenate([p.rows for p in more]),
        np.concatenate([p.cols for p in more]),
        np.concatenate([p.dist for p in more]),
    )


def certified_bottleneck(
    g: FreeGraph,
    s_nodes: NDArray[np.int64],
    t_nodes: NDArray[np.int64],
    pairs: Pairs,
    lower: int,
    cap: float | None = None,
    complete: int = -1,
    upper: int | None = None,
) -> tuple[int, NDArray[np.int64], Pairs]:
    """The bottleneck value ``b`` (proven: a perfect matching on pairs ``<= b``, and a
    Hall set at the largest threshold tested below it, or ``b == lower``), a perfect
    matching on pairs ``<= b`` and the candidate pairs, grown.

    ``lower`` must not exceed the bottleneck (e.g. the farthest nearest-target
    distance); ``pairs`` must hold every pair of distance ``<= complete`` (thresholds
    up to it need no search). With ``cap``, returns as soon as ``cap`` is proven
    infeasible, with ``b > cap`` and an empty matching. ``upper``, a threshold
    whose candidate pairs are known to hold a perfect matching, skips the gallop.

    Examples
    --------
    >>> from gridform.graph import free_graph
    >>> g = free_graph(np.ones((1, 6), dtype=bool))
    >>> e = Pairs(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64))
    >>> b, match, _ = certified_bottleneck(g, np.array([0, 1]), np.array([4, 5]), e, 0)
    >>> b, sorted(match.tolist())
    (4, [0, 1])
    """
    lo, th, step = int(lower), int(lower), 0
    found: tuple[int, NDArray[np.int64]] | None = None
    last = None  # the largest matching of the last test: each test grows it
    if upper is not None and lo < upper and (cap is None or upper <= cap):
        pairs, m, _, last = _test(g, s_nodes, t_nodes, pairs, int(upper), complete)
        found = None if m is None else (int(upper), m)
    while found is None:  # gallop up from the lower bound
        if cap is not None and th > cap:
            th = int(cap)
            if lo > cap:
                return lo, np.zeros(0, dtype=np.int64), pairs
        pairs, match, nxt, last = _test(g, s_nodes, t_nodes, pairs, th, complete, last)
        if match is not None:
            found = (th, match)
            break
        if not np.isfinite(nxt):
            raise InfeasibleTransitionError("the targets cannot all be matched to agents")
        lo = max(th + 1, int(nxt))
        if cap is not None and lo > cap:
            return lo, np.zeros(0, dtype=np.int64), pairs
        th, step = lo + step, max(1, 2 * step)
    hi, match = found
    while lo < hi:  # bisect between the proven lower bound and the feasible threshold
        mid = (lo + hi) // 2
        pairs, m, nxt, last = _test(g, s_nodes, t_nodes, pairs, mid, complete, last)
        if m is not None:
            hi, match = mid, m
        else:
            lo = max(mid + 1, int(min(nxt, hi)))
    return hi, match, pairs


#: OR-Tools' cost-scaling assignment refuses (``POSSIBLE_OVERFLOW``) weights whose
#: largest magnitude times about ``n**2`` reaches ``(2**63 - 1) / 3`` (measured with
#: ``n`` = 10^3, 10^4 and 10^5 agents: the limit is that product every time)
ORTOOLS_WEIGHT_LIMIT = (2**63 - 1) // 3


def assignment_weights(d: NDArray[np.int64], n: int, objective: str, b: int) -> NDArray[np.int64]:
    """The integer weights of the assignment within the bottleneck ``b``: the
    objective (the distance, or its cube for ``"balanced"``) first, then one per
    agent that moves. When the tie term would take the weight of ``b`` past what
    OR-Tools can scale (:data:`ORTOOLS_WEIGHT_LIMIT`; e.g. 100,000 agents with a
    bottleneck of 15 or more under ``"balanced"``), the objective alone: still
    optimal, without the preference for fewer agents that move.

    Parameters
    ----------
    d : (K,) int64 array
        Distances of pairs, each ``<= b``.
    n : int
        The number of agents.
    objective : {"balanced", "bottleneck"}
        Sum of cubes, or sum of distances.
    b : int
        The bottleneck (the largest distance any pair may have).

    Examples
    --------
    >>> assignment_weights(np.array([0, 2]), 3, "balanced", 2).tolist()
    [0, 33]
    >>> assignment_weights(np.array([0, 20]), 100_000, "balanced", 20).tolist()
    [0, 8000]
    """
    g = d**3 if objective == "balanced" else d
    top = int(b) ** 3 if objective == "balanced" else int(b)
    if (top * (n + 1) + 1) * (n + 1) ** 2 < ORTOOLS_WEIGHT_LIMIT:
        return g * (n + 1) + (d > 0)
    return g


def min_weight_matching(p: Pairs, n: int, w: NDArray[np.int64]) -> NDArray[np.int64]:
    """A min-weight perfect matching of the pairs (integer weights ``w``):
    ``perm[agent] = target``.

    OR-Tools' cost-scaling assignment (a core dependency: 0.6 s on 10,000 agents on
    Paris_1_256). The alternatives on numpy and scipy were measured and are not used:
    :func:`scipy.optimize.linear_sum_assignment` on the dense matrix of the pairs
    needs ``N x N`` memory and time again (den520d, 10,000 agents: 1 GiB, 4x slower
    in all); scipy's sparse LAPJVsp, ``min_weight_full_bipartite_matching``, ran over
    three minutes on the Paris instance (``docs/benchmarks.md``, "Backends").

    Raises
    ------
    SolverError
        OR-Tools refuses the weights (``POSSIBLE_OVERFLOW``; :func:`assignment_weights`
        keeps below it).
    InfeasibleTransitionError
        The pairs hold no perfect matching (the callers pass pairs that do).
    """
    from ortools.graph.python import linear_sum_assignment as ort  # lazy: OR-Tools loads slowly

    solver = ort.SimpleLinearSumAssignment()
    solver.add_arcs_with_cost(p.rows, p.cols, np.asarray(w, dtype=np.int64))
    status = solver.solve()
    if status == solver.POSSIBLE_OVERFLOW:
        raise SolverError("the assignment's weights overflow OR-Tools' integer costs")
    if status != solver.OPTIMAL:
        raise InfeasibleTransitionError("the targets cannot all be matched to agents")
    return np.array([solver.right_mate(k) for k in range(n)], dtype=np.int64)


def dual_prices(
    p: Pairs, w: NDArray[np.int64], perm: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Dual prices ``(u, v)`` of an optimal assignment ``perm`` on the pairs:
    ``u_i + v_j <= w_ij`` on every pair, with equality on the assigned ones.

    ``v`` is the shortest-path distance in the graph of arcs ``perm[i] -> j`` of
    length ``w_ij - w_{i, perm[i]}`` from a source joined to every target at 0
    (Bellman–Ford, vectorised: no negative cycle, since ``perm`` is optimal).

    Examples
    --------
    >>> p = Pairs(np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1]), np.array([1, 2, 2, 5]))
    >>> u, v = dual_prices(p, p.dist, np.array([1, 0]))
    >>> bool(np.all(u[p.rows] + v[p.cols] <= p.dist)), int(u.sum() + v.sum())
    (True, 4)
    """
    n = len(perm)
    own = np.full(n, 0, dtype=np.int64)
    mine = p.cols == perm[p.rows]
    own[p.rows[mine]] = w[mine]
    order = np.argsort(p.cols, kind="stable")
    cols, tail, arc = p.cols[order], perm[p.rows[order]], (w - own[p.rows])[order]
    starts = np.flatnonzero(np.r_[True, cols[1:] != cols[:-1]])
    heads = cols[starts]
    v = np.zeros(n, dtype=np.int64)
    for _ in range(n + 1):
        best = np.minimum.reduceat(v[tail] + arc, starts)
        better = best < v[heads]
        if not better.any():
            return own - v[perm], v
        v[heads[better]] = best[better]
    raise SolverError("the assignment's dual prices do not converge: it is not optimal")


def price_pairs(
    g: FreeGraph,
    s_nodes: NDArray[np.int64],
    t_nodes: NDArray[np.int64],
    u: NDArray[np.int64],
    v: NDArray[np.int64],
    weight: Any,
    b: int,
) -> Pairs:
    """The pairs ``(i, j)`` of distance ``d <= b`` with ``weight(d) < u_i + v_j``: for
    each target, the first distance at which one exists and the agent there.

    A max-plus dilation of the prices ``u`` over the grid (``b`` levels of
    :func:`scipy.ndimage.maximum_filter` with the face neighbours, blocked cells
    reset after each); ``weight`` must be nondecreasing. Empty: ``u, v`` are
    feasible for every pair ``<= b``.

    Each agent's key is its rank by price, then by the lower index, so the largest
    key within ``d`` of a cell names one agent of the largest price there, and a
    cell's agent changes only when one of a larger key comes within reach, exactly
    ``d`` away: the distance of each pair found is exact.
    """
    from scipy import ndimage  # lazy: only the large assignment prices pairs

    n = len(s_nodes)
    order = np.lexsort((-np.arange(n), u))  # by price, then the lower index last
    key = np.empty(n, dtype=np.int64)
    key[order] = np.arange(n)
    blocked = g.node < 0
    walls = bool(blocked.any())
    cross = ndimage.generate_binary_structure(g.node.ndim, 1)
    vol = np.full(g.node.shape, -1, dtype=np.int64)
    vol[tuple(g.cells[s_nodes].T)] = key
    spare = np.empty_like(vol)
    t_cells = tuple(g.cells[t_nodes].T)
    top = int(u.max(initial=_NEG))
    last = np.full(len(t_nodes), -1, dtype=np.int64)  # the agent of each target's last pair
    rows: list[NDArray[np.int64]] = []
    cols: list[NDArray[np.int64]] = []
    dist: list[NDArray[np.int64]] = []
    for d in range(b + 1):
        if d:
            ndimage.maximum_filter(vol, footprint=cross, output=spare, mode="constant", cval=-1)
            vol, spare = spare, vol
            if walls:  # no path runs through a blocked cell
                vol[blocked] = -1
        kt = vol[t_cells]
        at = np.where(kt >= 0, order[np.maximum(kt, 0)], -1)
        val = np.where(kt >= 0, u[np.maximum(at, 0)], _NEG)
        room = int(weight(np.array([d], dtype=np.int64))[0]) - v
        # a new maximising agent is exactly d away (a larger key)
        bad = np.flatnonzero((val > room) & (at != last))
        if len(bad):
            rows.append(at[bad])
            cols.append(bad)
            dist.append(np.full(len(bad), d, dtype=np.int64))
            last[bad] = at[bad]
        if top <= int(room.min(initial=np.iinfo(np.int64).max)):
            break  # no price can exceed what any target allows from here on
    if not rows:
        z = np.zeros(0, dtype=np.int64)
        return Pairs(z, z, z)
    return Pairs(np.concatenate(rows), np.concatenate(cols), np.concatenate(dist))


def certified_within(
    g: FreeGraph,
    s_nodes: NDArray[np.int64],
    t_nodes: NDArray[np.int64],
    pairs: Pairs,
    b: int,
    objective: str,
) -> tuple[NDArray[np.int64], Pairs, int]:
    """The assignment of least ``sum w(d)`` among *all* pairs of distance ``<= b``
    (``w`` of :func:`assignment_weights`), by column generation from the candidate pairs
    (which must hold a perfect matching within ``b``). Returns it, the pairs
    (grown) and the number of pricing rounds.

    Examples
    --------
    >>> from gridform.graph import free_graph
    >>> g = free_graph(np.ones((1, 4), dtype=bool))
    >>> p = Pairs(np.array([0, 1]), np.array([1, 0]), np.array([3, 1]))
    >>> s, t = np.array([0, 1]), np.array([2, 3])
    >>> perm, _, rounds = certified_within(g, s, t, p, 3, "balanced")  # 2^3 + 2^3 < 3^3 + 1
    >>> perm.tolist(), rounds
    ([0, 1], 3)
    """
    n = len(s_nodes)
    pairs = pairs.within(b)
    deadline = deadline_now()
    rounds = 0
    weigh = partial(assignment_weights, n=n, objective=objective, b=b)
    while True:
        rounds += 1
        w = weigh(pairs.dist)
        perm = min_weight_matching(pairs, n, w)
        u, v = dual_prices(pairs, w, perm)
        extra = price_pairs(g, s_nodes, t_nodes, u, v, weigh, b)
        if not len(extra.rows):
            return perm, pairs, rounds
        check_expired(deadline, what="the assignment within the bottleneck")
        # and every agent's violated targets (the same dilation, of the targets' prices)
        back = price_pairs(g, t_nodes, s_nodes, v, u, weigh, b)
        pairs = _merged(pairs, [extra, Pairs(back.cols, back.rows, back.dist)])


def far_first_matching(
    g: FreeGraph, s_nodes: NDArray[np.int64], t_nodes: NDArray[np.int64]
) -> Pairs:
    """A perfect matching (exact pairs) by matching the farthest agents first.

    Each round, one multi-source search from the unmatched targets gives every
    unmatched agent its nearest one; each of those targets goes to the farthest
    agent that has it nearest (ties: the lowest index). On two blocks apart this
    is the translation-like matching (the back of the group to the front of the
    targets), whose largest pair is near the bottleneck: an upper start for
    :func:`certified_bottleneck`.
    """
    n = len(s_nodes)
    col_of_row = np.full(n, -1, dtype=np.int64)
    dist_of_row = np.zeros(n, dtype=np.int64)
    free_t = np.ones(n, dtype=bool)
    while (col_of_row < 0).any():
        rows, cols = np.flatnonzero(col_of_row < 0), np.flatnonzero(free_t)
        d, k = nearest_sources(g, t_nodes[cols], at=s_nodes[rows])
        if (k < 0).any():
            raise InfeasibleTransitionError("the targets cannot all be matched to agents")
        order = np.lexsort((rows, -d, k))  # by target, then farthest agent first
        _, first = np.unique(k[order], return_index=True)
        pick = order[first]
        col_of_row[rows[pick]] = cols[k[pick]]
        dist_of_row[rows[pick]] = d[pick].astype(np.int64)
        free_t[cols[k[pick]]] = False
    return Pairs(np.arange(n, dtype=np.int64), col_of_row, dist_of_row)
