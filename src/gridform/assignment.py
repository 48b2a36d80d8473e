"""Target assignment (Section III-A of the paper).

Pipeline position: *assignment* → paths → balancing → scheduling. The distances
come from :mod:`gridform.graph` (eq. (1), the L1 distance, or BFS on the free
cells), the bounded searches of :func:`bfs_assignment` from :mod:`gridform.searches`.

* :func:`assign_targets` — Kuhn–Munkres (:func:`scipy.optimize.linear_sum_assignment`,
  at every size) minimising the total distance; a target that
  no agent can reach raises :class:`~gridform.exceptions.InfeasibleTransitionError`
  naming the cell.
* :func:`bfs_assignment` — the same assignments on BFS distances without the full
  matrix: one search per target on the free-cell graph, stopped at a radius, with
  lower bounds beyond it and a certificate that the chosen pairs are exact; the
  radii grow until it holds. A :class:`~gridform.searches.FieldCache` carries the
  searches to the paths and to re-plans.
* :func:`constrained_assignment` — the least total (or least sum of cubes) among
  the assignments whose longest pair is the shortest possible.
* :func:`bottleneck_assignment` — the min–max assignment value, the makespan lower
  bound, by the threshold algorithm with augmenting paths (vectorised BFS).

Unreachable pairs have cost ``inf`` in every cost matrix.
"""

from __future__ import annotations

from typing import Any, TypeGuard

import numpy as np
from numpy.typing import NDArray

from ._checks import as_cost_matrix, as_int_cells
from ._scipy_lsa import linear_sum_assignment
from ._sparse_assignment import SparseCosts, flip_path, sparse_bfs_assignment
from ._typing import BoolGrid, Cells
from .exceptions import InfeasibleTransitionError, InvalidInputError
from .graph import check_components
from .limits import DENSE_ASSIGNMENT_SECONDS, check_time
from .searches import FieldCache, TargetSearches, check_workers, run_all

__all__ = [
    "SPARSE_ABOVE",
    "assign_targets",
    "bfs_assignment",
    "bottleneck_assignment",
    "constrained_assignment",
]


#: above this many agents, the bottleneck objectives run on pairs, not N x N matrices
#: (``gridform._sparse_assignment``; memory O(N k), see docs/architecture.md). At
#: 2000 agents the dense path was as fast or faster on brc202d (4.0 s against 4.7-5.8 s)
#: with makespans up to 3 % shorter; at 3000 the sparse one was 2-4x faster, same makespans
#: (measured, benchmarks/bench_mapf.py)
SPARSE_ABOVE = 2500


