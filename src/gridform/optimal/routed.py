"""Plans of large transitions from a max flow on the routes of the static flow.

The time-expanded network of a large group is too big for ``method="auto"``
(room-64-64-8, 400 agents, following=True: 4.1 million arcs at the optimal
makespan 372, a 20 s max flow). Most of it is never needed: the visit-count bound
(:mod:`gridform.optimal.bounds`) already routes the agents through the grid in a
*static* max flow that respects how many agents each cell can pass in time.
This module keeps only

* the moves ``u -> v`` that the static flow uses (its *routes*), and the waits of
  the cells on them, in the time-expanded network of makespan ``T``; every flow of
  this network is a plan, since it is part of the full network;
* for ``following=True``, the agents' queues in the start and target blocks as
  single nodes: a *start tree* is a set of start cells (not targets) each with
  exactly one route out, whose routes in all come from the set itself; its
  agents can leave its root one a step, in any order of steps, by moving up
  behind the leaving agent (a chain of moves, allowed with following), so the
  tree is a node of capacity ``k`` (its agents) that releases at most one agent a
  step into the cell after its root. A *target tree* (target cells, not starts,
  one route in each, routes out only into the set) takes at most one agent a step
  at its root, each entering agent pushing a chain of agents deeper to a free
  cell, and is full at ``T`` if ``k`` agents entered. The trees are exact
  replacements: their plans are the network's plans.

On room-64-64-8 with 400 agents (following) the network of the optimal makespan
shrinks from 4.1 million arcs to about 160,000 (376 of the 400 starts and 371 of
the targets are in 8 and 17 trees) and still holds an optimal plan. There is no
guarantee that it does: the search gallops up from the lower bound until the
network has a plan, and the result is a plan, optimal only if it meets the bound.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .._typing import BoolGrid, Cells, Trajectory
from ..graph import FreeGraph, free_graph
from .bounds import holds, static_flow
from .flow import arc_flows
from .network import TimeNetwork, cell_distances, time_network
from .planner import FLOW_SECONDS_PER_ARC, without_cycles

__all__ = ["RoutedPlan", "route_mask", "routed_plan"]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class RoutedPlan:
    """What :func:`routed_plan` found.

    Attributes
    ----------
    trajectory : (T+1, N, 2) int array or None
        The plan of the least makespan tried that had one (None: none did).
    makespan : int or None
    tried : tuple of int
        The makespans whose networks were solved, in order.
    n_arcs : int
        The arcs of all networks solved (the budget ``max_arcs`` is spent on them).
    """

    trajectory: Trajectory | None
    makespan: int | None
    tried: tuple[int, ...]
    n_arcs: int


@dataclass(frozen=True, eq=False)
class _Trees:
    """The start and target trees of the routes (module doc)."""

    parent: IntArray  # (V,): the next cell towards the tree's root (-1: root, or no tree)
    root: IntArray  # (V,): the root of the tree of each cell (-1: in none)
    start: BoolArray  # (V,): in a start tree
    target: BoolArray  # (V,): in a target tree


def route_mask(g: FreeGraph, start: IntArray, target: IntArray, T: int, *, following: bool):
    """The moves of the static flow of makespan ``T`` (a ``(V, 4)`` bool mask), or None.

    None when the static flow does not carry every agent (``T`` is refuted by the
    visit-count bound).

    Parameters
    ----------
    g : FreeGraph
        The free cells.
    start, target : (N,) int arrays
        Start and target nodes.
    T : int
        The makespan of the static flow's capacities.
    following : bool
        The capacities of following (else those of the paper's rule).

    Examples
    --------
    One agent along a corridor of three cells uses the two moves to the right:

    >>> g = free_graph(np.ones((1, 3), bool))
    >>> route_mask(g, np.array([0]), np.array([2]), 2, following=True).astype(int).tolist()
    [[0, 0, 0, 1], [0, 0, 0, 1], [0, 0, 0, 0]]
    """
    span = cell_distances(g, start) + cell_distances(g, target)
    hold = None if following else holds(g, start, target)
    value, edge = static_flow(g, start, target, span, T, following, hold=hold)
    return None if value < len(start) else edge > 0


def _trees(g: FreeGraph, routes: BoolArray, start: IntArray, target: IntArray) -> _Trees:
    """The start and target trees of ``routes`` (module doc)."""
    V = len(g.cells)
    src = np.repeat(np.arange(V), g.nbr.shape[1])[routes.ravel()]
    dst = g.nbr.ravel()[routes.ravel()]
    n_out, n_in = np.bincount(src, minlength=V), np.bincount(dst, minlength=V)
    is_s, is_t = np.zeros(V, bool), np.zeros(V, bool)
    is_s[start], is_t[target] = True, True
    # the largest sets closed under "every route in comes from the set" (starts) and
    # "every route out goes into the set" (targets): drop cells until none breaks it
    ins = is_s & ~is_t & (n_out == 1)
    while True:
        bad = np.zeros(V, bool)
        bad[dst[~ins[src]]] = True
        if not (ins & bad).any():
            break
        ins &= ~bad
    outs = is_t & ~is_s & (n_in == 1)
    while True:
        bad = np.zeros(V, bool)
        bad[src[~outs[dst]]] = True
        if not (outs & bad).any():
            break
        outs &= ~bad
    parent = np.full(V, -1, dtype=np.int64)
    inner = ins[src] & ins[dst]  # a start tree's route towards its root
    parent[src[inner]] = dst[inner]
    inner = outs[src] & outs[dst]  # a target tree's route away from its root
    parent[dst[inner]] = src[inner]
    root = np.where(ins | outs, np.arange(V), -1)
    while True:  # point every cell at its root (the trees are shallow: few rounds)
        up = (root >= 0) & (parent[np.maximum(root, 0)] >= 0)
        if not up.any():
            break
        root[up] = parent[root[up]]
    return _Trees(parent, root, ins, outs)


def _network(free, g, dist, start: IntArray, target: IntArray, T: int, routes, trees, phased):
    """The time-expanded network of makespan ``T`` on ``routes``, trees as queues."""
    V = len(g.cells)
    tree = trees.start | trees.target
    is_root = tree & (trees.parent < 0)
    mask = np.zeros((V, 1 + g.nbr.shape[1]), dtype=bool)
    mask[:, 1:] = routes
    on_route = routes.any(axis=1)
    on_route[g.nbr[routes]] = True
    on_route[start], on_route[target] = True, True
    mask[:, 0] = on_route & (~tree | is_root)
    mask[(tree & ~is_root) | trees.target, 1:] = False  # moves inside a tree: the queue's
    if trees.start.any():  # no move leads into a start tree; a target root keeps
        mask[:, 1:] &= ~(trees.start[np.maximum(g.nbr, 0)] & (g.nbr >= 0))  # its moves in
    cells = np.asarray(g.cells)
    net = time_network(free, cells[start], cells[target], T, graph=g, distances=dist,
                       phased=phased, arc_mask=mask)  # fmt: skip
    size = np.bincount(trees.root[tree], minlength=V)
    cap = np.where(is_root, size, 1).astype(np.int64)
    starts = np.where(trees.start[start], trees.root[start], start)
    targets = np.where(trees.target[target], trees.root[target], target)
    return replace(net, starts=starts.astype(np.int64), targets=targets.astype(np.int64),
                   capacity=cap)  # fmt: skip


def _tree_orders(trees: _Trees) -> dict[int, list[int]]:
    """Each tree's cells from its root, breadth first (children in node order)."""
    children: dict[int, list[int]] = {}
    for v in np.flatnonzero(trees.parent >= 0):
        children.setdefault(int(trees.parent[v]), []).append(int(v))
    orders = {}
    for r in np.flatnonzero((trees.root >= 0) & (trees.parent < 0)):
        order, k = [int(r)], 0
        while k < len(order):
            order += children.get(order[k], [])
            k += 1
        orders[int(r)] = order
    return orders


def _to_root(trees: _Trees, v: int) -> list[int]:
    """The cells from ``v`` up to its tree's root."""
    path = [v]
    while trees.parent[path[-1]] >= 0:
        path.append(int(trees.parent[path[-1]]))
    return path


def _read_plan(net: TimeNetwork, flows: IntArray, trees: _Trees, start: IntArray) -> Trajectory:
    """The trajectory of the agents (in start order) of a flow of the tree network.

    A start tree lets its cells' agents go breadth first from the root: the ``j``-th
    leaves the root at the ``j``-th step the flow releases one, having walked up its
    branch just in time (it starts at that step minus its depth, which the releases,
    at least a step apart, leave room for). A target tree takes its ``j``-th agent
    down to the ``j``-th of its cells in reverse breadth-first order, so that no
    agent's way leads through a filled cell. Agents in a branch are at least as
    far apart as the releases (entries), a step with following and two steps on a
    phased network, so no cell is entered before it is free (the rule: free the
    step before).
    """

    T, V, N = net.T, net.n_cells, len(start)
    used = flows > 0
    lay, src, dst = net.layer[used], net.src[used], net.dst[used]
    tree = trees.start | trees.target
    nxt = np.full((max(T, 1), V), -1, dtype=np.int64)
    single = ~tree[src] | (src != dst)  # a tree's root keeps only its move out
    nxt[lay[single], src[single]] = dst[single]
    out = np.zeros((T + 1, N), dtype=np.int64)
    out[0] = start
    free_from = np.zeros(N, dtype=np.int64)  # the step from which an agent follows nxt
    orders = _tree_orders(trees)
    agent_at = np.full(V, -1, dtype=np.int64)
    agent_at[start] = np.arange(N)
    go = trees.start[src] & (src != dst)
    for r, order in orders.items():
        if not trees.start[r]:
            continue
        release = np.sort(lay[go & (src == r)])
        for j, v in enumerate(order):
            path, i, rj = _to_root(trees, v), int(agent_at[v]), int(release[j])
            d = len(path) - 1
            out[: rj - d + 1, i] = v
            out[rj - d : rj + 1, i] = path
            free_from[i] = rj
    entered = {r: 0 for r, order in orders.items() if trees.target[r]}
    done = np.zeros(N, dtype=bool)
    for t in range(T):
        step = out[t + 1].copy()
        move = ~done & (free_from <= t)
        step[move] = nxt[t, out[t, move]]
        step[move] = without_cycles(out[t, move], step[move])
        out[t + 1] = step
        for a in np.flatnonzero(move & trees.target[np.maximum(step, 0)]):
            q = int(step[a])
            order = orders[q]
            path = _to_root(trees, order[len(order) - 1 - entered[q]])[::-1]
            entered[q] += 1
            d = len(path) - 1
            out[t + 1 : t + 2 + d, a] = path
            out[t + 2 + d :, a] = path[-1]
            done[a] = True
    return net.graph.cells[out]


#: :func:`routed_plan` gives up before solving its routes when the routed network of
#: the ``screen`` routes is more than this many times its arc budget: two maximum
#: flows of one static network route through different cells, but not by this much
#: (100,000 agents on random-1024-1024-20: 10.9 M arcs against a budget of 3 M, where
#: the Dinic flow of the routes took about 70 s)
SCREEN_FACTOR = 2


def routed_plan(
    free: BoolGrid,
    start: Cells,
    target: Cells,
    *,
    following: bool,
    lower: int,
    upper: int,
    max_arcs: int | None = None,
    time_limit: float | None = None,
    screen: NDArray[np.bool_] | None = None,
) -> RoutedPlan:
    """The least makespan in ``[lower, upper)`` whose routed network has a plan.

    The routes are those of the static flow of makespan ``lower`` (which must
    carry every agent: ``lower`` at least the visit-count bound). A routed
    network that has a plan at ``T`` has one at every longer makespan. With
    following the search tries ``lower`` first (the visit-count bound was the
    optimum in every block case of ``benchmarks/bench_quality.py``); under the
    rule, where it is not as close, it tries ``lower + slack`` first (``slack``
    about 3 % of ``lower``: a plan near the bound at the cost of one network),
    then ``lower``. Then it bisects between the longest makespan without a plan
    and the shortest with one, or, without a plan yet, gallops up (``slack``
    doubling) below ``upper``.

    Parameters
    ----------
    free : (R, C) bool
        Passable cells.
    start, target : (N, 2) int
        Start cells and the target set.
    following : bool
        True: standard MAPF (with the start and target trees); False: the paper's
        rule, on phased networks (no trees: their chains of moves break the rule).
    lower : int
        The least makespan to try (the visit-count bound of ``following``).
    upper : int
        A makespan already achieved: only smaller ones are tried.
    max_arcs : int, optional
        The arcs of all networks solved may add up to this many (a deterministic
        budget: a network that would exceed what is left is not solved).
    time_limit : float, optional
        Seconds: a network whose max flow would overrun them (estimated from the
        last one's time per arc, or :data:`~gridform.optimal.planner.FLOW_SECONDS_PER_ARC`)
        is not solved.
    screen : (V, k) bool array, optional
        The moves of another static flow of makespan ``lower`` (OR-Tools', which the
        visit-count bound solved anyway). With ``max_arcs``, when its routed network
        at ``lower`` has more than ``SCREEN_FACTOR`` (2) times ``max_arcs`` arcs, the
        search stops before solving the flow of its own routes (scipy's Dinic, the
        costly part on large maps).

    Examples
    --------
    Two agents in a corridor each move one cell right (one step with following,
    two under the rule):

    >>> free = np.ones((1, 3), bool)
    >>> s, t = np.array([[0, 0], [0, 1]]), np.array([[0, 1], [0, 2]])
    >>> routed_plan(free, s, t, following=True, lower=1, upper=5).makespan
    1
    >>> routed_plan(free, s, t, following=False, lower=2, upper=5).makespan
    3

    (The optimum of the rule is 2; the phased network's moves wait for their step.)
    """
    g = free_graph(free)
    s = g.node[tuple(start.T)].astype(np.int64)
    tg = g.node[tuple(target.T)].astype(np.int64)
    lower = max(int(lower), 1)
    if lower >= upper:
        return RoutedPlan(None, None, (), 0)
    dist = (cell_distances(g, s), cell_distances(g, tg))
    if screen is not None and max_arcs is not None:
        trial = _network(free, g, dist, s, tg, lower, screen, _trees(g, screen, s, tg),
                         not following)  # fmt: skip
        if trial.n_arcs > SCREEN_FACTOR * max_arcs:
            return RoutedPlan(None, None, (), 0)
    routes = route_mask(g, s, tg, lower, following=following)
    if routes is None:
        return RoutedPlan(None, None, (), 0)
    trees = _trees(g, routes, s, tg)
    budget = _Budget(max_arcs, None if time_limit is None else time.perf_counter() + time_limit)
    return _search(free, g, dist, s, tg, routes, trees, following, lower, upper, budget)


@dataclass
class _Budget:
    """What the search may spend: arcs (deterministic) and a deadline (perf_counter)."""

    arcs: int | None
    deadline: float | None
    spent: int = 0
    per_arc: float = 0.0  # seconds per arc of the last max flow

    def allows(self, n_arcs: int) -> bool:
        if self.arcs is not None and self.spent + n_arcs > self.arcs:
            return False
        if self.deadline is None:
            return True

        per_arc = self.per_arc or FLOW_SECONDS_PER_ARC
        return time.perf_counter() + per_arc * n_arcs < self.deadline


def _search(free, g, dist, s, tg, routes, trees, following, lower, upper, budget: _Budget):
    """Try the makespans in the order of :func:`routed_plan`; solve the best's plan."""

    lo, hi = lower, upper
    slack = -(-lower // 32)
    tried: list[int] = []
    best = None
    while lo < hi:
        if not tried:
            T = lo if following else min(lo + slack, hi - 1)
        elif best is not None and len(tried) == 1:
            T = lo
        elif best is None:
            T = min(tried[-1] + slack * 2 ** len(tried), hi - 1)
        else:
            T = (lo + hi) // 2
        net = _network(free, g, dist, s, tg, T, routes, trees, not following)
        if not budget.allows(net.n_arcs):
            break
        budget.spent += net.n_arcs
        tried.append(T)
        t0 = time.perf_counter()
        flows = arc_flows(net)
        budget.per_arc = (time.perf_counter() - t0) / max(net.n_arcs, 1)
        if flows is None:
            lo = T + 1
            continue
        best, hi = (net, flows), T
    if best is None:
        return RoutedPlan(None, None, tuple(tried), budget.spent)
    net, flows = best
    return RoutedPlan(_read_plan(net, flows, trees, s), net.T, tuple(tried), budget.spent)
