"""
.. _matrix-model:

The matrix model
================

The paper abstracts a group of N robots as a ``(2N+1) x (2N+1)`` **formation grid**:
a formation is a binary matrix F, the obstacles at obstacle step l a binary matrix
O(l). When obstacles sweep through the grid, the agents move to an **evasion
formation** F_e, and the moves are scheduled by a **matrix discrete-event model**
(Section III-B, after Bogdan et al.): grid cells are *resources*, occupying a cell
is a *job*, and each move is a *rule* (2):

    IF agent n is on p_n(k-1) AND p_n(k) is free AND u^d = 1
    THEN move to p_n(k) AND release p_n(k-1).

This page computes every symbol of the paper with gridform, on the paper's own
example: the V of five agents of Figs. 1 and 2, and an obstacle that comes at it
diagonally from the upper left (Fig. 2). Nothing below is typed in by hand; the
documentation build runs this page.

.. glossary::

   Fv
      The *job-sequencing matrix* (rules x jobs): ``Fv[x, v] = 1`` when rule x
      needs job v (agent n on cell p_n(k-1)) to be in progress.
      ``DESModel.Fv`` (:class:`gridform.DESModel`).

   Sv
      The *job-start matrix* (jobs x rules): ``Sv[v, x] = 1`` when rule x starts
      job v (agent n now on p_n(k)). ``DESModel.Sv`` (:class:`gridform.DESModel`).

   Fr
      The *resource-requirements matrix* (rules x resources): ``Fr[x, r] = 1``
      when rule x needs cell r idle. ``DESModel.Fr`` (:class:`gridform.DESModel`).

   Sr
      The *resource-release matrix* (resources x rules): ``Sr[r, x] = 1`` when
      rule x releases cell r. ``DESModel.Sr`` (:class:`gridform.DESModel`).

   Fd
      The *dispatching matrix* (rules x dispatching variables) of Algorithm 1:
      one column per rule that enters a cell several paths share.
      ``DESModel.Fd`` (:class:`gridform.DESModel`), :func:`gridform.des.control_matrices`.

   Sd
      The *dispatching release matrix* (dispatching variables x rules): which
      rule hands a shared cell's token on to the next (p-invariant LBFS).
      ``DESModel.Sd`` (:class:`gridform.DESModel`).

   u_d
      The *dispatching vector*: ``u_d[c] = 1`` while dispatching variable c holds
      its cell's token; ``u_d(0)`` from Algorithm 1, updated by eq. (5).
      ``DESModel.ud0`` (:class:`gridform.DESModel`).

   O(l)
      The obstacle matrix at obstacle step l (``True`` = occupied); O(l+1) is the
      predicted next one. Both go into the evasion formation.

   F_e
      The *evasion formation* of Algorithm 2: F with every agent that O(l) or
      O(l+1) threatens moved to a free cell, perpendicular to the obstacle's
      motion. :func:`gridform.evasion_formation`.
"""

import numpy as np

import gridform
from gridform.grid import format_ascii, named_formation, to_matrix


def show(name, matrix, rows, cols):
    """Print a 0/1 matrix with row and column labels."""
    dense = np.asarray(matrix.toarray() if hasattr(matrix, "toarray") else matrix, dtype=int)
    width = max(len(c) for c in cols) + 1
    print(f"{name}  ({dense.shape[0]} x {dense.shape[1]})")
    print(" " * 10 + "".join(f"{c:>{width}}" for c in cols))
    for label, row in zip(rows, dense):
        print(f"{label:>10}" + "".join(f"{v:>{width}}" for v in row))


# %%
# The formation F and the obstacles O(l), O(l+1)
# ----------------------------------------------
# The paper's V of five agents on the 11 x 11 grid (``'o'`` an agent):

N = 5
shape = (2 * N + 1, 2 * N + 1)
F = to_matrix(named_formation("v", N), shape)
print(format_ascii(shape, None, np.argwhere(F)))


# %%
# A 2 x 2 obstacle comes down the diagonal from the upper left, one cell a step
# (``Δi = Δj = +1``). :class:`gridform.FormationController` runs the paper's loop:
# at every obstacle step l it computes F_e from O(l) and O(l+1) and plans the
# transition to it; with ``policy="paper"`` and ``method="pipeline"`` the plan is
# the paper's method exactly as written.


def obstacle(l):
    O = np.zeros(shape, dtype=bool)
    O[max(l, 0) : l + 2, max(l, 0) : l + 2] = True
    return O


controller = gridform.FormationController(F, policy="paper", method="pipeline")
plans = controller.run([obstacle(l) for l in range(12)])
print("rules (moves) planned at each obstacle step:", [p.model.n_rules for p in plans])

# %%
# The step with the most moves is the one the page follows. The agents are not
# on F any more: earlier steps already moved them out of the obstacle's way.

l = int(np.argmax([p.model.n_rules for p in plans]))
plan = plans[l]
F_e = plan.extra["evasion_formation"]
print(f"obstacle step l = {l}; O(l) '#', O(l+1) '+', the agents 'o' (before the step):")
art = format_ascii(shape, obstacle(l), plan.start).splitlines()
art = [list(row) for row in art]
for r, c in np.argwhere(obstacle(l + 1) & ~obstacle(l)):
    art[r][c] = "+"
