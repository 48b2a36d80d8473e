"""Random campaigns: trials, their configuration and report, local and Dask runners.

See :mod:`gridform.verify` for the design (one generator per trial, results sorted
by trial index, the outcomes).

Examples
--------
>>> report = run_campaign(CampaignConfig(trials=4, agents=(3, 4), seed=1, workers=1))
>>> report.counts["done"], report.failures
(4, ())
"""

from __future__ import annotations

import math
import os
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures import TimeoutError as FuturesTimeout
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._checks import (
    as_bool,
    as_choice,
    as_int,
    as_optional_int,
    as_time_limit,
    as_workers,
)
from ..exceptions import InfeasibleTransitionError, InvalidInputError, TimeLimitError
from ..formats import VERIFY_V1
from ..io import Instance, save_instance
from ..limits import check_memory, default_max_memory, resolve_max_memory, transition_memory
from ..transition import Deadlock, TransitionMetrics, plan_transition
from ..validator import validate
from .instances import check_density_range, check_int_range, generate_one

__all__ = [
    "OUTCOMES",
    "CampaignConfig",
    "CampaignReport",
    "RatioStats",
    "TimeStats",
    "TrialResult",
    "parse_range",
    "run_campaign",
    "run_trial",
]

#: the outcome of one trial, in report order
OUTCOMES = ("done", "deadlock", "invalid", "infeasible", "error")
#: outcomes that count as failures (saved, and exit code 1 on the command line)
FAILURES = ("deadlock", "invalid", "infeasible", "error")

Policy = Literal["paper", "safe"]

#: seconds past a campaign's time limit that local processes get to return their trials
DEADLINE_GRACE = 1.0


# --------------------------------------------------------------------- trials


@dataclass(frozen=True)
class TrialResult:
    """What one trial gave: outcome, quality and effort, and the plan time (seconds).

    Attributes
    ----------
    index : int
        The trial's index in the campaign (its seed follows from it).
    n_agents : int
        Number of agents.
    outcome : str
        One of :data:`OUTCOMES`.
    makespan, sum_of_costs : int
        Of the plan (0 when there is none).
    lb_makespan, lb_sum_of_costs : int
        Their lower bounds.
    repairs, completion_rounds : int
        How much the ``safe`` policy had to do.
    plan_time : float
        Seconds to plan.
    message : str
        The error message of a failing trial.
    """

    index: int
    n_agents: int
    outcome: str
    makespan: int = 0
    sum_of_costs: int = 0
    lb_makespan: int = 0
    lb_sum_of_costs: int = 0
    repairs: int = 0
    completion_rounds: int = 0
    plan_time: float = 0.0
    message: str = ""


def run_trial(
    instance: Instance,
    *,
    policy: Policy = "safe",
    index: int = 0,
    plan: Callable[..., Any] | None = None,
    time_limit: float | None = None,
    max_memory: float | None = None,
) -> TrialResult:
    """Plan one instance, validate the plan against it, and classify the outcome.

    Parameters
    ----------
    instance : Instance
        The problem.
    policy : {'safe', 'paper'}
        Passed to :func:`gridform.transition.plan_transition`.
    index : int
        Stored in the result.
    plan : callable, optional
        The planner (default :func:`gridform.transition.plan_transition`); for tests.
    time_limit, max_memory : float, optional
        Passed to the planner when given. A :class:`~gridform.exceptions.TimeLimitError`
        is not an outcome: it propagates (the trial did not finish).

    Examples
    --------
    >>> from gridform.io import Instance
    >>> run_trial(Instance((1, 3), [[0, 0]], [[0, 2]])).outcome
    'done'
    """
    if plan is None:
        plan = plan_transition
    n = len(instance.start)
    limits: dict[str, Any] = {"time_limit": time_limit, "max_memory": max_memory}
    t0 = time.perf_counter()
    try:
        p = plan(
            instance.start,
            instance.target,
            instance.obstacles,
            shape=instance.shape,
            policy=policy,
            following=instance.following,
            **{k: v for k, v in limits.items() if v is not None},
        )
    except TimeLimitError:
        raise
    except InfeasibleTransitionError as exc:
        return TrialResult(index, n, "infeasible", plan_time=time.perf_counter() - t0,
                           message=str(exc))  # fmt: skip
    except Exception as exc:  # a campaign records every crash
        msg = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=-3)}"
        return TrialResult(index, n, "error", plan_time=time.perf_counter() - t0, message=msg)
    dt = time.perf_counter() - t0
    try:
        violations = validate(p, instance)
    except Exception as exc:
        return TrialResult(index, n, "error", plan_time=dt,
                           message=f"validator raised {type(exc).__name__}: {exc}")  # fmt: skip
    m = p.metrics
    assert isinstance(m, TransitionMetrics)  # a planner's plan (a file's may hold a dict)
    if violations:
        outcome, msg = "invalid", f"{len(violations)} violation(s), first: {violations[0]}"
    elif p.status == "done":
        outcome, msg = "done", ""
    else:
        outcome = "deadlock"
        msg = p.deadlock.describe() if isinstance(p.deadlock, Deadlock) else "deadlock"
    return TrialResult(
        index, n, outcome,
        makespan=int(m.makespan), sum_of_costs=int(m.sum_of_costs),
        lb_makespan=int(m.lb_makespan), lb_sum_of_costs=int(m.lb_sum_of_costs),
        repairs=int(m.repairs), completion_rounds=int(m.completion_rounds),
        plan_time=dt, message=msg,
    )  # fmt: skip


