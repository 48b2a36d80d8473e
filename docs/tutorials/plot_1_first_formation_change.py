"""
1. Your first formation change
==============================

Shapes, :func:`gridform.plan_transition`, the matrices behind a plan, the
independent validator and the picture; then the paper's method as written
(``policy="paper"``) and the counterexample where it deadlocks; then ``method=``,
which proves the shortest transition.
"""

from pathlib import Path

import numpy as np

import gridform
from gridform.grid import FORMATION_NAMES, format_ascii, named_formation
from gridform.io import load_instance


def repo_root() -> Path:
    """The gridform checkout this script runs in (the build runs it in docs/tutorials)."""
    for folder in (Path.cwd(), *Path.cwd().parents):
        if (folder / "examples" / "counterexample.json").exists():
            return folder
    raise FileNotFoundError("run this script from inside the gridform repository")


# %%
# Shapes
# ------
# A formation is a set of cells ``(row, col)`` on the formation grid, zero-based
# from the top-left corner. :func:`gridform.grid.named_formation` gives the named
# shapes, centered on the paper's ``(2N+1) x (2N+1)`` grid:

print("named formations:", FORMATION_NAMES)
start = named_formation("v", 5)
target = named_formation("line", 5)
print(start.tolist())
print(format_ascii((11, 11), None, start))

# %%
# Plan a transition
# -----------------
# :func:`gridform.plan_transition` assigns targets (Kuhn–Munkres), allocates
# shortest paths, balances them and schedules the moves with the matrix model;
# by default (``policy="safe"``, ``method="auto"``) it also proves the makespan
# optimal when the exact model is small enough.

plan = gridform.plan_transition(start, target)
print(plan.status, "| makespan", plan.metrics.makespan, "| lower bound", plan.metrics.lb_makespan)
print("proven optimal:", plan.metrics.optimal, "| method:", plan.metrics.method)
print("trajectory (T+1, N, 2):", plan.trajectory.shape)

# %%
# Every plan is the matrix engine's run of its own DES model; the matrices of the
# paper (see :ref:`the matrix model <matrix-model>`) are sparse boolean matrices:

model = plan.model
print(f"{model.n_rules} rules, {model.n_jobs} jobs, {model.n_resources} resources")
print("Fv", model.Fv.shape, "Fr", model.Fr.shape, "Fd", model.Fd.shape)

# %%
# The independent validator (:func:`gridform.validate`, which imports nothing of
# the planner) checks every rule of the semantics; an empty list means valid:

print(gridform.validate(plan))

# %%
# and the picture: hollow discs are the start cells, crosses the targets, lines
# the routes.

ax = plan.plot(annotate=True)

# %%
# With obstacles
# --------------
# Obstacles are a boolean matrix O of the grid's shape (or a list of cells).
# Distances then come from BFS on the free cells instead of L1:

O = np.zeros((11, 11), dtype=bool)
O[7, 1:10] = True  # a wall between the V (rows 4-6) and a line on row 9
below = named_formation("line", 5) + np.array([4, 0])
print(format_ascii((11, 11), O, start))
plan_o = gridform.plan_transition(start, below, O)
print(plan_o.status, plan_o.metrics.makespan, gridform.validate(plan_o))
ax = plan_o.plot()

# %%
# The paper's method as written, and its counterexample
# -----------------------------------------------------
# ``policy="paper"`` runs the paper's steps exactly: target assignment, paths,
# path balancing and the p-invariant LBFS dispatching. Theorem 1 claims it always
# completes; ``examples/counterexample.json`` is a two-agent transition where the
# token order of a shared cell goes against the physical order, and it deadlocks
# at once:

instance = load_instance(repo_root() / "examples" / "counterexample.json")
paper = gridform.plan_transition(
    instance.start, instance.target, instance.obstacles, shape=instance.shape, policy="paper"
)
print(paper.status)
print(paper.deadlock.describe())
ax = paper.plot()

# %%
# ``policy="safe"`` (the default) completes every feasible transition, here at the
# lower bound:

safe = gridform.plan_transition(instance.start, instance.target, shape=instance.shape)
print(safe.status, safe.metrics.makespan, "=", safe.metrics.lb_makespan, gridform.validate(safe))

# %%
# ``method=``: how the plan is made
# ---------------------------------
# ``"pipeline"`` is the paper's steps; it serialises agents through shared cells.
# ``"optimal"`` adds the exact time-expanded model and proves the least makespan;
# ``"auto"`` (the default of ``safe``) does the same within a deterministic budget.
# A column of 15 agents turning into a line:

column, line = named_formation("column", 15), named_formation("line", 15)
for method in ("pipeline", "auto", "optimal"):
    p = gridform.plan_transition(column, line, method=method)
    m = p.metrics
    print(
        f"{method:>8}: makespan {m.makespan:2d}, lower bound {m.lb_makespan}, optimal {m.optimal}"
    )
    assert gridform.validate(p) == []