def bfs_assignment(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    objective: str = "sum",
    reuse: FieldCache | None = None,
    lower_bounds: bool = True,
    cap: float | None = None,
    workers: int = 1,
    path_fields: bool = True,
) -> tuple[NDArray[np.int64], Any, FieldCache]:
    """The optimal assignment on BFS distances, searching only as far as needed.

    Every target's BFS (on the free-cell graph, :class:`~gridform.graph.FreeGraph`) stops at a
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
      assignment returned in ``cache.minsum`` (for the sum-of-costs lower bound) is
      then the one of the bounded costs: its total is a lower bound of the true one.

    The targets' fields come back in a :class:`~gridform.searches.FieldCache` for
    path allocation when they fit in ``FIELD_CACHE_BYTES``; that cache given again
    as ``reuse`` with the same ``free`` and ``target`` (a re-plan from new starts)
    lends its searches: the costs are read off the fields and only radii that fall
    short are searched. ``workers`` threads run the searches (and the two
    assignments of the bottleneck objectives) side by side; the result does not
    depend on it (``-1``: every CPU).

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
    reuse : FieldCache, optional
        The cache of an earlier call with the same ``free`` and ``target``, whose
        searches are reused.
    lower_bounds : bool
        Also compute the min-sum assignment (``cache.minsum``, for the sum-of-costs
        bound; one more assignment with the bottleneck objectives).
    cap : float, optional
        A re-plan that must not be longer than the plan it may replace: on the
        sparse path, pairs costlier than ``cap`` are not read off the reused fields,
        and an assignment whose bottleneck exceeds it raises ``BeyondCap``. The
        assignment is the same as without the cap whenever its bottleneck is
        ``<= cap``.
    workers : int
        Threads for the searches (``-1``: every CPU).
    path_fields : bool
        Keep the fields the paths are read off. False (the caller's paths read none,
        e.g. L1 paths on an open grid): the sparse path does not search them (the
        dense path keeps what its searches left).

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
    cache : FieldCache
        The fields, the lower bounds and the searches (see above).

    Examples
    --------
    >>> free = np.ones((3, 3), dtype=bool); free[1, 1] = False
    >>> s, t = np.array([[0, 1], [2, 1]]), np.array([[2, 0], [0, 0]])
    >>> perm, cost, cache = bfs_assignment(free, s, t)
    >>> perm.tolist(), cost[np.arange(2), perm].tolist(), cache.fields.shape
    ([1, 0], [1.0, 1.0], (2, 8))
    >>> perm, cost, _ = bfs_assignment(free, s, t, objective="bottleneck", reuse=cache)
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
        return sparse_bfs_assignment(
            free,
            s,
            t,
            labels,
            objective,
            reuse,
            lower_bounds,
            cap,
            lambda fn, jobs: run_all(fn, jobs, workers),
            fields=path_fields,
        )
    apart = labels[tuple(s.T)][:, None] != labels[tuple(t.T)][None, :]
    bfs = reuse.searches if reuse is not None else None
    if not isinstance(bfs, TargetSearches):
        bfs = None
    reused = bfs is not None and bfs.restart(free, s, t)
    if bfs is None or not reused:
        bfs = TargetSearches(free, s, t)
    if objective == "sum":
        return _min_sum_rounds(bfs, reused, apart, s, t, workers)
    return _bottleneck_rounds(bfs, reused, apart, s, t, objective, lower_bounds, workers)


def _bottleneck_rounds(
    bfs: TargetSearches,
    reused: bool,
    apart: NDArray[np.bool_],
    s: Cells,
    t: Cells,
    objective: str,
    lower_bounds: bool,
    workers: int,
) -> tuple[NDArray[np.int64], NDArray[np.float64], FieldCache]:
    """:func:`bfs_assignment` for the bottleneck objectives: one radius, grown until
    the bottleneck of the bounded costs is within it (then it is the true one)."""
    if reused:  # start from the radius already searched
        b_low, reach = None, float(bfs.limit.min())
    else:
        b_low = bottleneck_assignment(np.where(apart, np.inf, bfs.l1))
        reach = 1.25 * b_low + 4.0
    misses = 0
    while True:
        short = np.flatnonzero(bfs.limit < min(np.floor(reach), bfs.n_free))
        bfs.search(short, np.full(len(short), reach), workers)
        cost = bfs.costs(apart)
        b = bottleneck_assignment(cost, lower=b_low)
        if b <= reach or reach >= bfs.n_free:
            break
        # after the first miss b (> reach) says how far at least; after more, double
        grown = 2.0 * reach if misses else 0.0
        b_low, reach, misses = b, max(grown, 1.25 * b + 4.0), misses + 1
    jobs = [lambda: _within_bottleneck(cost, b, objective, t, s)]
    if lower_bounds:  # the min-sum bound, beside it
        jobs.append(lambda: _plain_assignment(cost))
    perm, *minsum = run_all(lambda job: job(), jobs, workers, step="the assignment")
    return perm, cost, bfs.result(minsum[0] if minsum else None, b)


def _min_sum_rounds(
    bfs: TargetSearches, reused: bool, apart: NDArray[np.bool_], s: Cells, t: Cells, workers: int
) -> tuple[NDArray[np.int64], NDArray[np.float64], FieldCache]:
    """:func:`bfs_assignment` for ``objective="sum"``: per-target radii; the targets
    matched beyond their radius are searched in full until every pair is exact."""
    n = len(s)
    every = np.arange(n)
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
        radius[todo] = bfs.n_free  # a target matched beyond its radius: search it in full
        # each round also costs an assignment, about as much as one searched cell per
        # pair (measured); when many targets miss (the next rounds would find more) or
        # the rounds have cost one full search per target, search every target in full
        bfs.spent += 1.0 * n * n
        if len(todo) > 0.05 * n or bfs.spent >= n * bfs.n_free:
            todo = np.flatnonzero(bfs.limit < bfs.n_free)
            radius[todo] = bfs.n_free
    return perm, cost, bfs.result(perm, None)


def _is_sparse(cost: Any) -> TypeGuard[SparseCosts]:
    """Is ``cost`` the :class:`~gridform._sparse_assignment.SparseCosts` of the sparse path?"""
    return isinstance(cost, SparseCosts)


def _linear_sum_assignment(cost: NDArray[np.float64]) -> tuple[NDArray[Any], NDArray[Any]]:
    """:func:`scipy.optimize.linear_sum_assignment` of a square matrix, refused up
    front when its estimate cannot end before the deadline (it cannot be interrupted)."""
    n = cost.shape[0]
    check_time(DENSE_ASSIGNMENT_SECONDS * float(n) ** 3, what=f"a dense {n} x {n} assignment")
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
        return "target cell (" + ", ".join(str(int(v)) for v in target[m]) + ")"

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
    # (scipy.sparse.csgraph's LAPJVsp on the finite entries ran over a minute on the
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
    return constrained_with_bounds(as_cost_matrix(cost, "cost"), target, objective, start)[0]


def constrained_with_bounds(
    cost: NDArray[np.float64], target: Cells | None, objective: str, start: Cells | None
) -> tuple[NDArray[np.int64], NDArray[np.int64], float | None]:
    """:func:`constrained_assignment`, with the min-sum assignment and the
    bottleneck value (None for ``"sum"``) found on the way."""
    perm = assign_targets(cost, target, start=start)
    if objective == "sum":
        return perm, perm, None
    n = len(perm)
    top = float(cost[np.arange(n), perm].max())
    b = bottleneck_assignment(cost)
    if b >= top and objective == "bottleneck":
        return perm, perm, b
    return _within_bottleneck(cost, b, objective, target, start), perm, b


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
            flip_path(int(free[0]), via, col_of_row, row_of_col)
            return None
        frontier = row_of_col[cols]
        visited.append(frontier)
    return np.concatenate(visited), seen