def _run_chunk(
    seed: int,
    indices: Sequence[int],
    agents: tuple[int, int],
    obstacles: tuple[float, float],
    policy: str,
    following: bool,
    end: float | None = None,
    max_memory: float | None = None,
) -> list[TrialResult]:
    """Worker task: run the trials ``indices`` (top level, so it pickles).

    ``end``: the campaign's deadline on the wall clock (``time.time()``, shared by
    the processes of one machine); the trials not finished by then are left out.
    """
    out = []
    for i in indices:
        left = None if end is None else end - time.time()
        if left is not None and left <= 0:
            break
        inst = generate_one(seed, int(i), agents, obstacles, following)
        try:
            r = run_trial(inst, policy=policy, index=int(i),  # type: ignore[arg-type]
                          time_limit=left, max_memory=max_memory)  # fmt: skip
        except TimeLimitError:
            break
        out.append(r)
    return out


# --------------------------------------------------------------------- config


@dataclass(frozen=True)
class CampaignConfig:
    """A verification campaign: which instances, which policy, where to run.

    Attributes
    ----------
    trials : int
        Number of trials (instances ``0..trials-1``).
    agents : (int, int)
        Inclusive range of the number of agents.
    obstacles : (float, float)
        Range of the obstacle density.
    policy : {'safe', 'paper'}
        The planner's policy.
    seed : int
        Campaign seed.
    workers : int or None
        Local processes (``None``: all cores; ``1``: in this process); with
        ``dask``, the ``LocalCluster`` size (``None``: 2).
    dask : str or None
        ``None`` (local processes), ``"local"`` (a loopback ``LocalCluster``) or a
        scheduler address ``"tcp://host:port"``.
    failures_dir : str or None
        Where failing instances are written (``None``: not written).
    chunk_size : int or None
        Trials per task (``None``: about 8 tasks per worker, at most 200 trials).
    following : bool
        Standard MAPF semantics instead of the paper's rule.
    progress : bool
        Show a tqdm progress bar on stderr.
    time_limit : float or None
        Seconds for the whole campaign: no trial starts after it, a trial still
        running gets what is left as its ``time_limit``, and the report covers the
        trials that finished (``report.finished``, ``report.stopped``). Local
        processes still running ``DEADLINE_GRACE`` seconds after the limit
        are stopped; in this process (``workers=1``) and on Dask a trial running
        at the limit ends at its next check (the pipeline's first pass, one
        assignment or solver call, is not interrupted).
    max_memory : float or None
        Bytes one trial may use (``None``: the limit in force, see
        :mod:`gridform.limits`); the largest instance of the range, times the
        workers running at once, is checked before the campaign starts.
    """

    trials: int = 1000
    agents: tuple[int, int] = (5, 50)
    obstacles: tuple[float, float] = (0.0, 0.3)
    policy: Policy = "safe"
    seed: int = 0
    workers: int | None = None
    dask: str | None = None
    failures_dir: str | None = None
    chunk_size: int | None = None
    following: bool = False
    progress: bool = False
    time_limit: float | None = None
    max_memory: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "trials", as_int(self.trials, "trials", minimum=0))
        object.__setattr__(self, "agents", check_int_range(self.agents, "agents"))
        object.__setattr__(self, "obstacles", check_density_range(self.obstacles, "obstacles"))
        as_choice(self.policy, "policy", ("paper", "safe"))
        object.__setattr__(self, "seed", as_int(self.seed, "seed", minimum=0))
        if self.workers is not None:  # -1: every CPU, as for plan_transition
            try:
                object.__setattr__(self, "workers", as_workers(self.workers))
            except InvalidInputError:
                raise InvalidInputError(
                    f"workers must be an integer >= 1, -1 or None, got {self.workers!r}"
                ) from None
        as_optional_int(self.chunk_size, "chunk_size", minimum=1)
        as_bool(self.following, "following")
        object.__setattr__(self, "time_limit", as_time_limit(self.time_limit))
        if self.max_memory is not None:
            object.__setattr__(self, "max_memory", resolve_max_memory(self.max_memory))
        if self.dask is not None and not isinstance(self.dask, str):
            raise InvalidInputError(f"dask must be 'local', an address or None, got {self.dask!r}")