print("\n".join("".join(row) for row in art))
print("\nthe evasion formation F_e (Algorithm 2), computed from F, O(l) and O(l+1):")
print(format_ascii(shape, obstacle(l) | obstacle(l + 1), np.argwhere(F_e)))

# %%
# The picture of that step, drawn as in the paper's figures (O(l) black, O(l+1)
# grey, the agents before and after the step):

ax = plan.plot(annotate=True)

# %%
# Jobs, resources, rules
# ----------------------
# Each agent's path defines its jobs ``v^n_k`` (agent n on the k-th cell of its
# path) and its rules ``x^n_k`` (``k = 1 .. |P_n| - 1``); the resources are the distinct
# cells of all paths. Agents that do not move have a path of one cell and no rule.

model = plan.model
for n, path in enumerate(model.paths):
    print(f"agent {n}: path {path.tolist()}")
jobs = [f"v{n}_{k}" for n, p in enumerate(model.paths) for k in range(len(p))]
rules = [f"x{n}_{k}" for n, p in enumerate(model.paths) for k in range(1, len(p))]
resources = [f"{tuple(int(v) for v in c)}" for c in model.resource_cells]
print(f"\n{model.n_jobs} jobs, {model.n_rules} rules, {model.n_resources} resources")

# %%
# The four system matrices
# ------------------------
# Job-sequencing Fv and job-start Sv relate the rules to the jobs; resource
# requirements Fr and resource release Sr relate them to the cells.

show("Fv", model.Fv, rules, jobs)
show("Sv", model.Sv, jobs, rules)
show("Fr", model.Fr, rules, resources)
show("Sr", model.Sr, resources, rules)

# %%
# Here no two paths share a cell, so there is nothing to dispatch: Fd has no
# columns.

print("Fd:", model.Fd.shape, " Sd:", model.Sd.shape, " u_d(0):", model.ud0.astype(int))

# %%
# Dispatching: Fd, Sd and u_d
# ---------------------------
# When two paths share a cell, Algorithm 1 adds one dispatching variable per rule
# that enters it, and the p-invariant LBFS order lets an agent into a shared cell
# only after every agent with a longer remaining path has passed it. The smallest
# case: agent 0 walks (0,0) -> (0,1) -> (0,2) while agent 1 wants (0,1) from
# (1,1).

shared = gridform.build_model([np.array([[0, 0], [0, 1], [0, 2]]), np.array([[1, 1], [0, 1]])])
s_rules = [f"x{n}_{k}" for n, p in enumerate(shared.paths) for k in range(1, len(p))]
s_vars = [f"u{c}" for c in range(shared.Fd.shape[1])]
show("Fd", shared.Fd, s_rules, s_vars)
show("Sd", shared.Sd, s_vars, s_rules)
print("u_d(0) =", shared.ud0.astype(int), " (agent 0 has the longer remaining path)")

# %%
# The state equations (3)-(5)
# ---------------------------
# With F = [Fv Fr], S = [Sv; Sr] and the state m = [v^c; r^c] (jobs in progress,
# idle cells), one step of the model in and/or algebra is
#
# * (3) ``x̄(k) = F Δ m̄(k-1) ∇ Fd Δ ū_d(k-1)``: the rules whose job is done, whose
#   cell is idle and whose dispatching variable holds the token;
# * (4) ``m(k) = m(k-1) + [S - Fᵀ] x(k)``;
# * (5) ``u_d(k) = u_d(k-1) + [Sd - Fdᵀ] x(k)``.
#
# Written out with :mod:`gridform.des.algebra`, step by step, for the shared-cell
# example; the agents' cells are read off the job part of m:

from gridform.des.algebra import not_, or_, or_and  # noqa: E402

F_, S_ = shared.F.toarray(), shared.S.toarray().astype(int)
Fd_, Sd_ = shared.Fd.toarray(), shared.Sd.toarray().astype(int)
m, u = shared.initial_state(), shared.ud0.astype(int)
steps = [shared.positions(m)]
while not np.array_equal(m, shared.target_state()):
    x = not_(or_(or_and(F_, not_(m > 0)), or_and(Fd_, not_(u > 0))))  # eq. (3)
    m = m + (S_ - F_.T.astype(int)) @ x.astype(int)  # eq. (4)
    u = u + (Sd_ - Fd_.T.astype(int)) @ x.astype(int)  # eq. (5)
    steps.append(shared.positions(m))
    fired = [s_rules[i] for i in np.flatnonzero(x)]
    print(f"k={len(steps) - 1}: fired {fired}, cells {steps[-1].tolist()}, u_d = {u}")

# %%
# The package's matrix engine runs the same equations (on sparse matrices), and
# the independent validator checks the resulting schedule:

result = gridform.des.run_matrix_engine(shared)
assert np.array_equal(result.trajectory, np.array(steps)), "the engine disagrees"
print(result.status, "in", len(steps) - 1, "steps; violations:",
      gridform.validate_trajectory(result.trajectory, shape=(2, 3)))  # fmt: skip

# %%
# Where to go next: :doc:`plot_1_first_formation_change` plans whole transitions
# with :func:`gridform.plan_transition`; the symbols above are linked from every
# page of the :doc:`API reference <../api/index>` that uses them.
