"""Options that ``gridform solve`` and ``gridform transition`` share.

Both plan with :func:`gridform.transition.plan_transition`; ``--improve`` (re-plans)
and ``--workers`` (threads) mean the same in both and are checked the same way,
before anything is planned. Only the default of ``--improve`` differs.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..exceptions import InvalidInputError


def add_planner_options(group: Any, *, improve: int) -> None:
    """Add ``--improve K`` (default ``improve``) and ``--workers W`` to ``group``
    (a parser or an argument group)."""
    group.add_argument(
        "--improve",
        type=int,
        default=improve,
        metavar="K",
        help="re-plans from intermediate states to try for a shorter makespan "
        f"(default {improve}; 0 = off)",
    )
    group.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="W",
        help="threads for the searches and assignments (default 1; -1 = every CPU; "
        "the plan does not depend on it)",
    )


def check_planner_options(args: argparse.Namespace) -> None:
    """Refuse a negative ``--improve`` and a ``--workers`` other than -1 or >= 1."""
    if args.improve < 0:
        raise InvalidInputError(f"--improve must be an integer >= 0, got {args.improve}")
    if args.workers != -1 and args.workers < 1:
        raise InvalidInputError(f"--workers must be a positive integer or -1, got {args.workers}")
