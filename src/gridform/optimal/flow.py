"""The makespan test of ``following=True`` as a maximum flow (polynomial).

Under standard MAPF semantics the model of :mod:`gridform.optimal.network` is a
flow problem (Yu & LaValle, WAFR 2012): split every node ``(v, t)`` into
``in -> out`` of capacity 1 (one agent a cell), give every arc capacity 1, feed
the starts at ``t = 0`` from a source and drain the targets at ``t = T`` into a
sink. A flow of value N is a plan; cycles of moves in one layer (swaps,
rotations) are turned into waits when it is read off
(:func:`gridform.optimal.planner.extract`). The flow is computed by OR-Tools'
push-relabel (``SimpleMaxFlow``; OR-Tools is a core dependency), the reference:
every plan read off a flow comes from it. :func:`scipy.sparse.csgraph.maximum_flow`
(Edmonds–Karp) is there on request (``backend="scipy"``, for comparisons), never
chosen by itself: both are exact but return different flows of the same value, so
plans would depend on the installed packages. On these unit networks Edmonds–Karp
was 1.2–10x faster than scipy's Dinic (room-64-64-8, 256 agents, T = 300, 3.5 M
edges: 12.7 s against 123 s; 155 k edges: 0.58 s against 1.14 s), and OR-Tools
3-6x faster again (``docs/benchmarks.md``, "Backends").

Under the paper's rule the same flow is a *relaxation*: its optimum is a lower
bound of the rule's. On a *phased* network
(:func:`gridform.optimal.network.time_network`) every flow is a plan of the rule.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InvalidInputError, SolverError
from .network import TimeNetwork

__all__ = [
    "arc_flows",
    "augmented_arcs",
    "flow_arcs",
    "flow_edges",
    "flow_feasible",
    "ortools_max_flow",
]

IntArray = NDArray[np.int64]


def flow_edges(net: TimeNetwork) -> tuple[IntArray, IntArray, IntArray, int, int]:
    """The flow network's edges ``(rows, cols, capacities)``, its size and where the
    arcs' edges start.

    Node ``(v, t)`` is split into ``2k`` (in) and ``2k + 1`` (out) of capacity
    ``net.capacity[v]`` (one agent a cell when it is None); the source is ``2K``
    and the sink ``2K + 1``. The edges of the network's arcs are ``first ..
    first + n_arcs``, in arc order; a move carries one agent, a wait as many as its
    node.

    Parameters
    ----------
    net : TimeNetwork
        The time-expanded network.

    Returns
    -------
    rows, cols, caps : ndarray of int
        The edges and their capacities.
    size : int
        The number of nodes (the source and the sink included).
    first : int
        The index of the first arc's edge.

    Examples
    --------
    >>> from gridform.optimal.network import time_network
    >>> net = time_network(np.ones((1, 2), bool), np.array([[0, 0]]), np.array([[0, 1]]), 1)
    >>> rows, cols, caps, size, first = flow_edges(net)
    >>> len(rows) == len(cols) == len(caps), size > 2
    (True, True)
    """

    T = net.T
    out_key = net.node_key(net.src, net.layer)
    in_key = net.node_key(net.dst, net.layer + 1)
    s_key = net.node_key(net.starts, np.zeros(len(net.starts), np.int64))
    t_key = net.node_key(net.targets, np.full(len(net.targets), T, np.int64))
    nodes = np.unique(np.concatenate([out_key, in_key, s_key, t_key]))
    K = len(nodes)
    source, sink = 2 * K, 2 * K + 1

    def ids(keys: IntArray) -> IntArray:
        return np.searchsorted(nodes, keys).astype(np.int64)

    # edge list: node in->out, arcs out->in, source->starts, targets->sink
    k = np.arange(K, dtype=np.int64)
    rows = np.concatenate([2 * k, 2 * ids(out_key) + 1, np.full(len(s_key), source),
                           2 * ids(t_key) + 1])  # fmt: skip
    cols = np.concatenate([2 * k + 1, 2 * ids(in_key), 2 * ids(s_key), np.full(len(t_key), sink)])
    caps = np.ones(len(rows), dtype=np.int64)
    if net.capacity is not None:  # (starts and targets repeat: their edges add up)
        cell_cap = np.asarray(net.capacity, dtype=np.int64)
        caps[:K] = cell_cap[nodes % net.n_cells]
        waits = net.src == net.dst
        caps[K : K + net.n_arcs][waits] = cell_cap[net.src[waits]]
    return rows, cols, caps, 2 * K + 2, K


def _ortools_flow(net: TimeNetwork, *, arcs: bool):
    """OR-Tools' max flow on the network: ``(value, flow on each arc or None)``."""
    rows, cols, caps, size, first = flow_edges(net)
    return ortools_max_flow(
        rows, cols, caps, size, slice(first, first + net.n_arcs) if arcs else None
    )


