"""
Fig. 2: five agents evade a diagonally moving obstacle
======================================================

The paper's second example: an obstacle comes at the V diagonally from the left
(the group turns clockwise); the threatened agents step aside, perpendicular to the
obstacle's motion (Algorithm 2, the evasion formation F_e), and return once it has
passed. The built-in ``diagonal`` scenario, drawn in the layout of Fig. 2.
"""

import matplotlib.pyplot as plt

from gridform.validator import validate_run
from gridform.viz import plot_paper_figure
from gridform.world import builtin_scenario, run_scenario

run = run_scenario(builtin_scenario("diagonal"))
print(run.status, "after", run.metrics.steps, "obstacle steps;",
      "max agents off the V:", run.metrics.max_off_desired,
      "| violations:", validate_run(run.to_dict()))  # fmt: skip
# a pyplot figure, so that the documentation build shows it (three panels a row)
fig = plot_paper_figure(run, panels=6, fig=plt.figure(figsize=(9.9, 7.4), layout="constrained"))
