"""The exception hierarchy of gridform.

Every error the package raises on purpose is a :class:`GridformError`, and each
class is also the builtin that fits it, so ``except ValueError`` keeps working::

    GridformError
    ├── InvalidInputError(ValueError)            bad argument value
    │   ├── InvalidFormationError                a formation that cannot be one
    │   ├── InvalidObstaclesError                an obstacle matrix that cannot be one
    │   ├── FileFormatError                      a file that is not what it claims
    │   └── ResourceLimitError                   a job too large for the memory limit
    ├── InfeasibleError(ValueError)              the input is valid but has no solution
    │   ├── InfeasibleTransitionError            a target no agent can reach
    │   ├── NoFreeCellError                      no cell left for an evading agent
    │   └── NoRouteError                         the group cannot reach its goal
    ├── DeadlockError(RuntimeError)              a schedule stopped before the target
    ├── TimeLimitError(RuntimeError)             the time limit ran out before any result
    └── SolverError(RuntimeError)                an external solver gave no answer

and one warning, :class:`BudgetWarning` (``UserWarning``): a step's transition
needs more moves than the controller's per-step budget.

Examples
--------
>>> from gridform.exceptions import InvalidFormationError, GridformError
>>> issubclass(InvalidFormationError, ValueError)
True
>>> issubclass(InvalidFormationError, GridformError)
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # for the annotation only: importing the planner here would be circular
    from .transition import TransitionPlan

__all__ = [
    "BudgetWarning",
    "DeadlockError",
    "FileFormatError",
    "GridformError",
    "InfeasibleError",
    "InfeasibleTransitionError",
    "InvalidFormationError",
    "InvalidInputError",
    "InvalidObstaclesError",
    "NoFreeCellError",
    "NoRouteError",
    "ResourceLimitError",
    "SolverError",
    "TimeLimitError",
]


class GridformError(Exception):
    """Base class of every error raised on purpose by gridform."""


class InvalidInputError(GridformError, ValueError):
    """An argument has a value the function cannot accept."""


class InvalidFormationError(InvalidInputError):
    """A formation (start, target or desired) is malformed or off the grid."""


class InvalidObstaclesError(InvalidInputError):
    """An obstacle matrix is malformed or clashes with the agents."""


class FileFormatError(InvalidInputError):
    """A file does not follow the format it declares (or any gridform format)."""


class InfeasibleError(GridformError, ValueError):
    """The input is well formed but the problem has no solution."""


class InfeasibleTransitionError(InfeasibleError):
    """A target cell cannot be reached by any agent (or the targets cannot all be matched)."""


class NoFreeCellError(InfeasibleError):
    """The evasion formation needs a free cell and the grid has none left."""


class NoRouteError(InfeasibleError):
    """The group's center cannot reach the goal through the world."""


class DeadlockError(GridformError, RuntimeError):
    """A schedule stopped before reaching its target formation.

    Parameters
    ----------
    message : str
        What stopped, and where.
    plan : TransitionPlan, optional
        The plan that stopped (its ``status`` is not ``"done"``; ``plan.deadlock``
        says who waits for whom), kept as the attribute ``plan``. None when the
        error comes from no plan of gridform's (the executor, the ROS 2 demo).

    Attributes
    ----------
    plan : TransitionPlan or None
        The ``plan`` argument.

    Examples
    --------
    >>> err = DeadlockError("step 0: the transition stopped")
    >>> err.plan is None, str(err)
    (True, 'step 0: the transition stopped')
    """

    def __init__(self, message: str, *, plan: TransitionPlan | None = None) -> None:
        super().__init__(message)
        self.plan = plan


class ResourceLimitError(InvalidInputError):
    """The job would need more memory than the limit allows (refused before allocating).

    The message names the size, the limit, and how to raise it (``max_memory=``,
    ``--max-memory``). A file whose values are malformed is a :class:`FileFormatError`
    instead; this is for well-formed inputs that are too large.
    """


class TimeLimitError(GridformError, RuntimeError):
    """The time limit ran out before a complete result existed.

    When a complete result (a plan, finished trials) exists at the limit, it is
    returned instead of raising.
    """


class SolverError(GridformError, RuntimeError):
    """An external solver (HiGHS, a SAT solver) stopped without an answer for a
    reason other than the time limit (numerical trouble, an internal limit)."""


class BudgetWarning(UserWarning):
    """A step's transition needs more moves than the per-step budget ``moves_per_step``."""
