"""Receding-horizon re-ordering: a MILP chooses which robot passes a cell first.

Design (after Berndt et al., IEEE T-RO 2024, "Receding horizon re-ordering of
multi-agent execution schedules"). The executor's precedence is a *chain of
users* per cell: the entry move of a cell's next user waits for the exit move
of its previous user (``after``). Some of these orders may be switched: in the
*switchable action dependency graph* the two users of a cell form a pair whose
dependency may point either way. Given the execution's state at a re-ordering
time ``t0`` (a :class:`Snapshot`), :func:`milp_order` solves

* **variables**: the start time ``s_k`` of each robot's next ``horizon`` moves
  that have not started (the *window*), and one binary ``y`` per switchable
  pair (1: the plan's current order, 0: switched);
* **switchable pairs**: maximal runs of consecutive users of one cell whose
  entry and exit moves both lie in the window (so none has entered the cell,
  none stays there for good); every pair of a run is switchable. A user that
  has entered the cell, started on it, ends on it or lies beyond the horizon
  keeps its place;
* **constraints**: a robot's moves in order, each lasting its nominal
  ``1 / speed`` (``s_{k+1} >= s_k + d_k``), not before it is ready (a known
  stall or late start), with ``release="plan"`` not before its planned step;
  a move waits until the previous user of its cell has left (its exit move
  arrived, ``s_enter >= s_exit + d_exit``: collision-free, as the executor's
  rule); for a pair, big-M disjunctions choose which user goes first; the user
  after a run waits for every user of the run;
* **objective**: the sum over robots of the start of the last window move (its
  completion time up to a constant under nominal durations), plus
  :data:`FLIP_COST` per switched pair (an order changes only for a gain).

Moves beyond the window enter as ``s_last + offset`` (the robot's last window
move plus the nominal time to them); moves in motion as their estimated
arrival. **Deadlock-free**: every dependency among the modelled moves is a
constraint ``s_v >= s_u + d_u`` with ``d_u > 0``, so a cycle would require
``s_u > s_u``: any feasible solution orders the modelled moves acyclically, and
the orders within a run are transitive (a total order of the cell's users).
Dependencies that pass through moves beyond the window are only bounded, so
the caller checks the whole new graph (Kahn) and keeps the current order if
it has a cycle. **Recursive feasibility**: the current order with its earliest
times satisfies every constraint (the current graph is acyclic), so the MILP
is always feasible; when HiGHS stops at its node or time limit without proving
optimality the current order is kept.

Examples
--------
Two robots want to cross cell ``(1, 2)``; the plan lets robot 0 go first, but it
is 5 time units late, robot 1 is there now:

>>> from gridform.execution.precedence import precedence_from_trajectory
>>> a = [[1, 0], [1, 1], [1, 2], [1, 3], [1, 3]]
>>> b = [[0, 2], [0, 2], [0, 2], [1, 2], [2, 2]]
>>> p = precedence_from_trajectory(np.array([a, b]).transpose(1, 0, 2), following=True)
>>> p.after.tolist()
[-1, -1, -1, 2, -1]
>>> snap = Snapshot(t0=0.0, started=np.zeros(5, bool), done=np.zeros(5, bool),
...                 start=np.zeros(5), duration=np.ones(5), ready=np.array([5.0, 0.0]),
...                 earliest=np.zeros(5))
>>> r = milp_order(p, p.after.tolist(), snap, horizon=4)
>>> r.status, r.flips, r.after    # robot 0 now enters after robot 1 left (move 4)
('optimal', 1, [-1, 4, -1, -1, -1])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._checks import as_int, as_real
from .precedence import Precedence

__all__ = ["FLIP_COST", "Reorder", "Snapshot", "milp_order", "pair_groups", "switchable_runs"]

FLIP_COST = 1e-3
"""Objective cost of one switched pair (time units): the order changes only for a gain."""


@dataclass(frozen=True)
class Snapshot:
    """What the re-ordering knows at time ``t0``.

    Attributes
    ----------
    t0 : float
        The re-ordering time.
    started, done : (M,) bool arrays
        Per move, whether it has started / arrived.
    start : (M,) float array
        Start time of the started moves.
    duration : (M,) float array
        The expected duration of each move (nominal: ``1 / speed``).
    ready : (N,) float array
        Per robot, the earliest start of its first move not started (``>= t0``;
        a stall or late start known by then included).
    earliest : (M,) float array
        Per move, a start it may not precede (``step - 1`` under
        ``release="plan"``, else 0).
    """

    t0: float
    started: NDArray[np.bool_]
    done: NDArray[np.bool_]
    start: NDArray[np.float64]
    duration: NDArray[np.float64]
    ready: NDArray[np.float64]
    earliest: NDArray[np.float64]


@dataclass(frozen=True)
class Reorder:
    """A re-ordering's outcome.

    Attributes
    ----------
    after : list of int or None
        The new ``after`` (``None``: keep the current one).
    flips : int
        Switchable pairs whose order changed.
    pairs : int
        Switchable pairs in the model.
    status : str
        ``"optimal"``, ``"no pairs"`` (none, or every group keeps its order) or
        ``"limit"`` (HiGHS stopped at its node or time limit: the current order is
        kept).
    """

    after: list[int] | None
    flips: int
    pairs: int
    status: str


def _window(prec: Precedence, snap: Snapshot, horizon: int) -> tuple[NDArray[np.int64], list[int]]:
    """Per move its variable index (-1: not in the window), per robot its last window move."""
    off = prec.move_offset.tolist()
    vidx = np.full(prec.n_moves, -1, dtype=np.int64)
    last, n = [], 0
    for i in range(prec.n_agents):
        lo = off[i] + int(np.count_nonzero(snap.started[off[i] : off[i + 1]]))
        hi = min(lo + horizon, off[i + 1])
        vidx[lo:hi] = np.arange(n, n + hi - lo)
        n += hi - lo
        last.append(hi - 1 if hi > lo else -1)
    return vidx, last


def switchable_runs(
    after: list[int], last_move: list[bool], vidx: NDArray[np.int64]
) -> tuple[list[list[int]], list[int]]:
    """Maximal runs of consecutive users of a cell that may be re-ordered.

    A user is named by its entry move ``e`` (its exit is ``e + 1``); it is
    switchable when ``e`` and ``e + 1`` are both in the window (``vidx >= 0``).

    Parameters
    ----------
    after : list of int
        Per move, the exit move of the previous user of its cell (-1: none).
    last_move : list of bool
        Per move, whether it is its robot's last.
    vidx : (M,) int array
        Per move, its variable index, -1 outside the window.

    Returns
    -------
    (list of list of int, list of int)
        The runs of two or more users (entry moves, in the current order), and
        per run the entry move of the user after it (-1: none).

    Examples
    --------
    >>> switchable_runs([-1, -1, -1, 2], [False, False, True, True], np.array([0, 1, 2, 3]))
    ([], [])
    >>> switchable_runs([-1, -1, 1, -1], [False, True, False, True], np.arange(4))
    ([[0, 2]], [-1])
    """
    m = len(after)
    waiter = [-1] * m
    for k, a in enumerate(after):
        if a >= 0:
            waiter[a] = k
    ok = [vidx[e] >= 0 and not last_move[e] and vidx[e + 1] >= 0 for e in range(m)]
    runs, nexts = [], []
    for e in range(m):
        p = after[e]
        if not ok[e] or (p > 0 and not last_move[p - 1] and ok[p - 1]):
            continue  # not switchable, or not the head of its run
        run = [e]
        while waiter[run[-1] + 1] >= 0 and ok[waiter[run[-1] + 1]]:
            run.append(waiter[run[-1] + 1])
        if len(run) > 1:
            runs.append(run)
            nexts.append(waiter[run[-1] + 1])
    return runs, nexts


class _Model:
    """Rows ``sum(coef * x) >= low`` of the MILP, collected as triplets."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.low: list[float] = []

    def row(self, terms: list[tuple[int, float]], low: float) -> None:
        r = len(self.low)
        for c, v in terms:
            self.rows.append(r)
            self.cols.append(c)
            self.vals.append(v)
        self.low.append(low)