def _scipy_flow(net: TimeNetwork):
    """scipy's max flow on the network: ``(value, flow on each arc)``."""
    rows, cols, caps, size, first = flow_edges(net)
    return _scipy_max_flow(rows, cols, caps, size, slice(first, first + net.n_arcs))


def ortools_max_flow(rows: IntArray, cols: IntArray, caps: IntArray, size: int, read):
    """OR-Tools' push-relabel max flow from node ``size - 2`` to ``size - 1``.

    Parameters
    ----------
    rows, cols : (E,) int arrays
        The edges ``rows[e] -> cols[e]``.
    caps : (E,) int array
        Their capacities.
    size : int
        The number of nodes; the source is ``size - 2``, the sink ``size - 1``.
    read : slice or None
        The edges whose flow is returned (None: none).

    Returns
    -------
    value : int
        The maximum flow's value.
    flow : (k,) int64 array or None
        The flow on ``edges[read]``.

    Examples
    --------
    >>> rows, cols = np.array([2, 2, 0, 1]), np.array([0, 1, 3, 3])
    >>> value, flow = ortools_max_flow(rows, cols, np.array([1, 2, 5, 1]), 4, slice(2, 4))
    >>> value, flow.tolist()
    (2, [1, 1])
    """
    # (imported here: ~0.15 s, and only the exact stage of large instances needs it)
    from ortools.graph.python import max_flow

    solver = max_flow.SimpleMaxFlow()
    ids = solver.add_arcs_with_capacity(rows, cols, caps)
    if solver.solve(size - 2, size - 1) != solver.OPTIMAL:  # pragma: no cover
        raise SolverError("OR-Tools' max flow did not solve a network with finite capacities")
    if read is None:
        return solver.optimal_flow(), None
    return solver.optimal_flow(), np.asarray(solver.flows(ids[read]), dtype=np.int64)


def _scipy_max_flow(rows: IntArray, cols: IntArray, caps: IntArray, size: int, read: slice):
    """scipy's Edmonds–Karp max flow, as :func:`ortools_max_flow`. Parallel edges add
    up; the edges read must each join two nodes no other edge joins."""
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import maximum_flow

    graph = csr_array((caps.astype(np.int32), (rows, cols)), shape=(size, size))
    graph.sum_duplicates()
    res = maximum_flow(graph, size - 2, size - 1, method="edmonds_karp")
    r_rows, r_cols = rows[read], cols[read]
    if not len(r_rows):
        return res.flow_value, np.zeros(0, np.int64)
    flow = np.asarray(res.flow.tocsr()[r_rows, r_cols]).ravel()
    return res.flow_value, np.maximum(flow, 0).astype(np.int64)


def arc_flows(net: TimeNetwork, *, backend: str | None = None) -> NDArray[np.int64] | None:
    """The number of agents on each arc of a plan of makespan ``net.T``, or None.

    As :func:`flow_arcs`, for networks whose nodes may hold more than one agent
    (``net.capacity``).

    Parameters
    ----------
    net : TimeNetwork
    backend : {'ortools', 'scipy'}, optional
        See :func:`flow_arcs`.
    """
    if backend not in (None, "ortools", "scipy"):
        raise InvalidInputError(f"backend must be 'ortools', 'scipy' or None, got {backend!r}")
    got = _scipy_flow(net) if backend == "scipy" else _ortools_flow(net, arcs=True)
    value, flows = got
    if value < len(net.starts):
        return None
    return np.maximum(np.asarray(flows, dtype=np.int64), 0)


def flow_arcs(net: TimeNetwork, *, backend: str | None = None) -> IntArray | None:
    """The arcs of a plan of makespan ``net.T`` under ``following=True``, or None.

    Parameters
    ----------
    net : TimeNetwork
    backend : {'ortools', 'scipy'}, optional
        The max flow: OR-Tools' push-relabel (the default, and the reference), or
        scipy's Edmonds–Karp on request (3-6x slower here). Both find a plan
        exactly when one exists, but not always the same plan.

    Examples
    --------
    Two agents in a corridor each move one cell right: one step suffices with
    following.

    >>> from gridform.optimal.network import time_network
    >>> net = time_network(np.ones((1, 3), bool), np.array([[0, 0], [0, 1]]),
    ...                    np.array([[0, 1], [0, 2]]), 1)
    >>> arcs = flow_arcs(net)
    >>> sorted(zip(net.src[arcs].tolist(), net.dst[arcs].tolist()))
    [(0, 1), (1, 2)]
    """
    flows = arc_flows(net, backend=backend)
    return None if flows is None else np.flatnonzero(flows > 0).astype(np.int64)


