"""The makespan test of ``following=True`` as a maximum flow (polynomial).

Under standard MAPF semantics the model of :mod:`gridform.optimal.network` is a
flow problem (Yu & LaValle, WAFR 2012): split every node ``(v, t)`` into
``in -> out`` of capacity 1 (one agent a cell), give every arc capacity 1, feed
the starts at ``t = 0`` from a source and drain the targets at ``t = T`` into a
sink. A flow of value N is a plan; cycles of moves in one layer (swaps,
rotations) are turned into waits when it is read off
(:func:`gridform.optimal.planner.extract`). The flow is computed by
:func:`scipy.sparse.csgraph.maximum_flow` (Dinic).

Under the paper's rule the same flow is a *relaxation*: its optimum is a lower
bound of the rule's, and its plan, re-timed by the DES engine under the rule
(the walked paths, dispatched in the flow plan's order:
:func:`gridform.optimal.planner.model_of_trajectory`), is a valid plan of the
rule — every dependency of the re-timed schedule points to an earlier or
simultaneous move of the flow plan, and those form no cycle once cycles of
moves are waits, so the engine cannot stop.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .network import TimeNetwork

__all__ = ["flow_arcs"]

IntArray = NDArray[np.int64]


def flow_arcs(net: TimeNetwork) -> IntArray | None:
    """The arcs of a plan of makespan ``net.T`` under ``following=True``, or None.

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
    from scipy.sparse import csr_array  # here, not at import (issue 13)
    from scipy.sparse.csgraph import maximum_flow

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
    graph = csr_array(
        (np.ones(len(rows), dtype=np.int32), (rows, cols)), shape=(2 * K + 2, 2 * K + 2)
    )
    graph.sum_duplicates()
    res = maximum_flow(graph, source, sink, method="dinic")
    if res.flow_value < len(net.starts):
        return None
    flow = res.flow.tocsr()
    a_rows = 2 * ids(out_key) + 1
    a_cols = 2 * ids(in_key)
    used = np.asarray(flow[a_rows, a_cols]).ravel() > 0
    return np.flatnonzero(used).astype(np.int64)