@dataclass(frozen=True)
class RatioStats:
    """Mean, median, 95th percentile and maximum of a ratio (``nan`` when empty).

    Attributes
    ----------
    mean, median, p95, max : float
        The statistics of the ratio.
    """

    mean: float
    median: float
    p95: float
    max: float

    @classmethod
    def of(cls, values: NDArray[np.float64]) -> RatioStats:
        """The statistics of ``values`` (all ``nan`` when there are none).

        Parameters
        ----------
        values : ndarray of float
            The ratios.
        """
        if len(values) == 0:
            return cls(math.nan, math.nan, math.nan, math.nan)
        return cls(
            float(np.mean(values)),
            float(np.median(values)),
            float(np.percentile(values, 95)),
            float(np.max(values)),
        )


@dataclass(frozen=True)
class TimeStats:
    """Wall time of the campaign and mean / median / max plan time, in seconds.

    Attributes
    ----------
    wall : float
        Wall time of the campaign, seconds.
    plan_mean, plan_median, plan_max : float
        Mean, median and largest plan time of a trial, seconds.
    """

    wall: float
    plan_mean: float
    plan_median: float
    plan_max: float


@dataclass(frozen=True)
class CampaignReport:
    """The result of :func:`run_campaign`.

    In the ratio statistics a zero lower bound counts as ratio 1 when the value
    is 0 too.

    Attributes
    ----------
    config : CampaignConfig
        The campaign's settings.
    counts : dict of str to int
        Number of trials of each outcome of :data:`OUTCOMES`.
    makespan_ratio, soc_ratio : RatioStats
        Makespan / ``lb_makespan`` and sum of costs / ``lb_sum_of_costs`` over the
        ``done`` trials.
    repaired, completed : int
        Trials that needed a repair / the completion phase.
    repairs_total, completion_rounds_total : int
        Repairs and completion rounds summed over the trials.
    failures : tuple of (int, str, str or None, str)
        ``(index, outcome, file or None, message)`` of each failing trial.
    timings : TimeStats
        Wall time and plan times.
    backend : str
        Where the trials ran (e.g. ``"local 2 processes"`` or ``"dask ADDRESS"``).
    finished : int
        The number of trials run.
    stopped : bool
        The campaign's ``time_limit`` left the other trials out.
    """

    config: CampaignConfig
    counts: dict[str, int]
    makespan_ratio: RatioStats
    soc_ratio: RatioStats
    repaired: int
    completed: int
    repairs_total: int
    completion_rounds_total: int
    failures: tuple[tuple[int, str, str | None, str], ...]
    timings: TimeStats
    backend: str = "local"
    finished: int = 0
    stopped: bool = False

    @property
    def n_failures(self) -> int:
        return len(self.failures)

    def to_dict(self, *, timings: bool = True) -> dict[str, Any]:
        """A JSON-able dict (``format: gridform/verify@1``); ``timings=False`` drops
        the machine-dependent parts (timings, backend, workers), for comparisons.

        Parameters
        ----------
        timings : bool
            Keep the machine-dependent parts.
        """
        cfg = asdict(self.config)
        cfg["agents"], cfg["obstacles"] = list(self.config.agents), list(self.config.obstacles)
        if not timings:
            for key in ("workers", "dask", "chunk_size", "progress"):
                cfg.pop(key)
        d: dict[str, Any] = {
            "format": VERIFY_V1,
            "config": cfg,
            "counts": dict(self.counts),
            "failures_total": self.n_failures,
            "makespan_ratio": asdict(self.makespan_ratio),
            "soc_ratio": asdict(self.soc_ratio),
            "repaired": self.repaired,
            "completed": self.completed,
            "repairs_total": self.repairs_total,
            "completion_rounds_total": self.completion_rounds_total,
            "finished": self.finished,
            "stopped_at_time_limit": self.stopped,
            "failures": [
                {"index": i, "outcome": o, "file": f, "message": m} for i, o, f, m in self.failures
            ],
        }
        if timings:
            d["backend"] = self.backend
            d["timings"] = asdict(self.timings)
        return d

    def summary(self) -> str:
        """A few lines for people (what ``gridform verify`` prints)."""
        c, cfg = self.counts, self.config
        lines = [
            f"verify: {cfg.trials} trials, policy={cfg.policy}, "
            f"agents {cfg.agents[0]}..{cfg.agents[1]}, "
            f"obstacles {cfg.obstacles[0]:g}..{cfg.obstacles[1]:g}, seed {cfg.seed} "
            f"({self.backend})",
            "  " + ", ".join(f"{k} {c[k]}" for k in OUTCOMES),
        ]
        if self.stopped:
            lines.append(
                f"  stopped at the time limit ({cfg.time_limit:g} s): {self.finished} of "
                f"{cfg.trials} trials finished"
            )
        for name, r in (("makespan/lb", self.makespan_ratio), ("soc/lb", self.soc_ratio)):
            lines.append(
                f"  {name:<12} mean {r.mean:.4f}  median {r.median:.4f}  "
                f"p95 {r.p95:.4f}  max {r.max:.4f}"
            )
        lines.append(
            f"  repaired {self.repaired} ({self.repairs_total} repairs), "
            f"completion phase {self.completed} ({self.completion_rounds_total} rounds)"
        )
        t = self.timings
        lines.append(
            f"  wall {t.wall:.2f} s; plan time mean {t.plan_mean * 1e3:.2f} ms, "
            f"median {t.plan_median * 1e3:.2f} ms, max {t.plan_max * 1e3:.2f} ms"
        )
        for i, o, f, m in self.failures[:10]:
            first = m.splitlines()[0] if m else ""
            lines.append(f"  FAIL trial {i}: {o}{' -> ' + f if f else ''}  {first}")
        if len(self.failures) > 10:
            lines.append(f"  ... and {len(self.failures) - 10} more failures")
        return "\n".join(lines)


