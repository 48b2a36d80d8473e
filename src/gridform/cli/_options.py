"""Options that ``gridform solve`` and ``gridform transition`` share.

Both plan with :func:`gridform.transition.plan_transition`; ``--improve`` (re-plans),
``--workers`` (threads), ``--method`` and ``--time-limit`` (the exact model) mean the
same in both and are checked the same way, before anything is planned. Only the
default of ``--improve`` differs. ``gridform simulate``/``demo`` take ``--method``
and ``--time-limit`` too (:func:`add_method_options`), and every planning command
``--max-memory`` (:func:`add_memory_option`; :func:`gridform.cli.main` sets the
limit with :func:`gridform.limits.memory_limit` for the whole command).
"""

from __future__ import annotations

import argparse
from typing import Any

from .._checks import as_int, as_method, as_time_limit, as_workers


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

    add_method_options(group)


def add_method_options(group: Any) -> None:
    """Add ``--method`` and ``--time-limit S``."""
    group.add_argument(
        "--method",
        choices=("auto", "pipeline", "optimal"),
        default=None,
        help="auto (default of --policy safe): the exact model where it proves the optimum "
        "quickly, else a search near the pipeline's plan; pipeline: assignment, paths, "
        "balancing and the DES schedule only (the paper's method, the only one of "
        "--policy paper); optimal: proven makespan-optimal (may take long without "
        "--time-limit)",
    )
    group.add_argument(
        "--time-limit",
        dest="time_limit",
        type=float,
        default=None,
        metavar="S",
        help="seconds for the whole plan: repairs, re-plans and the exact model of "
        "--method auto/optimal stop there and the best complete plan found by then is "
        "used; exit 4 if there is none yet (simulate/demo: the exact model, per obstacle "
        "step)",
    )
    add_memory_option(group)


def add_memory_option(group: Any) -> None:
    """Add ``--max-memory SIZE`` (see :mod:`gridform.limits`)."""
    group.add_argument(
        "--max-memory",
        dest="max_memory",
        default=None,
        metavar="SIZE",
        help="refuse (exit 2) a job estimated to need more memory than this, before "
        "allocating it: e.g. 512M, 8G, none (default: half of this machine's memory)",
    )


def check_method_options(args: argparse.Namespace, policy: str = "safe") -> None:
    """Refuse ``--method`` other than pipeline with ``--policy paper``, a bad time limit."""
    as_time_limit(args.time_limit, "--time-limit")
    as_method(args.method, policy, args.time_limit)


def check_planner_options(args: argparse.Namespace) -> None:
    """Refuse a negative ``--improve`` and a ``--workers`` other than -1 or >= 1."""
    check_method_options(args, getattr(args, "policy", "safe"))
    as_int(args.improve, "--improve", minimum=0)
    as_workers(args.workers, "--workers")