def _arrival(
    j: int, prec: Precedence, snap: Snapshot, vidx: NDArray[np.int64], last: list[int]
) -> tuple[int, float] | None:
    """Move ``j``'s arrival as ``x[var] + const`` (var -1: a constant; None: arrived)."""
    if snap.done[j]:
        return None
    if snap.started[j]:
        return -1, max(snap.t0, float(snap.start[j] + snap.duration[j]))
    if vidx[j] >= 0:
        return int(vidx[j]), float(snap.duration[j])
    lw = last[int(prec.agent[j])]
    offset = float(snap.duration[lw : j + 1].sum())
    return int(vidx[lw]), offset


def _wait_for(model: _Model, k: int, arr: tuple[int, float] | None, vk: int) -> None:
    """``s_k >= arrival``."""
    if arr is None:
        return
    var, c = arr
    if var < 0:
        model.row([(vk, 1.0)], c)
    else:
        model.row([(vk, 1.0), (var, -1.0)], c)


def _constraints(
    ctx: tuple[Precedence, list[int], Snapshot, NDArray[np.int64], list[int]],
    runs: list[list[int]],
    nexts: list[int],
) -> tuple[_Model, float]:
    """The model without the pairs: agent order, readiness, fixed cell orders; and big M."""
    prec, after, snap, vidx, last = ctx
    n_var = int((vidx >= 0).sum())
    in_run = {e for run in runs for e in run} | {w for w in nexts if w >= 0}
    model = _Model(n_var)
    bound = max(snap.t0, float(snap.ready.max(initial=0.0)))
    for k in np.flatnonzero(vidx >= 0).tolist():
        vk, i = int(vidx[k]), int(prec.agent[k])
        if k > 0 and vidx[k - 1] >= 0 and prec.agent[k - 1] == i:
            model.row([(vk, 1.0), (vk - 1, -1.0)], float(snap.duration[k - 1]))
        else:
            model.row([(vk, 1.0)], float(snap.ready[i]))
        if k not in in_run and after[k] >= 0:
            arr = _arrival(after[k], prec, snap, vidx, last)
            _wait_for(model, k, arr, vk)
            if arr is not None:
                bound = max(bound, arr[1] if arr[0] < 0 else 0.0)
        bound = max(bound, float(snap.earliest[k]))
    # a longest path passes each robot's window once, and leaves it at most once
    # by an offset to a move beyond it: the latest time of an optimal solution
    beyond: dict[int, float] = {}
    for k in np.flatnonzero(vidx >= 0).tolist():
        j = after[k]
        if j >= 0 and not snap.started[j] and vidx[j] < 0:
            arr = _arrival(j, prec, snap, vidx, last)
            r = int(prec.agent[j])
            beyond[r] = max(beyond.get(r, 0.0), arr[1] if arr else 0.0)
    span = bound + float(snap.duration[vidx >= 0].sum()) + sum(beyond.values()) + 1.0
    return model, span


