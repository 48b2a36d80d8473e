"""
4. Unlabeled MAPF at scale
==========================

A formation change is an *unlabeled* multi-agent path finding problem: any agent
may take any target. :func:`gridform.mapf.solve_unlabeled` runs the transition
planner on maps and instances from the MAPF community (MovingAI ``.map``/``.scen``
files, TSWAP instances), and :func:`gridform.baselines.optimal_makespan` computes
the optimum to compare with.
"""

import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from gridform.baselines import optimal_makespan
from gridform.io import load_tswap
from gridform.mapf import solve_unlabeled
from gridform.validator import validate


def repo_root() -> Path:
    """The gridform checkout this script runs in (the build runs it in docs/tutorials)."""
    for folder in (Path.cwd(), *Path.cwd().parents):
        if (folder / "tests" / "data" / "random-32-32-20.map").exists():
            return folder
    raise FileNotFoundError("run this script from inside the gridform repository")


# %%
# An instance from a file
# -----------------------
# A TSWAP instance (30 agents on the MovingAI map ``random-32-32-20``; both files
# ship in ``tests/data``). Start and goal cells are ``(row, col)``.

data = repo_root() / "tests" / "data"
inst = load_tswap(data / "random-32-32-20_30agents_1.txt", map_dir=data)
blocked, starts, goals = inst.obstacles, inst.start, inst.target
print(blocked.shape, f"{blocked.mean():.0%} blocked,", len(starts), "agents")

# %%
# ``following=False`` is the paper's rule (an agent enters only a cell that was
# free at the step before); ``following=True`` is the standard MAPF semantics.
# Every plan is checked by the independent validator:

for following in (False, True):
    plan = solve_unlabeled(starts, goals, blocked, following=following)
    bad = validate(plan)  # moves, start, targets, obstacles
    print(f"following={following}: {plan.status}, makespan {plan.metrics.makespan}, "
          f"lower bound {plan.metrics.lb_makespan}, violations {len(bad)}")  # fmt: skip

# %%
# The optimum baseline: under ``following=True`` a max flow on the time-expanded
# network gives the least makespan (under the paper's rule it is a 0/1 program
# solved with HiGHS, seconds to minutes on maps like this one):

best = optimal_makespan(starts, goals, blocked, following=True)
print("optimal makespan (following=True):", best.makespan)

# %%
# At scale
# --------
# Random instances with more and more agents on the same map (seeded, so the
# page is the same on every build): plan time and makespan against the flow
# optimum.

free = np.argwhere(~blocked)
rng = np.random.default_rng(1)
rows = []
for n in (50, 100, 200, 300):
    pick = rng.choice(len(free), size=2 * n, replace=False)
    s, g = free[pick[:n]], free[pick[n:]]
    t0 = time.perf_counter()
    plan = solve_unlabeled(s, g, blocked, following=True)
    seconds = time.perf_counter() - t0
    assert validate(plan) == []
    opt = optimal_makespan(s, g, blocked, following=True).makespan
    rows.append((n, plan.metrics.makespan, opt, seconds))
    print(f"N={n:3d}: makespan {plan.metrics.makespan:3d}, optimum {opt:3d}, {seconds:.2f} s")

fig, ax = plt.subplots(figsize=(5, 3.5))
ns = [r[0] for r in rows]
ax.plot(ns, [r[1] for r in rows], "o-", label="solve_unlabeled")
ax.plot(ns, [r[2] for r in rows], "s--", label="optimum (max flow)")
ax.set_xlabel("agents")
ax.set_ylabel("makespan")
ax.set_title("random-32-32-20, following=True")
ax.legend()
fig.tight_layout()

# %%
# The benchmarks
# --------------
# The measured numbers of the package (thousands of agents on the large MovingAI
# maps, all TSWAP instances, the exact transitions) come from the scripts in
# ``benchmarks/`` and are written up in :doc:`../benchmarks`, each with the command
# that reproduces it, for example::
#
#     python benchmarks/bench_mapf.py
#
# The same solver is on the command line::
#
#     gridform solve --map MAP.map --scen SCEN.scen -N 100 --following
