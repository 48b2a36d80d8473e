"""Verification at scale: random campaigns and exhaustive small-grid checks.

Design. Everything here treats the planner as a black box and the independent
:func:`gridform.validator.validate` as the oracle.

*Campaign* (:func:`run_campaign`). Trial ``i`` of seed ``S`` is the instance
:func:`generate_instance(S, i) <generate_instance>`, drawn from
``numpy.random.default_rng([S, i])`` alone, so a campaign's results do not depend
on how the trials are spread over workers. The draw, in this order:

1. ``N`` uniform in the ``agents`` range (inclusive), the grid ``(2N+1, 2N+1)``;
2. an obstacle density ``d`` uniform in the ``obstacles`` range, then
   ``round(d R C)`` obstacle cells (at most ``R C - N``) uniformly without
   replacement;
3. ``N`` distinct start cells uniformly among the free cells;
4. per 4-connected component of free cells holding ``k`` starts, ``k`` distinct
   target cells uniformly in that component (targets may be start cells).

Step 4 makes every generated instance feasible by construction (each component
has as many targets as starts), so ``InfeasibleTransitionError`` from the
planner is a wrong answer; it is counted as ``infeasible`` and saved like the
other failures. Each trial is planned, validated against its instance, and
summarised in a small record; records are sorted by trial index before any
statistics, so 1 worker, K processes and a Dask cluster give the same report
(timings aside). Outcomes:

============== ==========================================================
``done``       status ``done`` and no violation
``deadlock``   status ``deadlock`` and no violation (a failure)
``invalid``    the validator found a violation (a failure)
``infeasible`` the planner raised ``InfeasibleTransitionError`` (a failure)
``error``      any other exception (a failure)
============== ==========================================================

Work runs in-process (``workers=1``), in a
:class:`concurrent.futures.ProcessPoolExecutor` (chunks of trials per task), or
on a Dask cluster (``dask="local"`` starts a loopback ``LocalCluster``,
``dask="tcp://host:port"`` joins a scheduler; needs the ``gridform[dask]``
extra). Failing instances are written as ``gridform/instance@1`` files that
``gridform transition FILE.json`` replays.

*Exhaustive check* (:func:`enumerate_instances`, :func:`exhaustive_check`).
Every obstacle pattern with a given number of cells, every set of start cells
and every set of target cells on a small grid (starts are taken as sorted sets:
the planner's agents differ only by index). Feasibility is decided
independently of the planner: per 4-connected component of free cells, the
number of starts must equal the number of targets.

Examples
--------
>>> inst = generate_instance(1, 0, agents=(3, 3), obstacles=(0.0, 0.0))
>>> inst.shape, len(inst.start)
((7, 7), 3)
>>> report = run_campaign(CampaignConfig(trials=4, agents=(3, 4), seed=1, workers=1))
>>> report.counts["done"], report.failures
(4, ())

Modules: :mod:`~gridform.verify.instances` (the generator, feasibility, the
enumeration), :mod:`~gridform.verify.campaign` (trials, configs, reports, the
runners) and :mod:`~gridform.verify.exhaustive`.
"""

from .campaign import (
    OUTCOMES,
    CampaignConfig,
    CampaignReport,
    RatioStats,
    TimeStats,
    TrialResult,
    parse_range,
    run_campaign,
    run_trial,
)
from .exhaustive import ExhaustiveReport, exhaustive_check
from .instances import enumerate_instances, feasible, generate_instance

__all__ = [
    "OUTCOMES",
    "CampaignConfig",
    "CampaignReport",
    "ExhaustiveReport",
    "RatioStats",
    "TimeStats",
    "TrialResult",
    "enumerate_instances",
    "exhaustive_check",
    "feasible",
    "generate_instance",
    "parse_range",
    "run_campaign",
    "run_trial",
]