def parse_range(text: str, *, name: str, kind: type = int) -> tuple[Any, Any]:
    """Parse ``"LO..HI"`` (or a single value ``"V"``, meaning ``V..V``).

    Parameters
    ----------
    text : str
        ``"LO..HI"`` or ``"V"``.
    name : str
        The option's name, for the error message.
    kind : type
        ``int`` or ``float``: the type of the bounds.

    Raises
    ------
    InvalidInputError
        Not of that form, or ``LO > HI``; the message names ``name`` and ``text``.

    Examples
    --------
    >>> parse_range("5..50", name="--agents")
    (5, 50)
    >>> parse_range("0..0.3", name="--obstacles", kind=float)
    (0.0, 0.3)
    >>> parse_range("7", name="--agents")
    (7, 7)
    """
    what = "integers" if kind is int else "numbers"
    parts = str(text).split("..")
    if len(parts) == 1:
        parts = parts * 2
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = (kind(p.strip()) for p in parts)
    except ValueError:
        raise InvalidInputError(
            f"{name} must be a range LO..HI of {what} (e.g. "
            f"{'5..50' if kind is int else '0..0.3'}), got {text!r}"
        ) from None
    if kind is float and not all(math.isfinite(v) for v in (lo, hi)):
        raise InvalidInputError(f"{name} must be finite, got {text!r}")
    if lo > hi:
        raise InvalidInputError(f"{name} must have LO <= HI, got {text!r}")
    return lo, hi


