"""The linear model of a :class:`~gridform.optimal.network.TimeNetwork`, solver-neutral.

Every constraint of the model is one of three kinds over the 0/1 arc variables
(see :mod:`gridform.optimal.network` for the model itself):

* **flow rows** — for each node ``(v, t)`` the arcs entering it (``in``) and the
  arcs leaving it (``out``): ``sum(in) = sum(out)`` inside, ``sum(out) = 1`` at a
  start (``t = 0``), ``sum(in) = 1`` at a target (``t = T``);
* **at-most-one groups** — one agent a cell (``in(v, t) <= 1``, ``out(v, t) <= 1``)
  and, under the paper's rule, ``out(v, t) + moves_in(v, t) <= 1``;
* **settling** (for the sum of costs) — ``s(g, t)`` = "the agent on target ``g``
  waits there from step ``t`` to ``T``": ``s(g, t) <= wait(g, t)`` and
  ``s(g, t) <= s(g, t + 1)``; the sum of costs of a plan is the number of pairs
  ``(g, t)``, ``t < T``, whose ``s`` is 0.

Groups are given as CSR-like arrays (``ptr``, ``idx``): group ``k`` holds the
arcs ``idx[ptr[k]:ptr[k+1]]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .network import TimeNetwork

__all__ = ["Constraints", "build_constraints"]

IntArray = NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class Constraints:
    """The rows of the model (see the module docstring).

    Attributes
    ----------
    n_arcs : int
    node_in_ptr, node_in_idx, node_out_ptr, node_out_idx : int arrays
        For each node ``k`` (sorted by key), its entering and leaving arcs.
    node_kind : (K,) int array
        0 inside (conservation), 1 a start at ``t = 0`` (out = 1), 2 a target at
        ``t = T`` (in = 1).
    amo_ptr, amo_idx : int arrays
        The at-most-one groups (only groups of two or more arcs).
    settle_wait : (S,) int array
        For each settling variable ``s(g, t)``, the wait arc of ``g`` at layer ``t``.
    settle_next : (S,) int array
        The settling variable of ``(g, t + 1)``, or -1 for ``t = T - 1``.
    n_missing : int
        Pairs ``(g, t)`` that have no wait arc (their ``s`` is 0): a constant part of
        the sum of costs.
    """

    n_arcs: int
    node_in_ptr: IntArray
    node_in_idx: IntArray
    node_out_ptr: IntArray
    node_out_idx: IntArray
    node_kind: IntArray
    amo_ptr: IntArray
    amo_idx: IntArray
    settle_wait: IntArray
    settle_next: IntArray
    n_missing: int

    @property
    def infeasible(self) -> bool:
        """Does some start have no leaving arc, or some target no entering arc?"""
        n_in = np.diff(self.node_in_ptr)
        n_out = np.diff(self.node_out_ptr)
        return bool(
            np.any((self.node_kind == 1) & (n_out == 0))
            or np.any((self.node_kind == 2) & (n_in == 0))
        )


def _groups(keys: IntArray, members: IntArray, universe: IntArray) -> tuple[IntArray, IntArray]:
    """CSR groups of ``members`` by ``keys``, one group per entry of ``universe`` (sorted)."""
    order = np.argsort(keys, kind="stable")
    k, m = keys[order], members[order]
    pos = np.searchsorted(k, universe, side="left")
    end = np.searchsorted(k, universe, side="right")
    # universe covers every key, so the groups are contiguous and in order
    ptr = np.concatenate([pos, end[-1:]]) if len(universe) else np.zeros(1, np.int64)
    return ptr.astype(np.int64), m.astype(np.int64)


def build_constraints(net: TimeNetwork, *, following: bool) -> Constraints:
    """The rows of the model of ``net`` under the chosen semantics.

    Parameters
    ----------
    net : TimeNetwork
        The time-expanded network.
    following : bool
        ``True``: standard MAPF semantics; ``False``: the paper's rule.

    Examples
    --------
    >>> from gridform.optimal.network import time_network
    >>> net = time_network(np.ones((1, 3), bool), np.array([[0, 0]]), np.array([[0, 2]]), 2)
    >>> c = build_constraints(net, following=False)
    >>> c.node_kind.tolist()  # the start, one node inside, the target
    [1, 0, 2]
    """
    a = np.arange(net.n_arcs, dtype=np.int64)
    out_key = net.node_key(net.src, net.layer)
    in_key = net.node_key(net.dst, net.layer + 1)
    V, T = net.n_cells, net.T
    s_keys = net.node_key(net.starts, np.zeros(len(net.starts), np.int64))
    t_keys = net.node_key(net.targets, np.full(len(net.targets), T, np.int64))
    nodes = np.unique(np.concatenate([out_key, in_key, s_keys, t_keys]))
    in_ptr, in_idx = _groups(in_key, a, nodes)
    out_ptr, out_idx = _groups(out_key, a, nodes)
    layer_of = nodes // V
    kind = np.zeros(len(nodes), dtype=np.int64)
    kind[layer_of == 0] = 1
    kind[layer_of == T] = 2
    if T == 0:
        kind[:] = 1  # start = target: nothing to move (checked by the caller)
    if following:
        keys = np.concatenate([2 * in_key, 2 * out_key + 1])  # two groups per node
        members = np.concatenate([a, a])
    else:
        move = net.src != net.dst
        keys = np.concatenate([out_key, net.node_key(net.dst[move], net.layer[move])])
        members = np.concatenate([a, a[move]])
    order = np.lexsort((members, keys))
    keys, members = keys[order], members[order]
    first = np.ones(len(keys), dtype=bool)
    first[1:] = keys[1:] != keys[:-1]
    starts = np.flatnonzero(first)
    sizes = np.diff(np.concatenate([starts, [len(keys)]]))
    big = sizes > 1
    sel = np.repeat(big, sizes)
    amo_idx = members[sel]
    amo_ptr = np.concatenate([[0], np.cumsum(sizes[big])]).astype(np.int64)
    settle_wait, settle_next, missing = _settling(net)
    return Constraints(
        n_arcs=net.n_arcs,
        node_in_ptr=in_ptr,
        node_in_idx=in_idx,
        node_out_ptr=out_ptr,
        node_out_idx=out_idx,
        node_kind=kind,
        amo_ptr=amo_ptr,
        amo_idx=amo_idx.astype(np.int64),
        settle_wait=settle_wait,
        settle_next=settle_next,
        n_missing=missing,
    )


def _settling(net: TimeNetwork) -> tuple[IntArray, IntArray, int]:
    """Settling variables ``s(g, t)``: their wait arcs and successors (see module doc)."""
    T = net.T
    wait = net.src == net.dst
    is_target = np.zeros(net.n_cells, dtype=bool)
    is_target[net.targets] = True
    w = np.flatnonzero(wait & is_target[net.src])
    # (g, t) -> wait arc; a settling chain must reach t = T - 1 without a gap
    key = net.src[w] * (T + 1) + net.layer[w]
    order = np.argsort(key)
    w, key = w[order], key[order]
    nxt_key = key + 1
    pos = np.searchsorted(key, nxt_key)
    pos_c = np.minimum(pos, max(len(key) - 1, 0))
    has_next = (pos < len(key)) & (key[pos_c] == nxt_key) if len(key) else pos.astype(bool)
    last = net.layer[w] == T - 1
    # drop variables whose chain breaks before T - 1 (they can never be 1)
    alive = last.copy()
    for _ in range(T):
        new = last | (has_next & alive[pos_c])
        if np.array_equal(new, alive):
            break
        alive = new
    index = np.cumsum(alive) - 1
    nxt = np.where(last, -1, index[pos_c])
    sw = w[alive].astype(np.int64)
    sn = nxt[alive].astype(np.int64)
    missing = len(net.targets) * T - int(alive.sum())
    return sw, sn, missing