def flow_feasible(net: TimeNetwork) -> bool:
    """Whether makespan ``net.T`` has a plan under ``following=True`` (no arcs read off).

    Parameters
    ----------
    net : TimeNetwork
        The time-expanded network.

    Examples
    --------
    >>> from gridform.optimal.network import time_network
    >>> net = time_network(np.ones((1, 3), bool), np.array([[0, 0], [0, 1]]),
    ...                    np.array([[0, 1], [0, 2]]), 1)
    >>> flow_feasible(net)
    True
    """
    return bool(_ortools_flow(net, arcs=False)[0] >= len(net.starts))


def augmented_arcs(net: TimeNetwork, routed: IntArray, routed_arcs: IntArray) -> IntArray | None:
    """The arcs of a plan of makespan ``net.T`` that keeps the given paths where it can.

    ``routed`` agents (indices into ``net.starts``) already have paths to distinct
    targets, made of the arcs ``routed_arcs`` (one an agent and layer). Their flow is
    the start of Ford–Fulkerson: a max flow on the residual network (the unused
    capacity forward, the used one backward) adds the other agents, rerouting the
    routed ones only along its augmenting paths. A max flow from nothing routes every
    agent anew (and wanders); this one keeps most paths as they were. None when no
    plan exists.

    Parameters
    ----------
    net : TimeNetwork
    routed : (M,) int array
        Agents whose paths are given.
    routed_arcs : (M * T,) int array
        Indices of the arcs of those paths.

    Examples
    --------
    One cell row of three, agents at 0 and 1 going to 1 and 2 in one step. Agent 1
    kept waiting on cell 1 blocks agent 0 until the augmenting path moves it on:

    >>> from gridform.optimal.network import time_network
    >>> net = time_network(np.ones((1, 3), bool), np.array([[0, 0], [0, 1]]),
    ...                    np.array([[0, 1], [0, 2]]), 1)
    >>> wait = np.flatnonzero((net.src == 1) & (net.dst == 1))
    >>> arcs = augmented_arcs(net, np.array([1]), wait)
    >>> sorted(zip(net.src[arcs].tolist(), net.dst[arcs].tolist()))
    [(0, 1), (1, 2)]
    """
    rows, cols, caps, size, first = flow_edges(net)
    n_arcs, n = net.n_arcs, len(net.starts)
    used = np.zeros(len(rows), dtype=np.int64)
    used[first + routed_arcs] = 1
    start_edges = first + n_arcs + np.asarray(routed, dtype=np.int64)
    used[start_edges] = 1
    nodes = np.concatenate([cols[first + routed_arcs], cols[start_edges]]) // 2
    used[: size // 2 - 1] += np.bincount(nodes, minlength=size // 2 - 1)  # in -> out
    ends = cols[first + routed_arcs[net.layer[routed_arcs] == net.T - 1]] // 2
    ends = ends if net.T else cols[start_edges] // 2
    target_edge = np.full(size // 2 - 1, -1, dtype=np.int64)
    target_edges = first + n_arcs + n + np.arange(len(net.targets))
    target_edge[rows[target_edges] // 2] = target_edges
    used[target_edge[ends]] = 1
    fwd, bwd = caps - used > 0, used > 0
    r_rows = np.concatenate([rows[fwd], cols[bwd]])
    r_cols = np.concatenate([cols[fwd], rows[bwd]])
    r_caps = np.concatenate([(caps - used)[fwd], used[bwd]])
    value, r_flow = _edge_flows(r_rows, r_cols, r_caps, size)
    if value + len(routed) < n:
        return None
    new = used.copy()
    new[np.flatnonzero(fwd)] += r_flow[: int(fwd.sum())]
    new[np.flatnonzero(bwd)] -= r_flow[int(fwd.sum()) :]
    return np.flatnonzero(new[first : first + n_arcs] > 0).astype(np.int64)


def _edge_flows(rows: IntArray, cols: IntArray, caps: IntArray, size: int):
    """A max flow from node ``size - 2`` to ``size - 1``: ``(value, flow on each edge)``
    (OR-Tools'; no two edges join the same two nodes)."""
    return ortools_max_flow(rows, cols, caps, size, slice(None))
