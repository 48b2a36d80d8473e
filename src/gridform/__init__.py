"""gridform — formation control of robot groups on a discrete grid.

The group is abstracted as a formation grid; formations are binary matrices F,
obstacles binary matrices O, cells ``(row, col)`` from the top-left corner.
:func:`plan_transition` plans a collision- and deadlock-free transition between
two formations (target assignment, path allocation, balancing, and the matrix
discrete-event scheduling of the paper); :func:`validate` checks any plan
independently.

Examples
--------
>>> import gridform
>>> plan = gridform.plan_transition(gridform.named_formation("v", 5),
...                                 gridform.named_formation("line", 5))
>>> plan.status, gridform.validate(plan)
('done', [])
"""

from __future__ import annotations

from .controller import FormationController, StepMetrics
from .des import DESModel, build_model
from .evasion import evasion_formation
from .exceptions import (
    BudgetWarning,
    DeadlockError,
    FileFormatError,
    GridformError,
    InfeasibleError,
    InfeasibleTransitionError,
    InvalidFormationError,
    InvalidInputError,
    InvalidObstaclesError,
    NoFreeCellError,
    NoRouteError,
    ResourceLimitError,
    TimeLimitError,
)
from .grid import as_cells, as_obstacles, named_formation, parse_ascii, to_matrix
from .mapf import solve_unlabeled
from .transition import Deadlock, TransitionMetrics, TransitionPlan, plan_transition
from .validator import Violation, validate, validate_run, validate_trajectory
from .viz import plot_step, plot_transition
from .world import simulate

# gridform's own modules are imported here; the heavy third-party libraries (scipy's
# sub-packages, matplotlib, python-sat, OR-Tools) are imported inside the functions
# that use them, so this stays close to ``import numpy`` (tests/test_imports.py)

__version__ = "0.1.0"

__all__ = [
    "BudgetWarning",
    "DESModel",
    "Deadlock",
    "DeadlockError",
    "FileFormatError",
    "FormationController",
    "GridformError",
    "InfeasibleError",
    "InfeasibleTransitionError",
    "InvalidFormationError",
    "InvalidInputError",
    "InvalidObstaclesError",
    "NoFreeCellError",
    "NoRouteError",
    "ResourceLimitError",
    "StepMetrics",
    "TimeLimitError",
    "TransitionMetrics",
    "TransitionPlan",
    "Violation",
    "__version__",
    "as_cells",
    "as_obstacles",
    "build_model",
    "evasion_formation",
    "named_formation",
    "parse_ascii",
    "plan_transition",
    "plot_step",
    "plot_transition",
    "simulate",
    "solve_unlabeled",
    "to_matrix",
    "validate",
    "validate_run",
    "validate_trajectory",
]
