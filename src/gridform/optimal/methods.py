"""``method="optimal"`` and ``method="auto"``: the exact model on top of the pipeline.

Both start from the pipeline's plan (assignment, paths, balancing, DES schedule):
it is valid and complete and gives the upper bound ``U`` (its makespan). The
lower bound ``L`` is the visit-count bound (:mod:`gridform.optimal.bounds`: how
many agents each cell can pass in time, a max flow on the grid), at least the
bottleneck distance. Then:

1. **following=True** — the makespans ``L .. U`` are decided by a max flow
   (:mod:`gridform.optimal.flow`, polynomial): the optimum, proven.
2. **the paper's rule** — first the *phased* max flow
   (:func:`~gridform.optimal.network.time_network` with ``phased=True``): agents
   leave a cell only at the steps of its chequerboard colour, so every flow is a
   plan of the rule, found in polynomial time; its shortest plan, re-timed by the
   DES engine, is often far shorter than the pipeline's (and it was never longer
   than the re-timed following optimum on the shape changes, which it replaced).
   Then the following optimum, decided by the max flow, may raise ``L`` (every
   plan of the rule is one of following), and the SAT model decides the
   makespans from ``L`` below the best plan.
3. at the optimal makespan, the least sum of costs (HiGHS).

When the full network at the bound is bigger than the flow cap (``auto``:
:data:`AUTO_FLOW_ARCS`, or :data:`AUTO_FLOW_ARCS_PER_AGENT` per agent when that is
more; ``optimal``: :data:`AUTO_FLOW_ARCS`), both first, under ``following=True``,
repair windows of the pipeline's plan exactly (:mod:`gridform.optimal.window`: the
late agents and those around them, re-planned by a max flow among the others'
reserved cells), ``auto`` up to :data:`AUTO_WINDOW_ARCS` arcs
(:data:`AUTO_WINDOW_EACH` a window); then, if the plan is still above the bound,
they solve the *routed* max flow (:mod:`gridform.optimal.routed`: the moves of the
visit-count bound's static flow, the packed blocks as queues), ``auto`` up to
:data:`AUTO_ROUTED_ARCS` arcs or :data:`AUTO_ROUTED_ARCS_PER_STEP` per agent-step of
the plan it tries to shorten, whichever is more. A plan at the bound ends the search. ``auto``
also solves the routed flow last, from the bound it has proven, when its capped
searches (the flow up to the cap, the SAT model up to :data:`AUTO_MAX_ARCS`) leave
the plan above that bound: the optimum lies at makespans whose full networks are
too big, the routed ones usually are not (den312d, a 64-agent block under the rule:
212 -> 132 steps against a bound of 130; a 144-agent block with following: 206 ->
116 against 113, where the full flow proves 116 optimal).

``auto`` runs the static flows (the visit-count bounds, the routed flow) only on
free-cell graphs of at most :data:`AUTO_STATIC_ARCS` arcs (or the flow cap, when
that is more; :func:`static_arcs`): a 64^3 volume has 1.8 million, and each of
its static flows took seconds. Beyond it, ``auto`` keeps the pipeline's plan and
bound (the bottleneck distance; 2-D with following: after the windowed repairs).
Network sizes count ``2 dims + 1`` arcs a node (3-D: seven).

``"optimal"`` does all of it, limited only by ``time_limit``. ``"auto"`` stays
cheap and deterministic: it tries only the makespans whose networks have at
most :data:`AUTO_MAX_ARCS` (SAT) or the flow cap (flow) arcs by a
size estimate (:func:`largest_makespan`), gives the SAT search :data:`AUTO_CONFLICTS`
conflicts, returns a plan already at the lower bound as it is, and minimises
the sum of costs only for models up to :data:`AUTO_SOC_ARCS` arcs, with
:data:`AUTO_NODES` branch-and-bound nodes.
Either is never worse than the pipeline's plan; a plan that replaces it is the
matrix engine's run of its own DES model
(:func:`~gridform.optimal.planner.model_of_trajectory`).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .._typing import BoolGrid, Cells, Trajectory
from ..costs import trajectory_costs
from ..des import run_engine
from ..exceptions import GridformError
from ..graph import free_graph
from ..limits import Deadline
from .bounds import StaticFlows, visit_bounds
from .network import cell_distances
from .planner import ExactResult, model_of_trajectory, solve_exact
from .routed import routed_plan
from .window import window_repair

__all__ = [
    "AUTO_CONFLICTS",
    "AUTO_FLOW_ARCS",
    "AUTO_FLOW_ARCS_PER_AGENT",
    "AUTO_MAX_ARCS",
    "AUTO_NODES",
    "AUTO_ROUTED_ARCS",
    "AUTO_ROUTED_ARCS_PER_STEP",
    "AUTO_SOC_ARCS",
    "AUTO_STATIC_ARCS",
    "AUTO_WINDOW_ARCS",
    "AUTO_WINDOW_EACH",
    "apply_method",
    "estimate_arcs",
    "largest_makespan",
    "static_arcs",
]

#: ``method="auto"`` runs the SAT model up to this many (estimated) arcs
AUTO_MAX_ARCS = 60_000

#: ``method="auto"`` runs the max flow up to this many (estimated) arcs (about 0.5 s
#: a network) ...
AUTO_FLOW_ARCS = 300_000

#: ... or this many per agent, when that is more: the pipeline's own time grows about
#: linearly in N (10,000 agents: 4-9 s), and auto's stays in proportion
#: (warehouse-large, 10,000 agents: one network of about 0.9 M arcs, 9 -> 7 steps, the
#: optimum, 4.5 -> 6.4 s on the shared machine)
AUTO_FLOW_ARCS_PER_AGENT = 100

#: the SAT conflicts ``method="auto"`` may spend (a deterministic budget: the same
#: plan on every machine); the 84 shape changes at N = 20 need at most 1,738
AUTO_CONFLICTS = 20_000

#: the arcs ``method="auto"`` may spend on the routed max flows (all makespans tried,
#: :mod:`gridform.optimal.routed`) when the full network is bigger than
#: :data:`AUTO_FLOW_ARCS`: room-64-64-8 with 400 agents needs one network of 175,000
#: arcs with following (0.4 s) and 273,000 under the rule (0.6-0.8 s); 500,000 took
#: den312d's 256-agent block to 2.5 s on the shared 2-core machine (three networks)
AUTO_ROUTED_ARCS = 350_000

#: ... or this many per agent-step of the plan it tries to shorten (its sum of costs,
#: the size of the pipeline's DES model and engine run), when that is more: the
#: 400-agent room-64-64-8 block of seed 1 under the rule (``bench_rule_blocks.py``)
#: needed one routed network of 749,000 arcs for its optimum, 684 steps against the
#: pipeline's 835 (8.9 s), and its plan has 184,666 agent-steps
AUTO_ROUTED_ARCS_PER_STEP = 5

#: the arcs ``method="auto"`` may spend on windowed repairs (``following=True``,
#: :mod:`gridform.optimal.window`) when the full network is bigger than the flow cap, in
#: all and on one window (about 1 s): warehouse-large with 5000 agents spends about
#: 630,000 on 10 -> 9 steps, the optimum; den520d with 5000 agents 829 on 18 -> 17, the
#: optimum; den520d_1000agents_3 1.25 M on 45 -> 44, the optimum, its largest window
#: 926,000; den520d with 10,000 agents 630,000 in 0.4 s on nothing (its optimum, 18, is
#: the pipeline's: the next window would have 1.4 M arcs)
AUTO_WINDOW_ARCS = 3_000_000
AUTO_WINDOW_EACH = 1_000_000

#: ``method="auto"`` minimises the sum of costs (HiGHS) only up to this many arcs
#: (about half a second), with at most this many branch-and-bound nodes
AUTO_SOC_ARCS = 2_500
AUTO_NODES = 200


#: ``method="auto"`` runs the visit-count bounds and the routed flow (each a static
#: max flow on the free-cell graph per makespan tried, up to about 16 of them) only when
#: that graph has at most this many arcs (:func:`static_arcs`), or the flow cap when it
#: is more. Every 2-D map of ``/work/shared/benchmarks`` has fewer (Berlin_1_256:
#: 237,700); a 64^3 volume has 1.8 M, whose static flow took 3.6 s each (1,000 drones,
#: fifteen of them: 57 s of a 62 s run, on the shared machine)
AUTO_STATIC_ARCS = 500_000


def _spans(free: BoolGrid, start: Cells, target: Cells) -> NDArray[np.float64]:
    """``ds(v) + dg(v)`` of every free cell a start and a target can reach."""

    g = free_graph(free)
    ds = cell_distances(g, g.node[tuple(start.T)])
    dg = cell_distances(g, g.node[tuple(target.T)])
    c = ds + dg
    return c[np.isfinite(c)]


def _arcs_at(c: NDArray[np.float64], T: int, dims: int = 2) -> int:
    """Estimated arcs at makespan ``T`` from the finite spans ``c`` (see below): a
    usable node has at most ``2 dims + 1`` arcs (five in 2-D, seven in 3-D)."""
    return int((2 * dims + 1) * np.clip(T - c + 1, 0, None).sum())


def static_arcs(free: BoolGrid) -> int:
    """The arcs of the static flow's graph (``gridform.optimal.bounds.static_flow``)
    on the free cells, about: a split arc per cell and ``2 dims`` moves.

    Parameters
    ----------
    free : (R, C) or (L, R, C) bool ndarray
        True on free cells.

    Examples
    --------
    >>> static_arcs(np.ones((4, 4), bool)), static_arcs(np.ones((4, 4, 4), bool))
    (80, 448)
    """
    return int(np.count_nonzero(free)) * (2 * free.ndim + 1)


def _largest_at(c: NDArray[np.float64], max_arcs: int, dims: int = 2) -> int:
    """The largest ``T`` with ``_arcs_at(c, T, dims) <= max_arcs`` (it grows with ``T``)."""
    lo, hi = 0, int(max_arcs) + int(c.max(initial=0)) + 1  # the estimate at hi is too big
    while lo < hi - 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if _arcs_at(c, mid, dims) <= max_arcs else (lo, mid)
    return lo


def estimate_arcs(free: BoolGrid, start: Cells, target: Cells, T: int) -> int:
    """The number of arcs of the pruned network of makespan ``T``, without building it.

    A cell ``v`` is usable at the steps ``ds(v) .. T - dg(v)``; each usable node has
    at most five arcs (3-D: seven). Costs two BFS.

    Parameters
    ----------
    free : (R, C) or (L, R, C) bool ndarray
        True on free cells.
    start : (N, 2) int array
        The agents' cells.
    target : (N, 2) int array
        The target cells.
    T : int
        The makespan.

    Examples
    --------
    >>> estimate_arcs(np.ones((1, 3), bool), np.array([[0, 0]]), np.array([[0, 2]]), 2)
    15
    >>> estimate_arcs(np.ones((1, 1, 3), bool), np.array([[0, 0, 0]]), np.array([[0, 0, 2]]), 2)
    21
    """
    return _arcs_at(_spans(free, start, target), T, free.ndim)


def largest_makespan(free: BoolGrid, start: Cells, target: Cells, max_arcs: int) -> int:
    """The largest ``T`` whose network has at most ``max_arcs`` (estimated) arcs.

    Parameters
    ----------
    free : (R, C) bool ndarray
        True on free cells.
    start : (N, 2) int array
        The agents' cells.
    target : (N, 2) int array
        The target cells.
    max_arcs : int
        The largest number of arcs allowed.

    Examples
    --------
    >>> largest_makespan(np.ones((1, 3), bool), np.array([[0, 0]]), np.array([[0, 2]]), 15)
    2
    """
    return _largest_at(_spans(free, start, target), max_arcs, free.ndim)


def _as_plan(plan, traj: Trajectory, method: str, lb: int, soc_opt: bool, seconds: float):
    """A :class:`TransitionPlan` from a trajectory: its model, run by the engine."""
    model = model_of_trajectory(traj)
    run, used = run_engine(model, following=plan.following, engine=plan.engine)
    if run.status != "done":  # pragma: no cover - see gridform.optimal.flow
        raise GridformError("internal error: the engine stopped on an exact plan's model")
    new = run.trajectory
    metrics = replace(
        plan.metrics,
        **trajectory_costs(new),
        lb_makespan=lb,
        method=method,
        optimal=len(new) - 1 <= lb,
        soc_optimal=soc_opt,
        t_exact=plan.metrics.t_exact + seconds,
    )
    return replace(
        plan,
        assigned=new[-1].copy(),
        paths=model.paths,
        model=model,
        trajectory=new,
        metrics=metrics,
        engine=used,
    )


def _mark(plan, method: str, lb: int, soc_opt: bool, seconds: float):
    m = plan.metrics
    lb = max(m.lb_makespan, min(lb, m.makespan))
    metrics = replace(
        m,
        method=method,
        lb_makespan=lb,
        optimal=m.makespan <= lb,
        soc_optimal=soc_opt,
        t_exact=m.t_exact + seconds,
    )
    return replace(plan, metrics=metrics)


def apply_method(plan, *, method: str, time_limit: float | None):
    """Improve a complete pipeline ``plan`` with the exact model (see the module doc).

    Parameters
    ----------
    plan : TransitionPlan
        A complete (``status == "done"``) pipeline plan.
    method : {'auto', 'optimal'}
        ``auto``: deterministic budgets; ``optimal``: search until proven or
        ``time_limit``.
    time_limit : float or None
        Seconds for the exact model in all.
    """
    t0 = time.perf_counter()
    m = plan.metrics
    if plan.status != "done":
        return plan
    free = ~plan.obstacles
    auto = method == "auto"
    if auto and m.makespan <= m.lb_makespan:
        # already at the bound: auto adds no time (the SoC stage is for the plans
        # it replaces, and for "optimal")
        return _mark(plan, method, m.lb_makespan, False, 0.0)
    flow_cap = max(AUTO_FLOW_ARCS, AUTO_FLOW_ARCS_PER_AGENT * len(plan.start))
    if auto and static_arcs(free) > max(AUTO_STATIC_ARCS, flow_cap):
        return _without_static(plan, free, _left(time_limit, t0), t0)
    deadline = Deadline.after(time_limit)
    # the visit-count bounds (cheap: a max flow on the grid per makespan tried)
    flows: StaticFlows = {}  # the flow at each bound, to screen the routed flow with
    bounds = visit_bounds(free, plan.start, plan.target, lower=m.lb_makespan,
                          upper=m.makespan, rule=not plan.following,
                          deadline=deadline, flows=flows)  # fmt: skip
    lb_f, lb = bounds[0], bounds[-1]
    if (auto and m.makespan <= lb) or deadline.expired():  # at the bound, or out of time
        return _mark(plan, method, lb, False, time.perf_counter() - t0)
    # auto looks only at makespans whose networks are small enough (estimated)
    big = 1 << 30
    spans, dims = _spans(free, plan.start, plan.target), free.ndim
    t_flow = _largest_at(spans, flow_cap, dims) if auto else big
    t_sat = _largest_at(spans, AUTO_MAX_ARCS, dims) if auto else big
    best, routed = plan, False
    if _arcs_at(spans, lb, dims) > (flow_cap if auto else AUTO_FLOW_ARCS):
        # too big a network for a quick max flow: windows (optimal/window.py), then
        # the routed flow (optimal/routed.py)
        if plan.following and dims == 2:  # windows of the plan, re-planned exactly (2-D)
            best, lb = _windowed(best, free, lb, auto, _left(time_limit, t0))
        if best.metrics.makespan > lb:
            screen = flows.get((lb, plan.following))
            best, routed = _routed(best, free, lb, _routed_arcs(best) if auto else None,
                                   _left(time_limit, t0), screen), True  # fmt: skip
        if best.metrics.makespan <= lb:
            return _mark(best, method, lb, False, time.perf_counter() - t0)
    if auto and t_flow < lb_f:
        return _mark(best, method, lb, False, time.perf_counter() - t0)
    if not plan.following:
        best = _phased(best, free, lb, _left(time_limit, t0), t_flow)
        if best.metrics.makespan > lb:  # the following optimum may raise the bound
            lb = _following_bound(best, free, lb, _left(time_limit, t0), t_flow)
    budget: dict = {}
    t_top = t_flow if plan.following else t_sat
    if auto:
        budget = {"conflicts": AUTO_CONFLICTS, "nodes": AUTO_NODES}
        if _arcs_at(spans, best.metrics.makespan, dims) > AUTO_SOC_ARCS:
            budget["sum_of_costs_solver"] = None
        if t_top < lb:  # no exact search fits
            best = _mark(best, method, lb, False, time.perf_counter() - t0)
            return best if routed else _routed_above(best, free, _left(time_limit, t0))
    left = _left(time_limit, t0)
    if _out_of_time(left):
        return _mark(best, method, lb, False, time.perf_counter() - t0)
    res = solve_exact(
        free,
        plan.start,
        plan.target,
        following=plan.following,
        lower=lb,
        # below the best plan, and at it for the SoC stage (auto: small networks only)
        upper=min(best.metrics.makespan, t_top) + 1,
        time_limit=left,
        **budget,
    )
    out = _better_of(best, res, method, max(lb, res.lb_makespan), time.perf_counter() - t0)
    return out if routed or not auto else _routed_above(out, free, _left(time_limit, t0))


def _without_static(plan, free: BoolGrid, time_limit: float | None, t0: float):
    """``auto`` on a free-cell graph too big for its static flows (:data:`AUTO_STATIC_ARCS`):
    no visit-count bound (the plan's bound stays the pipeline's, the bottleneck
    distance), no routed flow, and no full network, which is bigger still; with
    following on a 2-D map, the windowed repairs within their arc budgets (the
    windows of :mod:`gridform.optimal.window` are 2-D)."""
    lb = plan.metrics.lb_makespan
    best = plan
    if plan.following and free.ndim == 2:
        best, lb = _windowed(plan, free, lb, True, time_limit)
    return _mark(best, "auto", lb, False, time.perf_counter() - t0)


def _routed_above(plan, free: BoolGrid, time_limit: float | None):
    """``auto``, when the exact searches that fit its budgets leave ``plan`` above its
    proven bound: the routed max flow from that bound (within :func:`_routed_arcs`),
    whose networks are far smaller than the full ones that did not fit."""
    m, t0 = plan.metrics, time.perf_counter()
    if m.makespan <= m.lb_makespan or _out_of_time(time_limit):
        return plan
    best = _routed(plan, free, m.lb_makespan, _routed_arcs(plan), time_limit)
    return _mark(best, m.method, m.lb_makespan, m.soc_optimal and best is plan,
                 time.perf_counter() - t0)  # fmt: skip


#: what :func:`_left` gives once the time is up (the solvers take a positive limit);
#: a stage given no more than this does not start (:func:`_out_of_time`)
_NO_TIME_LEFT = 1e-3


def _left(time_limit: float | None, t0: float) -> float | None:
    """What is left of ``time_limit`` seconds since ``t0`` (None: no limit)."""
    if time_limit is None:
        return None
    return max(time_limit - (time.perf_counter() - t0), _NO_TIME_LEFT)


def _out_of_time(time_limit: float | None) -> bool:
    """Is a stage given ``time_limit`` (from :func:`_left`) out of time before it starts?"""
    return time_limit is not None and time_limit <= _NO_TIME_LEFT


def _better_of(best, res: ExactResult, method: str, lb: int, seconds: float):
    """The exact result if it is better than ``best`` (makespan, then SoC), else ``best``."""
    m = best.metrics
    no_better = res.trajectory is None or (
        res.makespan == m.makespan
        and (res.sum_of_costs is None or res.sum_of_costs >= m.sum_of_costs)
    )
    if no_better:
        soc_opt = bool(
            res.soc_optimal and res.sum_of_costs is not None and m.sum_of_costs <= res.sum_of_costs
        )
        return _mark(best, method, lb, soc_opt, seconds)
    assert res.trajectory is not None
    return _as_plan(best, res.trajectory, method, lb, res.soc_optimal, seconds)


def _flow_search(best, free: BoolGrid, lower: int, time_limit: float | None, top: int, **kw):
    """The max-flow search over the makespans from ``lower`` below ``best``'s, up to ``top``.

    None when that range is empty. ``kw`` goes to :func:`solve_exact` (``phased``,
    ``read_plan``).
    """
    upper = min(best.metrics.makespan, top + 1)
    if upper <= lower or _out_of_time(time_limit):
        return None
    return solve_exact(
        free,
        best.start,
        best.target,
        following=True,
        lower=lower,
        upper=upper,
        time_limit=time_limit,
        sum_of_costs_solver=None,
        **kw,
    )


def _following_bound(best, free: BoolGrid, lower: int, time_limit: float | None, top: int) -> int:
    """A lower bound of the rule from following=True: its optimum, if above ``lower``.

    Every plan of the rule is one of following=True, so the max flow's optimum
    bounds the rule's. No plan is read off.
    """
    res = _flow_search(best, free, lower, time_limit, top, read_plan=False)
    return lower if res is None else max(lower, res.lb_makespan)


def _routed_arcs(plan) -> int:
    """``auto``'s arc budget for the routed flows that try to shorten ``plan``:
    :data:`AUTO_ROUTED_ARCS`, or :data:`AUTO_ROUTED_ARCS_PER_STEP` per agent-step of
    the plan when that is more (deterministic: the plan's own size)."""
    return max(AUTO_ROUTED_ARCS, AUTO_ROUTED_ARCS_PER_STEP * int(plan.metrics.sum_of_costs))


def _routed(best, free: BoolGrid, lower: int, max_arcs: int | None, time_limit: float | None,
            screen=None):  # fmt: skip
    """The plan of the routed max flow (:mod:`gridform.optimal.routed`), if shorter
    (``screen``: the bound's OR-Tools flow on the grid edges, as for ``routed_plan``)."""
    if _out_of_time(time_limit):
        return best
    res = routed_plan(free, best.start, best.target, following=best.following, lower=lower,
                      upper=best.metrics.makespan, max_arcs=max_arcs, time_limit=time_limit,
                      screen=None if screen is None else screen > 0)  # fmt: skip
    if res.trajectory is None:
        return best
    cand = _as_plan(best, res.trajectory, best.metrics.method, lower, False, 0.0)
    return cand if cand.metrics.makespan < best.metrics.makespan else best


def _windowed(best, free: BoolGrid, lower: int, auto: bool, time_limit: float | None):
    """The windowed repair of ``best`` (:mod:`gridform.optimal.window`) if shorter, and
    the lower bound (raised when a window was the whole instance); ``auto``: within
    :data:`AUTO_WINDOW_ARCS` and :data:`AUTO_WINDOW_EACH`."""

    if _out_of_time(time_limit):
        return best, lower
    caps = (AUTO_WINDOW_ARCS, AUTO_WINDOW_EACH) if auto else (None, None)
    rep = window_repair(free, best.trajectory, lower=lower, max_arcs=caps[0],
                        window_arcs=caps[1], time_limit=time_limit)  # fmt: skip
    if rep.makespan >= best.metrics.makespan:
        return best, rep.lb_makespan
    return _as_plan(best, rep.trajectory, best.metrics.method, lower, False, 0.0), rep.lb_makespan


def _phased(best, free: BoolGrid, lb: int, time_limit: float | None, top: int):
    """The shortest plan of the phased networks, re-timed under the rule, if shorter.

    In a phased network (:func:`~gridform.optimal.network.time_network`) an agent
    leaves a cell only at the steps of the cell's colour on the chequerboard, so
    no cell is entered in the step it is left: every flow is a plan of the paper's
    rule, found in polynomial time. Agents that move on keep their pace (the
    colour alternates as they go); a wait lasts an even number of steps. Dense
    groups, which a schedule of shortest paths serialises one after the other,
    then move as trains with one free cell between agents.
    """
    res = _flow_search(best, free, lb, time_limit, top, phased=True)
    if res is None or res.trajectory is None:
        return best
    cand = _as_plan(best, res.trajectory, best.metrics.method, lb, False, 0.0)
    return cand if cand.metrics.makespan < best.metrics.makespan else best
