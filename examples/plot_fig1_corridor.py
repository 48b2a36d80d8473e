"""
Fig. 1: five agents squeeze through a corridor
==============================================

The paper's first example: a V of five agents passes a narrow corridor and
restores the V as soon as the walls allow it. The built-in ``corridor`` scenario
is that situation; :func:`gridform.viz.plot_paper_figure` draws the run in the
layout of the paper's Fig. 1 (the current obstacles O(l) black, the predicted
O(l+1) grey, the desired formation outlined, the group heading in red).
"""

import matplotlib.pyplot as plt

from gridform.validator import validate_run
from gridform.viz import plot_paper_figure
from gridform.world import builtin_scenario, run_scenario

run = run_scenario(builtin_scenario("corridor"))
print(run.status, "after", run.metrics.steps, "obstacle steps;",
      "max agents off the V:", run.metrics.max_off_desired,
      "| violations:", validate_run(run.to_dict()))  # fmt: skip
# a pyplot figure, so that the documentation build shows it (three panels a row)
fig = plot_paper_figure(run, panels=6, fig=plt.figure(figsize=(9.9, 7.4), layout="constrained"))
