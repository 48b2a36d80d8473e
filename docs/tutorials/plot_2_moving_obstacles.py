"""
2. Obstacles that move
======================

Section IV of the paper: at every obstacle step l the group knows the obstacles
O(l) and predicts O(l+1); it moves the threatened agents to the evasion formation
F_e (Algorithm 2) and plans the transition there. :class:`gridform.FormationController`
does this one step at a time; the agents return to the desired formation as soon
as the obstacle has passed. Each step has a budget of moves (the paper assumes an
agent can make N + 1 moves per obstacle step).
"""

import warnings

import matplotlib.pyplot as plt
import numpy as np

import gridform
from gridform.grid import format_ascii, named_formation, to_matrix

# %%
# The desired formation and an obstacle
# -------------------------------------
# The paper's V of five agents; a single-cell obstacle comes straight down column
# 4, onto the V's left arm (``Δi = +1, Δj = 0``).

shape = (11, 11)
F = to_matrix(named_formation("v", 5), shape)


def obstacle(l):
    O = np.zeros(shape, dtype=bool)
    if 0 <= l < shape[0]:
        O[l, 4] = True
    return O


print(format_ascii(shape, obstacle(4) | obstacle(5), np.argwhere(F)))

# %%
# The evasion formation
# ---------------------
# :func:`gridform.evasion_formation` is Algorithm 2 on its own: the agent at
# (5, 4), in the obstacle's way at l = 4, steps aside perpendicular to the motion,
# towards the grid center:

F_e = gridform.evasion_formation(F, obstacle(4), obstacle(5))
print("F  :", np.argwhere(F).tolist())
print("F_e:", np.argwhere(F_e).tolist())

# %%
# The controller, step by step
# ----------------------------
# :meth:`~gridform.FormationController.step` takes O(l) and O(l+1), plans the
# transition to F_e and carries it out; ``plan.extra["step_metrics"]`` says what
# the step cost and how far the group is from the desired formation.

controller = gridform.FormationController(F)
print("budget: moves_per_step =", controller.moves_per_step)
steps = []
for l in range(9):
    before = controller.positions.copy()
    plan = controller.step(obstacle(l), obstacle(l + 1))
    assert gridform.validate(plan) == []
    m = plan.extra["step_metrics"]
    steps.append((l, before, plan))
    print(
        f"l={l}: makespan {m.makespan}, moves {m.moves}, evading {m.evading}, "
        f"off desired {m.off_desired}, deviation {m.total_deviation}"
    )
print("formation restored:", controller.restored)

# %%
# The steps in which agents move, drawn as in the paper's figures: O(l) black,
# O(l+1) grey, the desired formation outlined, agents before (hollow) and after
# (filled) the step.

moving = [(l, b, p) for l, b, p in steps if p.metrics.moves > 0]
fig, axes = plt.subplots(1, len(moving), figsize=(3.2 * len(moving), 3.4))
for ax, (l, before, plan) in zip(np.atleast_1d(axes), moving):
    gridform.plot_step(before, plan.trajectory, obstacle(l), obstacle(l + 1), ax=ax,
                       desired=np.argwhere(F), heading=(-1, 0))  # fmt: skip
    ax.set_title(f"l = {l}")
fig.tight_layout()

# %%
# The budget
# ----------
# With fewer moves per obstacle step than a transition needs, the controller still
# carries the transition out but warns with a :class:`gridform.BudgetWarning`
# (in a real system the obstacle would be faster than the robots). A wide
# obstacle, three cells across, needs more than one move per step:


def wide(l):
    O = np.zeros(shape, dtype=bool)
    if 0 <= l < shape[0]:
        O[l, 3:6] = True
    return O


tight = gridform.FormationController(F, moves_per_step=1)
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always", gridform.BudgetWarning)
    tight.run([wide(l) for l in range(10)])
over = [h for h in tight.history if h.over_budget]
print(f"{len(over)} of {len(tight.history)} steps over budget; warnings: {len(caught)}")
for w in caught[:3]:
    print(" ", w.message)
