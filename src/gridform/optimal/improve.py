"""``method="optimal"`` and ``method="auto"``: the exact model on top of the pipeline.

Both start from the pipeline's plan (assignment, paths, balancing, DES schedule):
it is valid and complete, gives the upper bound ``U`` (its makespan) and the
lower bound ``L`` (the bottleneck distance). If ``U == L`` it is optimal and
returned as it is. Otherwise:

* ``"optimal"`` asks the exact model (:func:`~gridform.optimal.planner.solve_exact`)
  for ``T = L .. U-1``; the first ``T`` with a plan is the optimum. If the time
  runs out, the best plan so far is returned with ``metrics.optimal = False`` and
  the proven bound in ``metrics.lb_makespan``.
* ``"auto"`` does the same where the model is small enough to be proven quickly
  (:data:`AUTO_MAX_ARCS` arcs at ``T = U - 1``; measured: see
  ``docs/benchmarks.md``). On larger instances it runs a *neighbourhood search*
  instead: the exact model restricted to the cells within :data:`NEIGHBOURHOOD`
  steps of the cells the pipeline's plan uses, for ``T = U-1, U-2, ...`` while a
  plan exists and time is left. Each success is a valid, shorter plan; the
  search is exact inside the neighbourhood, not globally (``optimal`` is then
  False unless ``T`` reaches ``L``).

Either way the result is never worse than the pipeline's plan, and its
trajectory is the matrix engine's run of its DES model
(:func:`~gridform.optimal.planner.model_of_trajectory`).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.ndimage import binary_dilation

from .._typing import BoolGrid, Trajectory
from ..exceptions import GridformError
from .planner import ExactResult, model_of_trajectory, run_model, solve_exact

__all__ = [
    "AUTO_CONFLICTS",
    "AUTO_MAX_ARCS",
    "AUTO_NODES",
    "AUTO_SOC_ARCS",
    "NEIGHBOURHOOD",
    "improve_plan",
]

#: ``method="auto"`` proves the optimum with the whole model up to this many arcs
#: (at ``T = U - 1``); larger instances get the neighbourhood search
AUTO_MAX_ARCS = 60_000

#: the SAT conflicts ``method="auto"`` may spend on one search (a deterministic
#: budget: the same plan on every machine); the 84 shape changes at N = 20 need at
#: most 1,738 (docs/benchmarks.md)
AUTO_CONFLICTS = 20_000

#: ``method="auto"`` minimises the sum of costs (HiGHS) only up to this many arcs
#: (about half a second), with at most this many branch-and-bound nodes
AUTO_SOC_ARCS = 2_500
AUTO_NODES = 200

#: ``method="auto"`` on large instances: the neighbourhood of the pipeline's plan
#: the exact model is restricted to (steps from a cell the plan uses)
NEIGHBOURHOOD = 2


def _exact_to_plan(plan, traj: Trajectory, res: ExactResult, method: str, seconds: float):
    """A :class:`TransitionPlan` from an exact trajectory: its model, run by the engine."""
    from ..transition import _arrival_metrics

    model = model_of_trajectory(traj)
    run, used = run_model(model, following=plan.following, engine=plan.engine)
    if run.status != "done" or len(run.trajectory) > len(traj):  # pragma: no cover
        raise GridformError("internal error: the engine did not reproduce an exact plan")
    new = run.trajectory
    soc, waiting, moves = _arrival_metrics(new)
    m = plan.metrics
    metrics = replace(
        m,
        makespan=len(new) - 1,
        sum_of_costs=soc,
        waiting_steps=waiting,
        moves=moves,
        lb_makespan=max(m.lb_makespan, res.lower_bound),
        method=method,
        optimal=len(new) - 1 <= max(m.lb_makespan, res.lower_bound),
        soc_optimal=bool(res.soc_optimal and res.soc is not None and soc <= res.soc),
        t_exact=m.t_exact + seconds,
    )
    return replace(
        plan,
        targets=new[-1].copy(),
        paths=model.paths,
        model=model,
        trajectory=new,
        metrics=metrics,
        engine=used,
    )


def _neighbourhood(traj: Trajectory, free: BoolGrid, radius: int) -> BoolGrid:
    used = np.zeros(free.shape, dtype=bool)
    cells = traj.reshape(-1, 2)
    used[cells[:, 0], cells[:, 1]] = True
    return binary_dilation(used, iterations=radius, mask=free) & free


def improve_plan(
    plan,
    *,
    method: str,
    time_limit: float | None,
    backend: str = "sat",
    max_arcs: int = AUTO_MAX_ARCS,
):
    """Improve a complete pipeline ``plan`` with the exact model (see the module doc)."""
    t0 = time.perf_counter()
    m = plan.metrics
    if plan.status != "done":
        return plan
    free = ~plan.obstacles
    whole = method == "optimal"
    budget: dict = {}
    if not whole:
        from .network import time_network

        net = time_network(free, plan.start, plan.target, m.makespan)
        whole = net.n_arcs <= max_arcs
        budget = {"conflicts": AUTO_CONFLICTS, "nodes": AUTO_NODES}
        if net.n_arcs > AUTO_SOC_ARCS:
            budget["soc_backend"] = None
    if m.makespan <= m.lb_makespan and not whole:
        return replace(plan, metrics=replace(m, method=method, optimal=True))
    if whole:
        # every makespan up to the pipeline's, and the least sum of costs at the first
        res = solve_exact(
            free,
            plan.start,
            plan.target,
            following=plan.following,
            lower=m.lb_makespan,
            upper=m.makespan + 1,
            time_limit=time_limit,
            backend=backend,
            **budget,
        )
        seconds = time.perf_counter() - t0
        no_better = res.trajectory is None or (
            res.makespan == m.makespan and (res.soc is None or res.soc >= m.sum_of_costs)
        )
        if no_better:
            lb = max(m.lb_makespan, min(res.lower_bound, m.makespan))
            soc_opt = res.soc_optimal and res.soc is not None and m.sum_of_costs <= res.soc
            metrics = replace(
                m,
                method=method,
                lb_makespan=lb,
                optimal=m.makespan <= lb,
                soc_optimal=bool(soc_opt),
                t_exact=m.t_exact + seconds,
            )
            return replace(plan, metrics=metrics)
        assert res.trajectory is not None
        return _exact_to_plan(plan, res.trajectory, res, method, seconds)
    return _local_search(plan, free, time_limit, backend, t0)


def _local_search(plan, free: BoolGrid, time_limit: float | None, backend: str, t0: float):
    # one conflicts budget for the whole search: deterministic
    used = 0
    """Shorter plans inside the neighbourhood of the incumbent's cells, while time is left."""
    best = plan
    while True:
        left = None if time_limit is None else time_limit - (time.perf_counter() - t0)
        T = best.metrics.makespan - 1
        if (left is not None and left <= 0) or T < best.metrics.lb_makespan:
            break
        if used >= AUTO_CONFLICTS:
            break
        keep = _neighbourhood(best.trajectory, free, NEIGHBOURHOOD)
        res = solve_exact(
            free,
            plan.start,
            plan.target,
            following=plan.following,
            lower=T,
            upper=T + 1,
            time_limit=left,
            conflicts=AUTO_CONFLICTS - used,
            backend=backend,
            soc_backend=None,
            keep=keep,
        )
        used += res.conflicts
        traj = res.trajectory
        if traj is None:
            break
        # inside a neighbourhood nothing is proven about the whole grid
        res = replace(res, lower_bound=best.metrics.lb_makespan, soc_optimal=False)
        best = _exact_to_plan(best, traj, res, "auto", 0.0)
    seconds = time.perf_counter() - t0
    m = best.metrics
    return replace(
        best,
        metrics=replace(
            m,
            method="auto",
            optimal=m.makespan <= m.lb_makespan,
            t_exact=plan.metrics.t_exact + seconds,
        ),
    )