def pair_groups(
    pairs: list[tuple[int, int]], agent: list[int], after: list[int]
) -> tuple[list[int], int, set[int]]:
    """Group the pairs of robots that follow each other; which groups must keep their order.

    As Berndt et al.'s dependency groups: when ``P`` and ``Q`` pass cell ``c``
    (entries ``p``, ``q``) and then both the same next cell (entries ``p + 1``,
    ``q + 1``, also a pair), the two pairs switch together — a follower cannot
    overtake in one cell of a corridor only. A group whose first pair follows a
    cell that ``P`` and ``Q`` passed in the same order but which is no pair
    (``P`` is already in it, say) keeps its order.

    Parameters
    ----------
    pairs : list of (int, int)
        The switchable pairs ``(p, q)``, ``p``'s user first in the current order.
    agent : list of int
        Per move, its robot.
    after : list of int
        The current order.

    Returns
    -------
    (list of int, int, set of int)
        Per pair its group, the number of groups, the groups that keep their order.

    Examples
    --------
    >>> pair_groups([(1, 4), (2, 5)], [0, 0, 0, 1, 1, 1], [-1, -1, -1, 1, 2, 3])
    ([0, 0], 1, {0})
    """
    from scipy.sparse import coo_array  # lazy, as in _solve
    from scipy.sparse.csgraph import connected_components

    if not pairs:
        return [], 0, set()
    index = {pq: i for i, pq in enumerate(pairs)}
    same = [len(agent) > k + 1 and agent[k + 1] == agent[k] for k in range(len(agent))]
    links = [(i, index.get((p + 1, q + 1), -1)) for (p, q), i in index.items()]
    links = [(i, j) for i, j in links if j >= 0 and same[pairs[i][0]] and same[pairs[i][1]]]
    keep = set()
    for (p, q), i in index.items():
        follows = q > 0 and agent[q - 1] == agent[q] and after[q - 1] == p
        if follows and (p - 1, q - 1) not in index:
            keep.add(i)
    # the groups: components of the links, numbered in the order of their first pair
    ends = np.array(links, dtype=np.int64).reshape(-1, 2)
    graph = coo_array((np.ones(len(ends)), (ends[:, 0], ends[:, 1])), shape=(len(pairs),) * 2)
    count, labels = connected_components(graph, directed=False)
    group = [int(g) for g in labels]
    return group, int(count), {group[k] for k in keep}


