"""Path allocation and path balancing (Section III-A of the paper).

Pipeline position: assignment → *paths* → *balancing* → scheduling.

Tie-breaking (deterministic, documented): an L1 path moves along the rows first
(vertically, towards the target's row), then along the columns. In 3-D
:func:`l1_path` moves along the layers first; :func:`allocate_paths` on an open
3-D grid climbs each agent to its own *transfer layer* first (the fraction
:func:`transfer_fractions` of its way along the layers), moves along the rows and
columns there, and then along the rest of the layers. A BFS path is
read from the BFS distance field of its target by a greedy descent that, at each
cell, takes the first neighbour one step closer in the order **up, down, left,
right**. On an open grid both give the same path (a differential test pins this).
With ``spread=True`` (:func:`allocate_paths`) a BFS path takes instead the closer
neighbour the fewest path steps have used so far (ties: the agent's own rotation of
that order), which spreads the traffic over parallel passages; the paths stay
shortest.

Path balancing (:func:`balance_paths`): the paper says "if agent n crosses any
cell assigned to agent m and has a longer total path, their goal points are
swapped". Taken literally (``mode="literal"``) the rule undoes itself: after the
swap, m's path is the longer one and crosses n's new goal, so the next sweep swaps
back, forever (a test shows it). What the rule is for is the deadlock of an agent
that reaches its goal and sits on it before another agent has passed through.
So ``mode="paper"`` swaps when n reaches m's goal cell *later along its path*
than m does (index of the cell on n's path > index of the goal on m's path),
which settles in one exchange per pair. Since the goal of m lies on a shortest
path of n, the swap is done by exchanging the *tails* of the two paths at that
cell: n stops at the shared cell
and m continues along n's old tail. Both paths stay shortest and the total length
is unchanged. ``mode="safe"`` also balances at start cells: if agent m's path
passes through the start cell of agent n (who sits there at k = 0) and m's
remaining path beyond that cell is longer than n's whole path, their tails are
exchanged there, so the agent in front always carries the longer remainder, which
is what the LBFS dispatching then serves first. Both loops stop when nothing
changes, or after ``max_swaps`` exchanges (default ``4 N``), so they always
terminate.

Bad input: the public functions check their arguments once
(:class:`~gridform.exceptions.InvalidInputError` and its subclasses, naming the
argument and the value) and call private kernels that trust them; a target that
cannot be reached is an :class:`~gridform.exceptions.InfeasibleTransitionError`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._checks import as_bool, as_choice, as_int, as_int_cells, as_real_array, short_repr
from ._typing import BoolGrid, Cells
from .exceptions import (
    InfeasibleTransitionError,
    InvalidFormationError,
    InvalidInputError,
    InvalidObstaclesError,
)
from .graph import box_distance_field, neighbours
from .limits import check_expired, deadline_now
from .searches import FieldCache

__all__ = [
    "allocate_paths",
    "balance_paths",
    "bfs_path",
    "l1_path",
    "remove_loops",
    "transfer_fractions",
    "transfer_layers",
]


def _cell(c: Any) -> str:
    return "(" + ", ".join(str(int(v)) for v in c) + ")"


def _key(c: Cells) -> tuple[int, ...]:
    """A cell (a row of int64) as a tuple of Python ints, a dictionary key."""
    return tuple(c.tolist())


def _as_cell(value: Any, name: str, dims: int = 2) -> Cells:
    """One cell ``(row, col)`` of two integers (3-D: ``(layer, row, col)``), as an int64
    array."""
    arr = as_real_array(value, name)
    exact = arr.dtype.kind in "iu" or (
        arr.dtype.kind == "f" and bool(np.all(np.isfinite(arr) & (arr == np.round(arr))))
    )
    if arr.shape != (dims,) or not exact or np.abs(arr).max() >= 2**62:
        what = "(row, col) of two" if dims == 2 else "(layer, row, col) of three"
        raise InvalidInputError(f"{name} must be a cell {what} integers, got {short_repr(value)}")
    return arr.astype(np.int64)


def _as_free(free: Any) -> BoolGrid:
    """The passable-cell mask: a non-empty 2-D (or 3-D) matrix of bools (or 0/1)."""
    arr = as_real_array(free, "free", error=InvalidObstaclesError)
    if arr.ndim not in (2, 3) or arr.size == 0:
        raise InvalidObstaclesError(
            f"free must be a non-empty (R, C) matrix (True = passable), got shape {arr.shape}"
        )
    if arr.dtype != np.bool_:
        bad = (arr != 0) & (arr != 1)
        if bad.any():
            at = np.argwhere(bad)[0]
            raise InvalidObstaclesError(
                f"free must be binary (0/1), got {arr[tuple(at)].item()!r} at {_cell(at)}"
            )
    return arr.astype(bool, copy=False)


def _check_on_free(cells: Cells, name: str, free: BoolGrid, *, single: bool = False) -> None:
    """Every cell inside the grid and free; the message names ``name[k]`` and the cell."""
    if cells.shape[1] != free.ndim:
        raise InvalidFormationError(
            f"{name} has cells of {cells.shape[1]} coordinates on a {free.ndim}-D grid"
        )
    off = ((cells < 0) | (cells >= np.asarray(free.shape))).any(axis=1)
    if off.any():
        k = int(np.flatnonzero(off)[0])
        label = name if single else f"{name}[{k}]"
        grid = "x".join(str(v) for v in free.shape)
        raise InvalidFormationError(f"{label} {_cell(cells[k])} is off the {grid} grid")
    blocked = ~free[tuple(cells.T)]
    if blocked.any():
        k = int(np.flatnonzero(blocked)[0])
        label = name if single else f"{name}[{k}]"
        raise InvalidFormationError(f"{label} {_cell(cells[k])} is not a free cell")


def _check_walk(cells: Cells, name: str, *, waits: bool) -> None:
    """Consecutive cells 4-neighbours (or, with ``waits``, also equal)."""
    step = np.abs(np.diff(cells, axis=0)).sum(axis=1)
    bad = (step > 1) | (step == 0) if not waits else step > 1
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        what = "4-neighbour moves and waits" if waits else "4-neighbour moves"
        raise InvalidInputError(
            f"{name} is not a walk of {what}: {_cell(cells[i])} to {_cell(cells[i + 1])} "
            f"at index {i}"
        )


def l1_path(a: Cells, b: Cells) -> Cells:
    """The shortest L1 path from ``a`` to ``b``: rows first, then columns (3-D: layers,
    then rows, then columns).

    Parameters
    ----------
    a, b : (2,) or (3,) int array
        The first and the last cell.

    Examples
    --------
    >>> l1_path(np.array([0, 0]), np.array([1, 2])).tolist()
    [[0, 0], [1, 0], [1, 1], [1, 2]]
    >>> l1_path(np.array([0, 0, 0]), np.array([1, 0, 1])).tolist()
    [[0, 0, 0], [1, 0, 0], [1, 0, 1]]
    """
    dims = 3 if np.shape(a) == (3,) else 2  # the dimension of the first cell
    return _l1_path(_as_cell(a, "a", dims), _as_cell(b, "b", dims))


#: the golden ratio's fraction: agent ``k``'s transfer layer on an open 3-D grid is at
#: the fraction ``k * TRANSFER_STEP mod 1`` of its climb (:func:`transfer_fractions`)
TRANSFER_STEP = (5**0.5 - 1) / 2


def transfer_fractions(n: int) -> NDArray[np.float64]:
    """Where the ``n`` agents of an open 3-D grid make their horizontal moves: agent
    ``k`` at the fraction ``k * TRANSFER_STEP mod 1`` of its way along the layers.

    The golden ratio's sequence spreads any run of consecutive agents over the
    layers (no two of ``m`` consecutive ones closer than about ``1 / m``), so the
    horizontal moves of a block lifted to another height cross the climbing
    columns at many layers instead of all in the target's layers, where they
    queue (``docs/benchmarks.md``, "Three dimensions"). Agent 0 climbs all the
    way first (fraction 1), as :func:`l1_path` and :func:`bfs_path` do.

    Parameters
    ----------
    n : int
        The number of agents.

    Examples
    --------
    >>> transfer_fractions(4).round(3).tolist()
    [1.0, 0.382, 0.764, 0.146]
    """
    return np.asarray(1.0 - (np.arange(n) * TRANSFER_STEP) % 1.0, dtype=np.float64)


def transfer_layers(start: Cells, target: Cells) -> NDArray[np.int64]:
    """Each agent's transfer layer (3-D): the layer at the fraction
    :func:`transfer_fractions` of its way from its start's layer to its target's.

    Parameters
    ----------
    start, target : (N, 3) int array
        Each agent's start and target cell, ``(layer, row, col)``.

    Returns
    -------
    (N,) int64 array
        The layer on which agent ``k`` makes its row and column moves.

    Examples
    --------
    >>> transfer_layers(np.array([[0, 0, 0], [0, 1, 1]]), np.array([[4, 0, 0], [10, 1, 1]]))
    array([4, 4])
    """
    f = transfer_fractions(len(start))
    return (start[:, 0] + np.round(f * (target[:, 0] - start[:, 0]))).astype(np.int64)


def _l1_path(a: Cells, b: Cells, transfer: float = 1.0) -> Cells:
    """The L1 path of :func:`l1_path`; 3-D: along the layers to the *transfer layer*
    at the fraction ``transfer`` of the way (1: all the way, layers first), then
    rows, columns, and the rest of the layers."""
    if len(a) == 2:
        (r0, c0), (r1, c1) = (int(v) for v in a), (int(v) for v in b)
        dr = 1 if r1 >= r0 else -1
        dc = 1 if c1 >= c0 else -1
        rows = [(r, c0) for r in range(r0, r1 + dr, dr)]
        cols = [(r1, c) for c in range(c0 + dc, c1 + dc, dc)]
        return np.array(rows + cols, dtype=np.int64).reshape(-1, 2)
    cur = [int(v) for v in a]
    out = [tuple(cur)]
    goals = [int(v) for v in b]
    via = cur[0] + int(round(transfer * (goals[0] - cur[0])))
    legs = [(0, via)] + [(axis, goals[axis]) for axis in range(1, len(goals))] + [(0, goals[0])]
    for axis, goal in legs:  # axis by axis (transfer 1: as the BFS descent)
        step = 1 if goal >= cur[axis] else -1
        while cur[axis] != goal:
            cur[axis] += step
            out.append(tuple(cur))
    return np.array(out, dtype=np.int64).reshape(-1, len(a))


def descend(
    dist: np.ndarray,
    a: Cells,
    load: np.ndarray | None = None,
    turn: int = 0,
    via: int | None = None,
) -> Cells:
    """Greedy descent on ``dist`` from ``a``: the first neighbour one step closer (up,
    down, left, right; 3-D: :func:`gridform.graph.neighbours`), or with ``load`` (same
    shape) the least loaded of them (ties: that order rotated by ``turn``). 3-D with
    ``via`` (a transfer layer, :func:`transfer_layers`): on that layer the moves along
    rows and columns come first, elsewhere the moves along the layers."""
    shape = dist.shape
    cur = tuple(int(v) for v in a)
    out = [cur]
    d = dist[cur]
    offsets = neighbours(dist.ndim)
    order = np.roll(offsets, -(turn % len(offsets)), axis=0) if load is not None else offsets
    steps = [tuple(int(v) for v in off) for off in order]
    flat = steps[2:] + steps[:2]  # 3-D: rows and columns first
    while d > 0:
        best = None
        for off in flat if via is not None and load is None and cur[0] == via else steps:
            nxt = tuple(c + o for c, o in zip(cur, off))
            if all(0 <= v < n for v, n in zip(nxt, shape)) and dist[nxt] == d - 1:
                if load is None:
                    best = nxt
                    break
                if best is None or load[nxt] < load[best]:
                    best = nxt
        assert best is not None
        cur = best
        out.append(cur)
        d -= 1
    return np.array(out, dtype=np.int64)


def _descend_fields(
    cache: FieldCache,
    starts: Cells,
    tidx: NDArray[np.int64],
    spread: bool = False,
    via: NDArray[np.int64] | None = None,
) -> list[Cells]:
    """Greedy descent on cached fields, vectorised over agents: the first neighbour one
    step closer (up, down, left, right), or with ``spread`` the one the fewest path
    steps have used so far (all agents step together; among equally used ones, agent
    k tries the four directions in that order rotated by ``k mod 4``). 3-D: ``via``
    as for :func:`descend`."""
    fg = cache.graph
    fields = cache.fields
    assert fg is not None and fields is not None
    cur = fg.node[tuple(starts.T)].copy()
    d = fields[tidx, cur].astype(np.int64)
    if (d == cache.unreached).any():
        k = int(np.flatnonzero(d == cache.unreached)[0])
        raise InfeasibleTransitionError(
            f"the target of the agent at {_cell(starts[k])} cannot be reached from it"
        )
    steps = [cur.copy()]
    length = d.copy()
    big = np.iinfo(np.int64).max
    load = turn = None
    layer_of = fg.cells[:, 0] if via is not None and not spread else None
    if spread:
        load = np.bincount(cur, minlength=len(fg.cells)).astype(np.float64)
        # ties between equally used cells: agent k's order of the directions is rotated
        # by k mod 4 (3-D: mod 6), so agents side by side do not all make the same
        # choice at once
        k4 = fg.nbr.shape[1]
        turn = ((np.arange(k4)[None, :] - (np.arange(len(cur)) % k4)[:, None]) % k4) / (2.0 * k4)
    while (d > 0).any():
        act = np.flatnonzero(d > 0)
        nb = fg.nbr[cur[act]]  # (k, 4) (3-D: (k, 6))
        nd = np.where(nb >= 0, fields[tidx[act, None], np.maximum(nb, 0)].astype(np.int64), big)
        closer = nd == (d[act] - 1)[:, None]
        if layer_of is not None and via is not None:  # 3-D: on the transfer layer,
            flat = layer_of[cur[act]] == via[act]  # rows and columns first
            first = np.argmax(np.where(flat[:, None], np.roll(closer, -2, axis=1), closer), axis=1)
            pick = np.where(flat, (first + 2) % closer.shape[1], first)
        elif load is None or turn is None:
            pick = np.argmax(closer, axis=1)
        else:
            used = load[np.maximum(nb, 0)] + turn[act]
            pick = np.argmin(np.where(closer, used, np.inf), axis=1)
        cur[act] = nb[np.arange(len(act)), pick]
        d[act] -= 1
        if load is not None:
            np.add.at(load, cur[act], 1.0)
        steps.append(cur.copy())
    walk = np.stack(steps, axis=1)  # (N, max_len + 1) node indices
    return [fg.cells[walk[k, : length[k] + 1]] for k in range(len(starts))]


def bfs_path(free: BoolGrid, a: Cells, b: Cells) -> Cells:
    """A shortest feasible path from ``a`` to ``b`` on the free cells (BFS).

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.
    a, b : (2,) int array
        The first and the last cell (both free).

    Raises
    ------
    InvalidInputError
        ``free`` is not a 2-D binary matrix (:class:`InvalidObstaclesError`), ``a``
        or ``b`` is not a cell, off the grid or blocked (:class:`InvalidFormationError`).
    InfeasibleTransitionError
        ``b`` cannot be reached from ``a``.

    Examples
    --------
    >>> free = np.ones((3, 3), dtype=bool); free[1, 1] = False
    >>> bfs_path(free, np.array([0, 1]), np.array([2, 1])).tolist()
    [[0, 1], [0, 0], [1, 0], [2, 0], [2, 1]]
    >>> bfs_path(free, np.array([0, 1]), np.array([1, 1]))
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidFormationError: b (1, 1) is not a free cell
    """
    grid = _as_free(free)
    s, t = _as_cell(a, "a", grid.ndim)[None], _as_cell(b, "b", grid.ndim)[None]
    _check_on_free(s, "a", grid, single=True)
    _check_on_free(t, "b", grid, single=True)
    try:
        return _allocate(s, t, grid, None, None, False)[0]
    except InfeasibleTransitionError:
        raise InfeasibleTransitionError(
            f"b {_cell(t[0])} cannot be reached from a {_cell(s[0])}"
        ) from None


def allocate_paths(
    start: Cells,
    targets: Cells,
    free: BoolGrid | None = None,
    *,
    cache: FieldCache | None = None,
    target_index: NDArray[np.int64] | None = None,
    spread: bool = False,
) -> list[Cells]:
    """Shortest path of each agent from ``start[n]`` to its assigned ``targets[n]``.

    L1 paths when ``free`` is None (open grid), BFS paths otherwise. With a filled
    ``cache`` from :func:`gridform.assignment.bfs_assignment` and ``target_index``
    (the index of each agent's target in the cached fields), the paths are read
    from the kept fields (same tie-breaking), all agents at once.

    ``spread=True`` (BFS paths only) spreads the traffic over the shortest paths:
    where several neighbours are one step closer, a path takes the one that the
    fewest steps of the paths so far have used (ties: up, down, left, right, that
    order rotated by the agent's rank among the moving agents mod 4). On kept
    fields all agents descend together, step by step; otherwise one agent after
    the other, in index order. The paths stay shortest; crowded maps with
    parallel corridors get shorter schedules (``docs/benchmarks.md``).

    Parameters
    ----------
    start : (N, 2) int array
        The agents' cells.
    targets : (N, 2) int array
        Each agent's assigned target.
    free : (R, C) bool ndarray, optional
        True on free cells; None: an open grid (L1 paths).
    cache : FieldCache, optional
        Distance fields kept by :func:`gridform.assignment.bfs_assignment`.
    target_index : ndarray of int, optional
        Index of each agent's target in the cached fields.
    spread : bool
        Spread the traffic over the shortest paths (see above).

    Raises
    ------
    InvalidInputError
        ``start``/``targets`` not ``(N, 2)`` integer arrays of the same length, off
        the grid or on blocked cells (:class:`InvalidFormationError`), ``free`` not
        a 2-D binary matrix (:class:`InvalidObstaclesError`), a bad ``spread`` or
        ``target_index``.
    InfeasibleTransitionError
        A target cannot be reached from its agent's start.

    Examples
    --------
    >>> [p.tolist() for p in allocate_paths(np.array([[0, 0]]), np.array([[0, 1]]))]
    [[[0, 0], [0, 1]]]
    >>> allocate_paths([[0, 0]], [[0, 1], [1, 1]])
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidFormationError: targets has 2 agents, start has 1
    """
    s, t = as_int_cells(start, "start"), as_int_cells(targets, "targets")
    if len(t) != len(s):
        raise InvalidFormationError(f"targets has {len(t)} agents, start has {len(s)}")
    spread = as_bool(spread, "spread")
    if free is None:
        if s.shape[1] == 3:  # horizontal moves spread over the layers
            return [_l1_path(a, b, f) for a, b, f in zip(s, t, transfer_fractions(len(s)))]
        # (3-D BFS paths prefer the same moves: transfer_layers)
        return [_l1_path(a, b) for a, b in zip(s, t)]
    grid = _as_free(free)
    _check_on_free(s, "start", grid)
    _check_on_free(t, "targets", grid)
    tidx = None
    if cache is not None and cache.fields is not None and target_index is not None:
        tidx = _as_target_index(target_index, len(s), cache)
    return _allocate(s, t, grid, cache, tidx, spread)


def _as_target_index(value: Any, n: int, cache: FieldCache) -> NDArray[np.int64]:
    """``target_index``: one integer per agent, an index of the cache's fields."""
    arr = as_real_array(value, "target_index")
    fields = cache.fields
    if fields is None:  # allocate_paths only calls this with kept fields
        raise InvalidInputError("target_index is given with a cache that holds no fields")
    n_fields = int(fields.shape[0] if isinstance(fields, np.ndarray) else fields.data.shape[0])
    if arr.shape != (n,) or arr.dtype.kind not in "iu":
        raise InvalidInputError(
            f"target_index must hold one integer per agent ({n}), got {arr.dtype} "
            f"of shape {arr.shape}"
        )
    bad = (arr < 0) | (arr >= n_fields)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InvalidInputError(
            f"target_index[{k}] must be in [0, {n_fields}) (the cached fields), got {arr[k]}"
        )
    return arr.astype(np.int64, copy=False)


def _path_field(
    free: BoolGrid, a: NDArray[np.int64], b: NDArray[np.int64], n: int
) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    """The distance field to ``b`` that agent ``n`` at ``a`` descends on: on the box of
    the two cells, grown until it holds a path (:func:`gridform.graph.box_distance_field`:
    the first box holds every path up to 4 moves longer than the L1 distance, and
    the margin doubles; each try costs the box, which grows with the margin in
    every axis)."""
    margin = 2
    while True:
        got = box_distance_field(free, b, a, margin)
        if got is not None:
            return got
        if margin > free.size:  # the whole grid, and a limit above any path's length
            raise InfeasibleTransitionError(
                f"targets[{n}] {_cell(b)} cannot be reached from start[{n}] {_cell(a)}"
            )
        margin *= 2


def _allocate(
    s: Cells,
    t: Cells,
    free: BoolGrid,
    cache: FieldCache | None,
    target_index: NDArray[np.int64] | None,
    spread: bool,
) -> list[Cells]:
    """:func:`allocate_paths` on checked arguments (BFS paths)."""
    out: list[Cells] = [np.empty((0, s.shape[1]), dtype=np.int64)] * len(s)
    # agents whose target is the start need no search
    still = np.all(s == t, axis=1)
    moving = np.flatnonzero(~still).tolist()
    for n in np.flatnonzero(still).tolist():
        out[n] = s[n : n + 1].copy()
    via = transfer_layers(s, t) if s.shape[1] == 3 else None  # 3-D: transfer layers
    if cache is not None and cache.fields is not None and target_index is not None:
        at = None if via is None else via[moving]
        paths = _descend_fields(cache, s[moving], target_index[moving], spread, at)
        for n, p in zip(moving, paths):
            out[n] = p
        return out
    load = np.zeros(free.shape) if spread else None
    if load is not None:
        np.add.at(load, tuple(s[moving].T), 1.0)
    deadline = deadline_now()
    for k, n in enumerate(moving):
        check_expired(deadline, what="the paths")
        field, origin = _path_field(free, s[n], t[n], n)
        at = s[n] - np.asarray(origin, dtype=np.int64)
        window = None
        if load is not None:
            window = load[tuple(slice(o, o + h) for o, h in zip(origin, field.shape))]
        level = None if via is None else int(via[n]) - int(origin[0])
        out[n] = descend(field, at, window, k, level) + np.asarray(origin, dtype=np.int64)
        if load is not None:
            np.add.at(load, tuple(out[n][1:].T), 1.0)
    return out


def remove_loops(path: Cells) -> Cells:
    """Cut every loop out of a path (keep the first visit, jump to the last).

    Tail exchanges keep paths shortest when the assignment is min-sum; under other
    objectives a joined path may come back to a cell, which this removes (Lemma 1).

    Parameters
    ----------
    path : (L, 2) int array
        A walk: consecutive cells are 4-neighbours or equal (a wait), ``L >= 1``.

    Returns
    -------
    (L', 2) int array
        A walk from the same first to the same last cell, through no cell twice,
        made of cells of ``path`` in their order (``L' <= L``).

    Raises
    ------
    InvalidInputError
        ``path`` is not a non-empty ``(L, 2)`` integer array, or two consecutive
        cells are not neighbours.

    Examples
    --------
    >>> remove_loops(np.array([[0, 0], [0, 1], [1, 1], [0, 1], [0, 2]])).tolist()
    [[0, 0], [0, 1], [0, 2]]
    """
    cells = as_int_cells(path, "path")
    _check_walk(cells, "path", waits=True)
    return _remove_loops(cells)


def _remove_loops(path: Cells) -> Cells:
    cells = [tuple(c) for c in path.tolist()]
    last = {}
    for k, cell in enumerate(cells):
        last[cell] = k
    out = []
    k = 0
    while k < len(path):
        out.append(k)
        k = last[cells[k]] + 1
    return path[out]


def _goal_rule(mode: str, p_n: Cells, k: int, p_m: Cells) -> bool:
    if mode == "literal":  # the paper's words: n has the longer total path
        return len(p_n) > len(p_m)
    # n reaches the shared cell (index k) after m has reached it as its goal
    return k > len(p_m) - 1


def balance_paths(
    paths: list[Cells], *, mode: str = "paper", max_swaps: int | None = None
) -> tuple[list[Cells], int]:
    """Path balancing: exchange path tails at shared goal (and start) cells.

    Parameters
    ----------
    paths : list of (L_n, 2) arrays
        One shortest path per agent (start first, target last).
    mode : {'paper', 'safe', 'literal'}
        ``paper``: the goal-cell rule; ``safe``: also the start-cell rule;
        ``literal``: the goal-cell rule with the paper's literal condition (see the
        module docstring: it undoes its own swaps and only stops at the bound).
    max_swaps : int, optional
        Bound on the number of tail exchanges (default ``4 N``).

    Returns
    -------
    paths : list of arrays
        The balanced paths (new arrays; the input is not changed).
    swaps : int
        Number of tail exchanges made.

    Raises
    ------
    InvalidInputError
        An unknown ``mode``, a ``max_swaps`` that is not an integer ``>= 0``, a path
        that is not a non-empty ``(L, 2)`` integer array of 4-neighbour moves, or
        two paths that start (or end) on the same cell.

    Examples
    --------
    Agent 1 reaches its goal (0, 2) after one move and would sit there while agent
    0, two moves away, still has to pass: agent 0 stops at (0, 2) instead, and agent
    1 goes on to agent 0's old goal.

    >>> p = [np.array([[0, 0], [0, 1], [0, 2], [0, 3]]), np.array([[1, 2], [0, 2]])]
    >>> new, swaps = balance_paths(p)
    >>> [q.tolist() for q in new], swaps
    ([[[0, 0], [0, 1], [0, 2]], [[1, 2], [0, 2], [0, 3]]], 1)
    """
    mode = as_choice(mode, "mode", ("paper", "safe", "literal"))
    paths = _as_paths(paths)
    n_agents = len(paths)
    limit = 4 * n_agents if max_swaps is None else as_int(max_swaps, "max_swaps", minimum=0)
    swaps = 0
    # goal cell -> agent; start cells never change (exchanges keep first cells)
    goal_of = {_key(p[-1]): m for m, p in enumerate(paths)}
    start_of = {_key(p[0]): m for m, p in enumerate(paths)}

    def exchange(a: int, b: int, new_a: Cells, new_b: Cells) -> None:
        ga, gb = _key(new_a[-1]), _key(new_b[-1])
        paths[a], paths[b] = new_a, new_b
        goal_of[ga], goal_of[gb] = a, b

    def first_exchange(n: int) -> bool:
        p_n = paths[n]
        for k in range(1, len(p_n) - 1):  # interior cells of n's path
            cell = _key(p_n[k])
            m = goal_of.get(cell)
            if m is not None and m != n and _goal_rule(mode, p_n, k, paths[m]):
                # n crosses m's goal: n stops here, m continues along n's tail
                exchange(
                    n,
                    m,
                    p_n[: k + 1].copy(),
                    _remove_loops(np.concatenate([paths[m], p_n[k + 1 :]])),
                )
                return True
            if mode == "safe":
                s_ = start_of.get(cell)
                if s_ is not None and s_ != n and len(p_n) - 1 - k > len(paths[s_]) - 1:
                    # n passes the start cell of s_ (who is in front) with the longer
                    # remainder: the one in front takes it
                    tail_s = paths[s_][1:]
                    exchange(
                        s_,
                        n,
                        _remove_loops(np.concatenate([paths[s_][:1], p_n[k + 1 :]])),
                        _remove_loops(np.concatenate([p_n[: k + 1], tail_s])),
                    )
                    return True
        return False

    changed, deadline = True, deadline_now()
    while changed and swaps < limit:
        changed = False
        for n in range(n_agents):
            check_expired(deadline, what="the path balancing")
            while swaps < limit and first_exchange(n):
                swaps += 1
                changed = True
    return paths, swaps


def _as_paths(paths: Any) -> list[Cells]:
    """Copies of the paths, checked: walks of 4-neighbour moves, distinct first cells,
    distinct last cells."""
    try:
        items = list(paths)
    except TypeError:
        raise InvalidInputError(
            f"paths must be a list of (L, 2) arrays, got {short_repr(paths)}"
        ) from None
    if all(_is_cells(p) for p in items):  # the common case, 10x faster than the loop
        out = [p.astype(np.int64) for p in items]
    else:
        out = [as_int_cells(p, f"paths[{k}]").copy() for k, p in enumerate(items)]
    if not out:
        return out
    # every move of every path at once; the steps across two paths do not count
    ends = np.cumsum([len(p) for p in out])
    step = np.abs(np.diff(np.concatenate(out), axis=0)).sum(axis=1)
    step[ends[:-1] - 1] = 1
    if (step != 1).any():
        k = int(np.searchsorted(ends - 1, int(np.flatnonzero(step != 1)[0]), side="right"))
        _check_walk(out[k], f"paths[{k}]", waits=False)
    dims = out[0].shape[1]
    if any(p.shape[1] != dims for p in out):
        k = next(k for k, p in enumerate(out) if p.shape[1] != dims)
        raise InvalidInputError(
            f"paths[{k}] has cells of {out[k].shape[1]} coordinates, paths[0] of {dims}"
        )
    for end, word in ((0, "start"), (-1, "end")):
        cells = np.array([p[end] for p in out], dtype=np.int64).reshape(-1, dims)
        _, first, counts = np.unique(cells, axis=0, return_index=True, return_counts=True)
        if (counts > 1).any():
            a = int(first[np.flatnonzero(counts > 1)[0]])
            b = int(np.flatnonzero((cells == cells[a]).all(axis=1))[1])
            raise InvalidInputError(
                f"paths[{a}] and paths[{b}] {word} on the same cell {_cell(cells[a])}"
            )
    return out


def _is_cells(p: Any) -> bool:
    """A non-empty ``(L, 2)`` integer ndarray (no conversion needed)."""
    return (
        isinstance(p, np.ndarray)
        and p.ndim == 2
        and p.shape[1] in (2, 3)
        and len(p) > 0
        and (p.dtype.kind in "iu")
    )
