"""Baselines to measure gridform's plans against: the optimal makespan.

:func:`optimal_makespan` solves unlabeled (anonymous) MAPF on a 4-connected grid to
minimum makespan, in the standard semantics (max flow on a time-expanded network,
:mod:`gridform.baselines.flow`) or under the paper's stricter rule (a 0/1 integer
program, :mod:`gridform.baselines.milp`).

Examples
--------
>>> import numpy as np
>>> from gridform.baselines import optimal_makespan
>>> optimal_makespan([[0, 0]], [[1, 1]], np.zeros((2, 2), dtype=bool)).makespan
2
"""

from __future__ import annotations

from .flow import OptimalPlan, bottleneck_lower_bound, optimal_makespan

__all__ = ["OptimalPlan", "bottleneck_lower_bound", "optimal_makespan"]
