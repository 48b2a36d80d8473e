"""Formation transitions: the whole pipeline, returning a :class:`TransitionPlan`.

``plan_transition(start, target, obstacles)`` runs, as Section III describes:

1. **target assignment** — Kuhn–Munkres on L1 distances (open grid) or on BFS
   path lengths (with obstacles), :mod:`gridform.assignment`;
2. **path allocation** — shortest L1 / BFS paths, :mod:`gridform.paths`;
3. **path balancing** — tail exchanges at shared goal cells (and, ``safe``, start
   cells), :func:`gridform.paths.balance_paths`;
4. **trajectory scheduling** — the matrix model and the p-invariant LBFS
   dispatching, run by an engine of :mod:`gridform.des`.

Policies
--------
``policy="paper"`` is the paper's method exactly as written; it can deadlock
(Theorem 1 does not hold in general, see ``docs/completeness.md``), and the plan
then has ``status="deadlock"`` and a :class:`Deadlock` record.

``policy="safe"`` (the default) completes every transition whose targets are
reachable, and by default assigns targets by the *balanced* objective: among the
assignments with the shortest longest path, the least sum of cubed path lengths,
so that few agents have the longest path; this keeps makespans at or near the
lower bound. It runs the same framework and,
if the engine stops, *repairs* from the state where it stopped: a new assignment
from the agents' current cells to the same target set, new paths, balancing, a
new model, and the engine again, at most ``max_repairs`` times. If it is still
stuck, a *completion* phase that provably terminates finishes the job: while some
target cell t is free, take a shortest path from t to the nearest agent standing
on a non-target cell and shift the agents on that path one place towards t (each
agent only enters cells that were free at the previous step). Each such round
fills one more target and empties no target, so at most N rounds are needed.
The argument is written out in
``docs/completeness.md``.

Re-planning (``improve=K``, ``safe`` only, off by default): after a complete
schedule, the whole pipeline runs again from the agents' cells at steps
``round(i * LB / (K + 1))``, ``i = 1 .. K``, and a re-planned schedule replaces the
rest of the first when its makespan (then sum of costs) is smaller: agents that
fell behind on a crowded map get targets nearer to where they are. Every try is a
complete schedule, so the result is never worse than without it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ._typing import BoolGrid, Cells, Trajectory
from .assignment import (
    FieldCache,
    _BeyondCap,
    assign_targets,
    bfs_assignment,
    bfs_distance_field,
    bottleneck_assignment,
    check_workers,
    constrained_assignment,
    grid_graph,
    l1_cost_matrix,
)
from .des import DESModel, Wait, build_model, run_fast_engine, run_matrix_engine
from .exceptions import InvalidFormationError, InvalidInputError, InvalidObstaclesError
from .grid import _check_shape, as_cells, as_obstacles, default_grid_shape
from .paths import _descend, allocate_paths, balance_paths

__all__ = ["Deadlock", "TransitionMetrics", "TransitionPlan", "plan_transition"]

Policy = Literal["paper", "safe"]
Method = Literal["auto", "pipeline", "optimal"]
Engine = Literal["auto", "matrix", "fast"]

#: the fast engine is the default for models with more rules than this
FAST_ENGINE_ABOVE = 400


@dataclass(frozen=True)
class TransitionMetrics:
    """How good a transition schedule is, and how far from the lower bounds.

    ``makespan`` is the last step T; ``sum_of_costs`` the sum over agents of the
    step at which each reaches its final cell for good; ``waiting_steps`` the sum of
    steps agents spend waiting before arriving; ``moves`` the number of cell
    changes; ``lb_sum_of_costs`` the min-sum assignment cost (a lower bound of
    ``sum_of_costs``); ``lb_makespan`` the bottleneck assignment distance (a lower
    bound of ``makespan``); ``repairs`` and ``completion_rounds`` say how much the
    ``safe`` policy had to do; ``replans`` how many of the ``improve`` re-plans were
    kept; ``t_*`` are wall-clock seconds (all tries included).
    """

    makespan: int
    sum_of_costs: int
    waiting_steps: int
    moves: int
    lb_sum_of_costs: int
    lb_makespan: int
    balancing_swaps: int = 0
    repairs: int = 0
    completion_rounds: int = 0
    replans: int = 0
    t_assign: float = 0.0
    t_paths: float = 0.0
    t_model: float = 0.0
    t_engine: float = 0.0
    method: str = "pipeline"
    optimal: bool = False
    soc_optimal: bool = False
    t_exact: float = 0.0

    @property
    def t_total(self) -> float:
        return self.t_assign + self.t_paths + self.t_model + self.t_engine + self.t_exact

    @property
    def gap(self) -> float:
        """``makespan / lb_makespan`` (1.0 when both are 0): how far from the bound."""
        return self.makespan / self.lb_makespan if self.lb_makespan else 1.0


@dataclass(frozen=True)
class Deadlock:
    """Where a schedule stopped: the step and each waiting agent's reason."""

    step: int
    waits: tuple[Wait, ...]

    def describe(self) -> str:
        lines = [f"deadlock at step {self.step}:"]
        lines += ["  " + w.describe() for w in self.waits]
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class TransitionPlan:
    """A planned formation transition (see ``docs/architecture.md`` for every field).

    Examples
    --------
    >>> plan = plan_transition([[0, 0], [0, 1]], [[1, 0], [1, 1]], shape=(2, 2))
    >>> plan.status, plan.metrics.makespan, plan.trajectory.shape
    ('done', 1, (2, 2, 2))
    """

    shape: tuple[int, int]
    obstacles: BoolGrid
    start: Cells
    target: Cells
    targets: Cells
    paths: tuple[Cells, ...]
    model: DESModel | None
    trajectory: Trajectory
    status: str
    deadlock: Deadlock | None
    metrics: TransitionMetrics
    policy: str = "safe"
    following: bool = False
    engine: str = "fast"
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def done(self) -> bool:
        return self.status == "done"

    @property
    def n_agents(self) -> int:
        return int(len(self.start))

    def to_dict(self) -> dict[str, Any]:
        """The plan as a ``gridform/plan@1`` dict (see ``docs/formats.md``)."""
        from .io import plan_to_dict

        return plan_to_dict(self)

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Draw the plan (:func:`gridform.viz.plot_transition`)."""
        from .viz import plot_transition

        return plot_transition(self, ax=ax, **kwargs)

    def view(self, path: Any = None, *, overwrite: bool = False) -> Any:
        """Write the interactive HTML viewer of the plan (:func:`gridform.viz.viewer.view`)."""
        from .viz.viewer import view

        return view(self, path, overwrite=overwrite)


def _resolve_shape(start: Any, target: Any, obstacles: Any, shape: Any) -> tuple[int, int]:
    if shape is not None:
        return _check_shape(shape)
    for arr in (start, target, obstacles):
        a = np.asarray(arr) if arr is not None else None
        if a is not None and a.ndim == 2 and (a.dtype == np.bool_ or a.shape[1] != 2):
            return (int(a.shape[0]), int(a.shape[1]))
    n = len(np.asarray(start).reshape(-1, 2))
    return default_grid_shape(max(n, 1))


def _check_inputs(start: Any, target: Any, obstacles: Any, shape: Any):
    shape = _resolve_shape(start, target, obstacles, shape)
    s = as_cells(start, shape, name="start")
    t = as_cells(target, shape, name="target")
    if len(s) != len(t):
        raise InvalidFormationError(f"target has {len(t)} agents, start has {len(s)}")
    O = as_obstacles(obstacles, shape)
    for name, cells in (("start", s), ("target", t)):
        on = O[cells[:, 0], cells[:, 1]]
        if on.any():
            k = int(np.flatnonzero(on)[0])
            raise InvalidObstaclesError(
                f"{name} cell ({cells[k, 0]}, {cells[k, 1]}) of agent {k} is on an obstacle"
            )
    return shape, s, t, O


def _arrival_metrics(traj: Trajectory) -> tuple[int, int, int]:
    T = len(traj) - 1
    if T == 0:
        return 0, 0, 0
    changed = np.any(traj[1:] != traj[:-1], axis=2)  # (T, N)
    moves = int(changed.sum())
    any_move = changed.any(axis=0)
    last = T - np.argmax(changed[::-1], axis=0)  # last step with a change
    arrival = np.where(any_move, last, 0)
    soc = int(arrival.sum())
    waiting = int((arrival - changed.sum(axis=0)).sum())
    return soc, waiting, moves


@dataclass(frozen=True)
class _Settings:
    """What every pass of the pipeline of one :func:`plan_transition` call shares."""

    policy: str
    engine: str
    following: bool
    balance: bool
    objective: str
    max_repairs: int
    workers: int
    spread: bool


def _schedule(
    s: Cells,
    t: Cells,
    free: BoolGrid | None,
    opts: _Settings,
    cache: FieldCache | None = None,
):
    """One pass of the pipeline from cells ``s`` to the target set ``t``.

    ``cache``: the :class:`FieldCache` of an earlier pass to the same targets on the
    same free cells (a repair or re-plan), whose searches are reused.
    """
    policy, objective = opts.policy, opts.objective
    t0 = time.perf_counter()
    if cache is None or free is None:
        cache = FieldCache()
    if free is None:
        cost = l1_cost_matrix(s, t)
        perm = constrained_assignment(cost, t, objective=objective, start=s, cache=cache)
    else:
        perm, cost = bfs_assignment(
            free, s, t, objective=objective, cache=cache, workers=opts.workers
        )
    targets = t[perm]
    t1 = time.perf_counter()
    paths = allocate_paths(s, targets, free, cache=cache, target_index=perm, spread=opts.spread)
    swaps = 0
    if opts.balance:
        paths, swaps = balance_paths(paths, mode="safe" if policy == "safe" else "paper")
    t2 = time.perf_counter()
    model = build_model(paths, policy="lbfs-arrival" if policy == "safe" else "lbfs")
    t3 = time.perf_counter()
    result, use = _run_engine(model, following=opts.following, engine=opts.engine)
    t4 = time.perf_counter()
    times = (t1 - t0, t2 - t1, t3 - t2, t4 - t3)
    return cost, perm, paths, swaps, model, result, use, times, cache


def _complete_by_shifts(
    pos: Cells, t: Cells, free: BoolGrid
) -> tuple[list[NDArray[np.int64]], int]:
    """The completion phase: fill free targets one by one by shifting agents along a path.

    Returns the list of configurations after each step and the number of rounds.
    """
    pos = pos.copy()
    target_set = {(int(r), int(c)) for r, c in t}
    frames: list[NDArray[np.int64]] = []
    rounds = 0
    graph = grid_graph(free)
    while True:
        occupied = {(int(r), int(c)): n for n, (r, c) in enumerate(pos)}
        empty_targets = sorted(c for c in target_set if c not in occupied)
        if not empty_targets:
            return frames, rounds
        goal = empty_targets[0]
        dist = bfs_distance_field(free, goal, graph=graph)
        # nearest agent standing on a non-target cell (ties: agent index)
        cand = [
            (dist[r, c], n)
            for (r, c), n in occupied.items()
            if (r, c) not in target_set and np.isfinite(dist[r, c])
        ]
        _, a = min(cand)
        # the path from the agent down the distance field to the goal, goal first
        path = [(int(r), int(c)) for r, c in _descend(dist, pos[a])[::-1]]
        on_path = [(i, occupied[cell]) for i, cell in enumerate(path) if cell in occupied]
        # agent j (j-th on the path from the goal) moves to slot i_{j-1}; the first to 0
        slots = {n: (on_path[j - 1][0] if j else 0) for j, (_, n) in enumerate(on_path)}
        where = {n: i for i, n in on_path}
        while any(where[n] != slots[n] for n in where):
            occ_prev = {(int(r), int(c)) for r, c in pos}
            for n in where:
                if where[n] != slots[n]:
                    nxt = path[where[n] - 1]
                    if nxt not in occ_prev:
                        where[n] -= 1
                        pos[n] = nxt
            frames.append(pos.copy())
        rounds += 1


def _finish(
    result: Any,
    t: Cells,
    free_all: BoolGrid,
    t_acc: list[float],
    opts: _Settings,
    cache: FieldCache | None = None,
) -> tuple[Trajectory, str, tuple[Wait, ...], int, int]:
    """Repair (``safe``) a schedule that stopped, then complete it if still stuck.

    Returns the trajectory, status, waits, repairs and completion rounds; adds the
    times spent to ``t_acc``. ``cache`` as for :func:`_schedule`.
    """
    traj, status, waits = result.trajectory, result.status, result.waits
    repairs = rounds = 0
    if status != "deadlock" or opts.policy != "safe":
        return traj, status, waits, repairs, rounds
    while status == "deadlock" and repairs < opts.max_repairs:
        repairs += 1
        _, _, _, _, _, res2, _, tm, _ = _schedule(traj[-1], t, free_all, opts, cache)
        for k in range(4):
            t_acc[k] += tm[k]
        traj = np.concatenate([traj, res2.trajectory[1:]], axis=0)
        status, waits = res2.status, res2.waits
    if status == "deadlock":
        tc = time.perf_counter()
        frames, rounds = _complete_by_shifts(traj[-1], t, free_all)
        if frames:
            traj = np.concatenate([traj, np.array(frames, dtype=np.int64)], axis=0)
        t_acc[3] += time.perf_counter() - tc
        status, waits = "done", ()
    return traj, status, waits, repairs, rounds


def _better(a: Trajectory, b: Trajectory) -> bool:
    """Is trajectory ``a`` better than ``b``: shorter makespan, then smaller SoC?"""
    if len(a) != len(b):
        return len(a) < len(b)
    return _arrival_metrics(a)[0] < _arrival_metrics(b)[0]


def plan_transition(
    start: Any,
    target: Any,
    obstacles: Any = None,
    *,
    shape: tuple[int, int] | None = None,
    policy: Policy = "safe",
    engine: Engine = "auto",
    following: bool = False,
    distance: Literal["auto", "l1", "bfs"] = "auto",
    balance: bool = True,
    objective: Literal["auto", "sum", "bottleneck", "balanced"] = "auto",
    max_repairs: int = 3,
    improve: int = 0,
    workers: int = 1,
    spread: bool = False,
    method: Method | None = None,
    time_limit: float | None = None,
) -> TransitionPlan:
    """Plan a collision-free transition from formation ``start`` to ``target``.

    Parameters
    ----------
    start, target : array_like
        Binary formation matrices F^(s), F^(t) or ``(N, 2)`` arrays of cells.
        ``target`` is a set of cells: which agent takes which is the assignment.
    obstacles : array_like, optional
        The obstacle matrix O (or ``(K, 2)`` cells).
    shape : (int, int), optional
        Grid shape; by default the shape of a matrix argument, else ``(2N+1, 2N+1)``.
    policy : {'safe', 'paper'}
        ``paper``: the paper's method as written (may deadlock). ``safe``: the same
        framework with start-cell balancing, repair and completion; always done.
    engine : {'auto', 'matrix', 'fast'}
        Which engine runs the model; both give identical trajectories. ``auto``
        uses the matrix engine up to ``FAST_ENGINE_ABOVE`` rules.
    following : bool
        ``False`` (the paper's rule): enter only cells free at the previous step.
        ``True``: standard MAPF semantics (following allowed, swaps not).
    distance : {'auto', 'l1', 'bfs'}
        Distances for the assignment; ``auto`` is L1 without obstacles, BFS with.
    balance : bool
        Run path balancing.
    objective : {'auto', 'sum', 'bottleneck', 'balanced'}
        Target assignment objective. ``sum``: Kuhn–Munkres min-sum (the paper's).
        ``bottleneck``: min-sum among the assignments whose longest path is as short
        as possible (better makespans). ``balanced``: the same longest path, and
        among those the least sum of cubed lengths, so fewer agents have the
        longest path (shorter makespans on crowded maps, a slightly larger total;
        see :func:`~gridform.assignment.constrained_assignment`). ``auto``: ``sum``
        for ``policy="paper"``, ``balanced`` for ``safe``.
    max_repairs : int
        ``safe`` only: how many times to re-plan from a stopped state before the
        completion phase.
    improve : int
        ``safe`` only: after a complete schedule, re-plan up to this many times from
        the state at steps ``round(i * LB / (improve + 1))``, ``i = 1 .. improve``
        (``LB`` = the makespan lower bound), and keep a re-planned schedule when its
        makespan (then sum of costs) is smaller. A re-plan is the whole pipeline
        from where the agents are, so agents that fell behind get nearer targets;
        it pays off on crowded maps. No (further) re-plan is tried once the makespan
        is within one step or 5 % of the lower bound. Default 0.
    workers : int
        Threads for the BFS searches and assignments on maps (``-1``: every CPU).
        The plan does not depend on it. Default 1.
    spread : bool
        BFS paths only: where several neighbours are one step closer to the
        target, take the one the fewest paths have used so far, so the traffic
        spreads over parallel corridors (see
        :func:`~gridform.paths.allocate_paths`). The paths stay shortest. Default
        False (the fixed order up, down, left, right);
        :func:`~gridform.solve.solve_unlabeled` turns it on.
    method : {'auto', 'pipeline', 'optimal'}, optional
        ``pipeline``: the steps above (assignment, paths, balancing, the DES
        schedule); the only method of ``policy="paper"`` (its default).
        ``optimal``: the pipeline's plan, then the exact time-expanded model
        (:mod:`gridform.optimal`) for every shorter makespan down to the lower
        bound, and the least sum of costs at the optimum: the makespan is proven
        optimal (``metrics.optimal``) unless ``time_limit`` runs out first.
        ``auto`` (the default of ``safe``): the same where the model is small
        enough (a size estimate), within a deterministic budget of solver work,
        so the same plan on every machine; a plan already at the lower bound is
        returned at once (see :mod:`gridform.optimal.improve`). Neither is ever worse than the
        pipeline's plan; both give plans whose ``model`` is the DES model of
        their paths, dispatched in the plan's order.
    time_limit : float, optional
        Seconds for the exact model of ``optimal`` or ``auto`` (default: none).
        The pipeline itself is not limited. A limit that is reached makes the
        result depend on the machine's speed; it is always valid.

    Returns
    -------
    TransitionPlan

    Raises
    ------
    InvalidFormationError, InvalidObstaclesError, InvalidInputError
        Malformed or inconsistent input (the message names the argument).
    InfeasibleTransitionError
        A target cell cannot be reached.

    Examples
    --------
    Five agents from the paper's V to a line:

    >>> from gridform.grid import shape_formation
    >>> plan = plan_transition(shape_formation("v", 5), shape_formation("line", 5))
    >>> plan.status, plan.metrics.makespan >= plan.metrics.lb_makespan
    ('done', True)
    """
    if policy not in ("paper", "safe"):
        raise InvalidInputError(f"policy must be 'paper' or 'safe', got {policy!r}")
    use_method = _check_method(method, policy, time_limit)
    if engine not in ("auto", "matrix", "fast"):
        raise InvalidInputError(f"engine must be 'auto', 'matrix' or 'fast', got {engine!r}")
    if distance not in ("auto", "l1", "bfs"):
        raise InvalidInputError(f"distance must be 'auto', 'l1' or 'bfs', got {distance!r}")
    if not isinstance(following, (bool, np.bool_)):
        raise InvalidInputError(f"following must be True or False, got {following!r}")
    if not isinstance(spread, (bool, np.bool_)):
        raise InvalidInputError(f"spread must be True or False, got {spread!r}")
    if isinstance(max_repairs, bool) or not isinstance(max_repairs, (int, np.integer)):
        raise InvalidInputError(f"max_repairs must be an integer, got {max_repairs!r}")
    if objective not in ("auto", "sum", "bottleneck", "balanced"):
        raise InvalidInputError(
            f"objective must be 'auto', 'sum', 'bottleneck' or 'balanced', got {objective!r}"
        )
    if objective == "auto":
        objective = "sum" if policy == "paper" else "balanced"
    if max_repairs < 0:
        raise InvalidInputError(f"max_repairs must be >= 0, got {max_repairs}")
    if isinstance(improve, bool) or not isinstance(improve, (int, np.integer)) or improve < 0:
        raise InvalidInputError(f"improve must be an integer >= 0, got {improve!r}")
    workers = check_workers(workers)
    if policy == "paper":
        improve = 0
    shape, s, t, O = _check_inputs(start, target, obstacles, shape)
    if distance == "l1" and O.any():
        raise InvalidInputError("distance='l1' cannot be used with obstacles; use 'bfs' or 'auto'")
    use_bfs = distance == "bfs" or (distance == "auto" and bool(O.any()))
    free = ~O if use_bfs else None

    opts = _Settings(
        policy, engine, bool(following), balance, objective, max_repairs, workers, bool(spread)
    )
    cost, _perm, paths, swaps, model, result, used, times, cache = _schedule(s, t, free, opts)
    opts = replace(opts, engine=used)  # the later passes use the engine the first chose
    # lower bounds from the cost matrix (exact distances or lower bounds of them)
    minsum = cache.minsum if cache.minsum is not None else assign_targets(cost, t, start=s)
    lb_sum = int(round(cost[np.arange(len(s)), minsum].sum()))
    b = cache.bottleneck
    if b is None:
        b = bottleneck_assignment(cost)
    lb_make = int(round(b))
    t_acc = list(times)
    cache.lower_bounds = False  # repairs and re-plans reuse the searches, not the bounds
    traj, status, waits, repairs, rounds = _finish(result, t, ~O, t_acc, opts, cache)
    replans = 0
    for i in range(1, improve + 1 if status == "done" else 1):
        if len(traj) - 1 <= max(lb_make + 1, 1.05 * lb_make):  # close enough to the bound
            break
        tau = max(1, round(i * lb_make / (improve + 1)))
        if tau >= len(traj) - 1:
            break
        # a re-plan longer than the plan is never kept: its assignment needs no pair
        # costlier than the steps left (the sparse path reads no other pairs)
        cache.cap = float(len(traj) - 1 - tau)
        tc: float | None = time.perf_counter()
        try:
            _, _, _, _, _, res_i, _, tm, _ = _schedule(traj[tau], t, free, opts, cache)
            t_acc = [x + y for x, y in zip(t_acc, tm)]
            tc = None
            tail, st_i, _, rep_i, rounds_i = _finish(res_i, t, ~O, t_acc, opts, cache)
        except _BeyondCap:  # no plan from traj[tau] can end in time
            if tc is not None:
                t_acc[0] += time.perf_counter() - tc
            continue
        finally:
            cache.cap = None
        cand = np.concatenate([traj[: tau + 1], tail[1:]], axis=0)
        if st_i == "done" and _better(cand, traj):
            traj, replans = cand, replans + 1
            repairs, rounds = repairs + rep_i, rounds + rounds_i
    deadlock = None
    if status == "deadlock":
        deadlock = Deadlock(step=len(traj) - 1, waits=waits)
    executed = bool(repairs or rounds or replans)
    if executed:
        # the paper's structure for the plan as it was really walked: its model,
        # dispatched in its own order, run by the engine (never a longer schedule)
        from .optimal import model_of_trajectory

        tc = time.perf_counter()
        model = model_of_trajectory(traj)
        traj = _run_engine(model, following=opts.following, engine=opts.engine)[0].trajectory
        t_acc[2] += time.perf_counter() - tc
    soc, waiting, moves = _arrival_metrics(traj)
    metrics = TransitionMetrics(
        makespan=len(traj) - 1,
        sum_of_costs=soc,
        waiting_steps=waiting,
        moves=moves,
        lb_sum_of_costs=lb_sum,
        lb_makespan=lb_make,
        balancing_swaps=swaps,
        repairs=repairs,
        completion_rounds=rounds,
        replans=replans,
        optimal=len(traj) - 1 <= lb_make and status == "done",
        t_assign=t_acc[0],
        t_paths=t_acc[1],
        t_model=t_acc[2],
        t_engine=t_acc[3],
    )
    targets_final = np.array([p[-1] for p in paths], dtype=np.int64)  # after balancing
    if executed:
        # the schedule was repaired or re-planned: report where agents really went and the
        # paths they really walked (the model's paths)
        targets_final = traj[-1].copy()
        paths = list(model.paths)
    plan = TransitionPlan(
        shape=shape,
        obstacles=O,
        start=s,
        target=t,
        targets=targets_final,
        paths=tuple(paths),
        model=model,
        trajectory=traj,
        status=status,
        deadlock=deadlock,
        metrics=metrics,
        policy=policy,
        following=bool(following),
        engine=used,
    )
    if use_method == "pipeline":
        return plan
    from .optimal.improve import improve_plan

    return improve_plan(plan, method=use_method, time_limit=time_limit)


def _check_method(method: Any, policy: str, time_limit: Any) -> str:
    """The method to use (``None``: by policy); refuse bad values."""
    if method is None:
        method = "pipeline" if policy == "paper" else "auto"
    if method not in ("auto", "pipeline", "optimal"):
        raise InvalidInputError(f"method must be 'auto', 'pipeline' or 'optimal', got {method!r}")
    if policy == "paper" and method != "pipeline":
        raise InvalidInputError(
            f"policy 'paper' is the paper's pipeline; method must be 'pipeline', got {method!r}"
        )
    if time_limit is not None:
        ok = isinstance(time_limit, (int, float, np.integer, np.floating))
        if isinstance(time_limit, bool) or not ok or not (time_limit > 0):
            raise InvalidInputError(f"time limit must be a number > 0, got {time_limit!r}")
    return str(method)


def _run_engine(model: DESModel, *, following: bool, engine: str) -> tuple[Any, str]:
    """Run ``model`` with ``engine`` (``auto``: by size); the result and the engine used."""
    if engine == "auto":
        engine = "fast" if model.n_rules > FAST_ENGINE_ABOVE else "matrix"
    run = run_fast_engine if engine == "fast" else run_matrix_engine
    return run(model, following=following), engine