# ------------------------------------------------------------------- campaign


def _chunks(trials: int, size: int) -> list[range]:
    return [range(a, min(a + size, trials)) for a in range(0, trials, size)]


def _iter_local(
    cfg: CampaignConfig, chunks: list[range], workers: int, end: float | None, mem: float
) -> Iterator[list[TrialResult]]:
    args = (cfg.seed, cfg.agents, cfg.obstacles, cfg.policy, cfg.following, end, mem)
    if workers == 1:
        for ch in chunks:
            yield _run_chunk(args[0], ch, *args[1:])
        return
    import multiprocessing

    before = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
    stopped = True
    try:
        futs = [pool.submit(_run_chunk, args[0], ch, *args[1:]) for ch in chunks]
        # at the deadline (and a grace second for the chunks to return what finished)
        # the chunks still running are dropped and their processes stopped
        wait = None if end is None else max(0.0, end - time.time()) + DEADLINE_GRACE
        try:
            for fut in as_completed(futs, timeout=wait):
                yield fut.result()
        except FuturesTimeout:
            return
        stopped = False
    finally:  # also on Ctrl-C: no worker left running, none printing a traceback
        pool.shutdown(wait=not stopped, cancel_futures=True)
        if stopped:
            for proc in set(multiprocessing.active_children()) - before:
                proc.terminate()


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it stops the workers)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _iter_dask(
    cfg: CampaignConfig, chunks: list[range], end: float | None, mem: float
) -> Iterator[list[TrialResult]]:
    try:
        from distributed import Client, LocalCluster
        from distributed import as_completed as dask_completed
    except ImportError:
        raise InvalidInputError(
            "dask=" + repr(cfg.dask) + " needs the optional extra: pip install 'gridform[dask]'"
        ) from None
    cluster = None
    if cfg.dask == "local":
        cluster = LocalCluster(
            host="127.0.0.1", n_workers=cfg.workers or 2, threads_per_worker=1,
            processes=True, dashboard_address=None,
        )  # fmt: skip
        client = Client(cluster)
    else:
        client = Client(cfg.dask)
    try:
        args = (cfg.agents, cfg.obstacles, cfg.policy, cfg.following, end, mem)
        futs = [client.submit(_run_chunk, cfg.seed, list(ch), *args, pure=False) for ch in chunks]
        for fut in dask_completed(futs):
            yield fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _ratios(values: NDArray[np.int64], lbs: NDArray[np.int64]) -> NDArray[np.float64]:
    v, lb = values.astype(np.float64), lbs.astype(np.float64)
    safe = np.where(lb > 0, lb, 1.0)
    return np.where(lb > 0, v / safe, np.where(v == 0, 1.0, np.inf))


def _failure_file(cfg: CampaignConfig, i: int) -> str:
    assert cfg.failures_dir is not None
    return str(Path(cfg.failures_dir) / f"verify-{cfg.policy}-seed{cfg.seed}-trial{i}.json")


