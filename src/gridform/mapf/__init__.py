"""Unlabeled multi-agent path finding: the transition planner as a MAPF solver.

:func:`solve_unlabeled` plans an unlabeled MAPF instance (any agent may take any
goal) on a map; the benchmark files are read by :func:`gridform.io.load_movingai`
and :func:`gridform.io.load_tswap`. The baselines it is measured against are in
:mod:`gridform.baselines`.
"""

from .unlabeled import solve_unlabeled

__all__ = ["solve_unlabeled"]