def _add_runs(
    model: _Model,
    runs: list[list[int]],
    nexts: list[int],
    ctx: tuple[Precedence, list[int], Snapshot, NDArray[np.int64], list[int]],
    big: float,
) -> tuple[list[tuple[int, int, int]], int, set[int]]:
    """The pairs' disjunctions: ``(y column, earlier entry, later entry)``, groups, kept."""
    prec, after, snap, vidx, last = ctx
    for run, w in zip(runs, nexts):
        arr = None if after[run[0]] < 0 else _arrival(after[run[0]], prec, snap, vidx, last)
        for e in run:
            _wait_for(model, e, arr, int(vidx[e]))
            if w >= 0 and vidx[w] >= 0:
                model.row([(int(vidx[w]), 1.0), (int(vidx[e + 1]), -1.0)], snap.duration[e + 1])
    pq = [(run[a], run[b]) for run in runs for a in range(len(run)) for b in range(a + 1, len(run))]
    group, n_groups, keep = pair_groups(pq, prec.agent.tolist(), after)
    pairs = []
    for (p, q), g in zip(pq, group):
        y = model.n + g
        sp, sq, xp, xq = (int(vidx[v]) for v in (p, q, p + 1, q + 1))
        dp, dq = float(snap.duration[p + 1]), float(snap.duration[q + 1])
        model.row([(sq, 1.0), (xp, -1.0), (y, -big)], dp - big)  # y = 1: p first
        model.row([(sp, 1.0), (xq, -1.0), (y, big)], dq)  # y = 0: q first
        pairs.append((y, p, q))
    return pairs, n_groups, keep


def _solve(
    model: _Model, c: NDArray[np.float64], lb: NDArray[np.float64], ub: float, opts: dict
) -> NDArray[np.float64] | None:
    """HiGHS through :func:`scipy.optimize.milp`; None unless proven optimal."""
    from scipy.optimize import Bounds, LinearConstraint, milp  # lazy: scipy.optimize is slow
    from scipy.sparse import csr_array

    n = len(c)
    a = csr_array((model.vals, (model.rows, model.cols)), shape=(len(model.low), n))
    integrality = np.zeros(n)
    integrality[model.n :] = 1
    hi = np.full(n, ub)
    hi[model.n :] = 1.0
    res = milp(
        c,
        integrality=integrality,
        bounds=Bounds(lb, hi),
        constraints=LinearConstraint(a, np.array(model.low), np.inf),
        options=opts,
    )
    return res.x if res.status == 0 and res.x is not None else None


