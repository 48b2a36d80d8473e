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
>>> plan = gridform.plan_transition(gridform.shape_formation("v", 5),
...                                 gridform.shape_formation("line", 5))
>>> plan.status, gridform.validate(plan)
('done', [])
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from .des import DESModel, build_model
from .exceptions import (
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
from .grid import as_cells, as_obstacles, parse_ascii, shape_formation, to_matrix
from .transition import Deadlock, TransitionMetrics, TransitionPlan, plan_transition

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
    "__version__",
    "as_cells",
    "as_obstacles",
    "build_model",
    "evasion_formation",
    "parse_ascii",
    "plan_transition",
    "plot_step",
    "plot_transition",
    "shape_formation",
    "simulate",
    "to_matrix",
    "validate",
    "validate_run",
    "validate_trajectory",
]

# names that live in modules built alongside the core; resolved on first use so
# that importing gridform stays light (matplotlib is only imported for pictures)
_LAZY = {
    "validate": "gridform.validator",
    "validate_run": "gridform.validator",
    "validate_trajectory": "gridform.validator",
    "FormationController": "gridform.controller",
    "StepMetrics": "gridform.controller",
    "BudgetWarning": "gridform.controller",
    "simulate": "gridform.world",
    "evasion_formation": "gridform.evasion",
    "plot_transition": "gridform.viz",
    "plot_step": "gridform.viz",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'gridform' has no attribute {name!r}")