def run_campaign(config: CampaignConfig) -> CampaignReport:
    """Run a verification campaign and summarise it (see the module docstring).

    Parameters
    ----------
    config : CampaignConfig

    Returns
    -------
    CampaignReport

    Raises
    ------
    InvalidInputError
        ``config.dask`` is set and the ``dask`` extra is not installed.
    ResourceLimitError
        The largest instance of the range, on the workers running at once, needs
        more than ``config.max_memory`` (checked before any trial).
    TimeLimitError
        ``config.time_limit`` ran out before any trial finished.

    Examples
    --------
    >>> cfg = CampaignConfig(trials=3, agents=(2, 3), obstacles=(0.0, 0.2), seed=5, workers=1)
    >>> r = run_campaign(cfg)
    >>> sum(r.counts.values()), r.makespan_ratio.max >= 1.0
    (3, True)
    """
    cfg = config
    t0 = time.perf_counter()
    if cfg.dask is not None:
        workers, backend = cfg.workers or 2, f"dask {cfg.dask}"
    else:
        workers = cfg.workers or os.cpu_count() or 1
        backend = f"local {workers} process{'es' if workers > 1 else ''}"
    size = cfg.chunk_size or max(1, min(200, math.ceil(cfg.trials / (8 * workers))))
    chunks = _chunks(cfg.trials, size)
    mem = _check_campaign_memory(cfg, min(workers, len(chunks)))
    end = None if cfg.time_limit is None else time.time() + cfg.time_limit
    results: list[TrialResult] = []
    bar = None
    if cfg.progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.trials, unit="trial", desc=f"verify {cfg.policy}", leave=False)
    try:
        if cfg.dask is not None:
            it = _iter_dask(cfg, chunks, end, mem)
        else:
            it = _iter_local(cfg, chunks, workers, end, mem)
        for part in it:
            results.extend(part)
            if bar is not None:
                bar.update(len(part))
                fails = sum(r.outcome in FAILURES for r in results)
                bar.set_postfix(failures=fails, refresh=False)
    finally:
        if bar is not None:
            bar.close()
    results.sort(key=lambda r: r.index)
    if cfg.trials and not results:
        raise TimeLimitError(
            f"time limit of {cfg.time_limit:g} s reached before any trial finished; "
            "raise time_limit= (command line: --time-limit S)"
        )
    return _report(cfg, results, time.perf_counter() - t0, backend)


def _check_campaign_memory(cfg: CampaignConfig, at_once: int) -> float:
    """Refuse a campaign whose largest instance, on ``at_once`` workers, is over the limit.

    Returns the limit of one trial (bytes), passed to the workers.
    """
    mem = cfg.max_memory if cfg.max_memory is not None else default_max_memory()
    n = cfg.agents[1]
    side = 2 * n + 1
    need = transition_memory((side, side), n, bfs=cfg.obstacles[1] > 0, span=2 * side)
    what = f"a campaign with {n} agents on {side}x{side} grids"
    if at_once > 1:
        what += f" on {at_once} workers at once"
    check_memory(need * max(at_once, 1), mem, what=what)
    return mem


def _report(
    cfg: CampaignConfig, results: list[TrialResult], wall: float, backend: str
) -> CampaignReport:
    counts = {k: 0 for k in OUTCOMES}
    for r in results:
        counts[r.outcome] += 1
    done = [r for r in results if r.outcome == "done"]
    mk = _ratios(np.array([r.makespan for r in done], dtype=np.int64),
                 np.array([r.lb_makespan for r in done], dtype=np.int64))  # fmt: skip
    sc = _ratios(np.array([r.sum_of_costs for r in done], dtype=np.int64),
                 np.array([r.lb_sum_of_costs for r in done], dtype=np.int64))  # fmt: skip
    failures = []
    for r in results:
        if r.outcome not in FAILURES:
            continue
        path = None
        if cfg.failures_dir is not None:
            Path(cfg.failures_dir).mkdir(parents=True, exist_ok=True)
            path = _failure_file(cfg, r.index)
            inst = generate_one(cfg.seed, r.index, cfg.agents, cfg.obstacles, cfg.following)
            save_instance(inst, path, overwrite=True)
        failures.append((r.index, r.outcome, path, r.message))
    pt = np.array([r.plan_time for r in results], dtype=np.float64)
    timings = TimeStats(
        wall=wall,
        plan_mean=float(pt.mean()) if len(pt) else math.nan,
        plan_median=float(np.median(pt)) if len(pt) else math.nan,
        plan_max=float(pt.max()) if len(pt) else math.nan,
    )
    return CampaignReport(
        config=cfg,
        counts=counts,
        makespan_ratio=RatioStats.of(mk),
        soc_ratio=RatioStats.of(sc),
        repaired=sum(r.repairs > 0 for r in results),
        completed=sum(r.completion_rounds > 0 for r in results),
        repairs_total=sum(r.repairs for r in results),
        completion_rounds_total=sum(r.completion_rounds for r in results),
        failures=tuple(failures),
        timings=timings,
        backend=backend,
        finished=len(results),
        stopped=len(results) < cfg.trials,
    )