def _new_after(
    after: list[int], runs: list[list[int]], nexts: list[int], keep: dict[tuple[int, int], bool]
) -> list[int]:
    """``after`` with each run's users in the order the pairs chose."""
    new = list(after)
    for run, w in zip(runs, nexts):
        wins = {e: 0 for e in run}
        for a in range(len(run)):
            for b in range(a + 1, len(run)):
                p, q = run[a], run[b]
                wins[p if keep[(p, q)] else q] += 1
        order = sorted(run, key=lambda e: -wins[e])  # transitive: a total order
        prev = after[run[0]]
        for e in order:
            new[e], prev = prev, e + 1
        if w >= 0:
            new[w] = prev
    return new


def milp_order(
    prec: Precedence,
    after: list[int],
    snap: Snapshot,
    *,
    horizon: int = 6,
    node_limit: int = 1000,
    time_limit: float | None = 10.0,
) -> Reorder:
    """Re-order the switchable pairs within the horizon by the MILP (module docstring).

    Parameters
    ----------
    prec : Precedence
        The moves (their robots and order).
    after : list of int
        The current order: per move, the exit move of the previous user of its
        cell.
    snap : Snapshot
        The execution's state.
    horizon : int
        Moves per robot in the model (its next ``horizon`` moves not started).
    node_limit : int
        HiGHS's branch-and-bound node limit (deterministic); when reached before
        optimality the current order is kept.
    time_limit : float or None
        Seconds for one solve (a safeguard: when it stops a solve, the result
        depends on the machine's speed; ``None``: no limit).

    Returns
    -------
    Reorder
    """
    horizon = as_int(horizon, "horizon", minimum=2)
    node_limit = as_int(node_limit, "node_limit", minimum=1)
    vidx, last = _window(prec, snap, horizon)
    last_move = np.zeros(prec.n_moves, dtype=bool)
    ends = prec.move_offset[1:][prec.move_offset[1:] > prec.move_offset[:-1]] - 1
    last_move[ends] = True
    runs, nexts = switchable_runs(after, last_move.tolist(), vidx)
    if not runs:
        return Reorder(None, 0, 0, "no pairs")
    ctx = (prec, after, snap, vidx, last)
    model, span = _constraints(ctx, runs, nexts)
    big = span - snap.t0 + float(snap.duration.max())
    pairs, n_groups, keep = _add_runs(model, runs, nexts, ctx, big)
    if len(keep) == n_groups:  # every group keeps its order: nothing to decide
        return Reorder(None, 0, len(pairs), "no pairs")
    n_var = model.n + n_groups
    c = np.zeros(n_var)
    for lw in last:
        if lw >= 0:
            c[vidx[lw]] += 1.0
    for y, _, _ in pairs:
        c[y] -= FLIP_COST  # a switched pair (y = 0) costs FLIP_COST more
    lb = np.zeros(n_var)
    lb[[model.n + g for g in keep]] = 1.0  # these groups keep their order
    win = np.flatnonzero(vidx >= 0)
    lb[vidx[win]] = np.maximum(snap.earliest[win], snap.t0)
    opts: dict = {"node_limit": node_limit, "presolve": True, "mip_rel_gap": 0.0}
    if time_limit is not None:
        opts["time_limit"] = as_real(time_limit, "time_limit", low=0, low_open=True)
    x = _solve(model, c, lb, span, opts)
    if x is None:
        return Reorder(None, 0, len(pairs), "limit")
    first = {(p, q): bool(x[y] > 0.5) for y, p, q in pairs}
    flips = sum(not v for v in first.values())
    new = _new_after(after, runs, nexts, first) if flips else None
    return Reorder(new, flips, len(pairs), "optimal")
