"""Exact makespan test for the paper's rule (``following=False``), as a 0/1 integer program.

Under the paper's rule (``following=False``) an agent may enter a cell only if that
cell was free at the previous step. A plain max-flow cannot express this (a gate
gadget on the time-expanded network would let one unit of flow chain two moves
within one step), so the feasibility of "all agents on the goals at step ``T``" is
decided by an integer program over the same time-expanded network, solved with
HiGHS through :func:`scipy.optimize.milp`.

Variables, one binary per arc of the network between layers ``t`` and ``t + 1``
(``t = 0 .. T-1``): a *stay* arc ``v -> v`` and a *move* arc ``u -> v`` for every
ordered pair of 4-neighbours. Only arcs that can be on a solution are created: an
agent can be on ``v`` at step ``t`` only if some start is within ``t`` steps of
``v`` and some goal within ``T - t`` steps (``ds(v) <= t`` and ``dg(v) <= T - t``).

Constraints, with ``out(v, t)`` the sum of the arcs leaving ``v`` at ``t`` (the
occupancy of ``v`` at ``t``) and ``in(v, t)`` the sum of the arcs entering ``v`` at
``t`` (from layer ``t - 1``)::

    out(v, t) - in(v, t) = [t = 0 and v is a start] - [t = T and v is a goal]
    out(v, t) + sum of move arcs u -> v at t        <= 1          (t = 0 .. T-1)

The first row is flow conservation (with the boundary conditions); the second is
the paper's rule, which also forbids two agents in one cell (``in(v, t+1) <= 1``)
and swaps (a swap ``u <-> v`` puts 2 on the row of ``v``). The objective is zero:
this is a feasibility problem, and the returned witness is *a* plan of makespan
``T``, not one with the fewest moves.

Size: the program has about ``T * (V + 2E)`` binaries before pruning (``V`` free
cells, ``E`` grid edges), usually far fewer after. The caller guards the count
(see ``MAX_MILP_VARIABLES``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import csr_array

from ..exceptions import SolverError, TimeLimitError

__all__ = ["MAX_MILP_VARIABLES", "milp_arcs", "rule_paths_milp"]

#: The largest number of binary arc variables :func:`gridform.baselines.optimal_makespan`
#: hands to HiGHS (read at call time, so it can be raised). For scale: 30 agents on the
#: 32x32 map random-32-32-20 need about 20,000 at their optimum (2-15 s per instance);
#: 30 agents on random-64-64-20 need 160,000.
MAX_MILP_VARIABLES = 150_000

IntArray = NDArray[np.int64]


def _usable(ds: IntArray, dg: IntArray, T: int) -> NDArray[np.bool_]:
    """``U[t, v]``: can an agent be on ``v`` at step ``t`` of a makespan-``T`` plan?"""
    t = np.arange(T + 1)[:, None]
    return (ds[None, :] <= t) & (dg[None, :] <= T - t)


def milp_arcs(
    edges: IntArray, ds: IntArray, dg: IntArray, T: int
) -> tuple[IntArray, IntArray, IntArray]:
    """The arcs ``(t, from, to)`` of the pruned time-expanded network for makespan ``T``.

    ``edges`` is an ``(E, 2)`` array of undirected vertex pairs; ``ds``/``dg`` the
    distances of every vertex from the nearest start / to the nearest goal.

    Parameters
    ----------
    edges : (E, 2) int ndarray
        Undirected vertex pairs of the graph.
    ds : ndarray of int
        Distance of every vertex from the nearest start.
    dg : ndarray of int
        Distance of every vertex to the nearest goal.
    T : int
        The makespan.

    Examples
    --------
    >>> import numpy as np
    >>> t, a, b = milp_arcs(np.array([[0, 1]]), np.array([0, 1]), np.array([1, 0]), 1)
    >>> sorted(zip(t.tolist(), a.tolist(), b.tolist()))
    [(0, 0, 1)]
    """
    U = _usable(ds, dg, T)
    ts, vs = np.nonzero(U[:-1] & U[1:])
    arc_t = [ts]
    arc_from = [vs]
    arc_to = [vs]
    for a, b in ((edges[:, 0], edges[:, 1]), (edges[:, 1], edges[:, 0])):
        te, ke = np.nonzero(U[:-1][:, a] & U[1:][:, b])
        arc_t.append(te)
        arc_from.append(a[ke])
        arc_to.append(b[ke])
    return (
        np.concatenate(arc_t).astype(np.int64),
        np.concatenate(arc_from).astype(np.int64),
        np.concatenate(arc_to).astype(np.int64),
    )


def rule_paths_milp(
    n_vertices: int,
    edges: IntArray,
    ds: IntArray,
    dg: IntArray,
    start_idx: IntArray,
    T: int,
    *,
    time_limit: float | None = None,
) -> IntArray | None:
    """Vertex paths ``(T+1, N)`` of a makespan-``T`` plan under the paper's rule, or ``None``.

    ``start_idx`` gives the start vertex of each agent (the rows of the result follow
    it); the goals are the vertices with ``dg == 0``. Returns ``None`` when no plan of
    makespan ``T`` exists. Raises :class:`~gridform.exceptions.TimeLimitError` if
    HiGHS reaches ``time_limit`` (or its iteration limit) without an answer, and
    :class:`~gridform.exceptions.SolverError` if it stops for another reason.

    Parameters
    ----------
    n_vertices : int
        Number of vertices of the graph.
    edges : (E, 2) int ndarray
        Undirected vertex pairs.
    ds : ndarray of int
        Distance of every vertex from the nearest start.
    dg : ndarray of int
        Distance of every vertex to the nearest goal (0 on the goals).
    start_idx : ndarray of int
        The start vertex of each agent.
    T : int
        The makespan.
    time_limit : float, optional
        Seconds HiGHS may take.

    Examples
    --------
    Three cells in a row, agents on 0 and 1, goals 1 and 2: the front agent must move
    first, so makespan 1 is infeasible and 2 is the optimum.

    >>> import numpy as np
    >>> edges = np.array([[0, 1], [1, 2]])
    >>> ds, dg = np.array([0, 0, 1]), np.array([1, 0, 0])
    >>> rule_paths_milp(3, edges, ds, dg, np.array([0, 1]), 1) is None
    True
    >>> rule_paths_milp(3, edges, ds, dg, np.array([0, 1]), 2).tolist()
    [[0, 1], [0, 2], [1, 2]]
    """
    if T == 0:
        same = np.array_equal(np.sort(start_idx), np.flatnonzero(dg == 0))
        return start_idx[None, :].astype(np.int64) if same else None
    arc_t, arc_from, arc_to = milp_arcs(edges, ds, dg, T)
    K = len(arc_t)
    V = n_vertices
    if K == 0:
        return None
    cols = np.arange(K)
    move = arc_from != arc_to
    # conservation rows, keyed by t * V + v over all layers (compressed below)
    eq_rows = np.concatenate([arc_t * V + arc_from, (arc_t + 1) * V + arc_to])
    eq_cols = np.concatenate([cols, cols])
    eq_vals = np.concatenate([np.ones(K), -np.ones(K)])
    keys, eq_rows = np.unique(eq_rows, return_inverse=True)
    rhs = np.zeros(len(keys))
    t_key, v_key = keys // V, keys % V
    rhs[(t_key == 0) & (ds[v_key] == 0)] = 1.0
    rhs[(t_key == T) & (dg[v_key] == 0)] = -1.0
    # every start and goal must have a row, otherwise its agent has nowhere to go
    n_start_rows = int(((t_key == 0) & (ds[v_key] == 0)).sum())
    n_goal_rows = int(((t_key == T) & (dg[v_key] == 0)).sum())
    if n_start_rows < len(start_idx) or n_goal_rows < int((dg == 0).sum()):
        return None
    A_eq = csr_array((eq_vals, (eq_rows, eq_cols)), shape=(len(keys), K))
    # the rule's rows: out(v, t) + moves into v at t <= 1
    st_rows = np.concatenate([arc_t * V + arc_from, arc_t[move] * V + arc_to[move]])
    st_cols = np.concatenate([cols, cols[move]])
    st_keys, st_rows = np.unique(st_rows, return_inverse=True)
    A_st = csr_array((np.ones(len(st_cols)), (st_rows, st_cols)), shape=(len(st_keys), K))
    options: dict[str, float | bool] = {"disp": False}
    if time_limit is not None:
        options["time_limit"] = float(time_limit)
    res = milp(
        c=np.zeros(K),
        constraints=[
            LinearConstraint(A_eq, rhs, rhs),
            LinearConstraint(A_st, -np.inf, np.ones(len(st_keys))),
        ],
        integrality=np.ones(K),
        bounds=Bounds(0, 1),
        options=options,
    )
    if res.status == 2:  # infeasible
        return None
    if res.x is None:
        stopped = f"HiGHS stopped without a solution for makespan {T}: {res.message}"
        if res.status == 1:  # a time or iteration limit
            raise TimeLimitError(f"{stopped}; raise time_limit=")
        raise SolverError(stopped)
    chosen = res.x > 0.5
    nxt = np.full((T, V), -1, dtype=np.int64)
    nxt[arc_t[chosen], arc_from[chosen]] = arc_to[chosen]
    out = np.empty((T + 1, len(start_idx)), dtype=np.int64)
    out[0] = start_idx
    for t in range(T):
        out[t + 1] = nxt[t, out[t]]
    return out
