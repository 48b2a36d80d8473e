"""Memory and time limits (gridform.limits) in the API: refusals, deadlines, partial results."""

from __future__ import annotations

import math
import time
import tracemalloc

import numpy as np
import pytest

import gridform.transition as transition_module
import gridform.verify.campaign as campaign_module
from gridform import limits
from gridform.exceptions import InvalidInputError, ResourceLimitError, TimeLimitError
from gridform.mapf import solve_unlabeled
from gridform.transition import REPLAN_PATIENCE, plan_transition
from gridform.validator import validate
from gridform.verify import CampaignConfig, run_campaign

# the counterexample of test_transition: with objective="sum" and no balancing the
# first schedule stops at step 0, so a complete plan needs repairs (or completion)
CE_START, CE_TARGET, CE_SHAPE = [[1, 1], [2, 1]], [[0, 3], [0, 0]], (3, 4)


@pytest.mark.parametrize(
    ("text", "size"),
    [("512M", 512 << 20), ("2g", 2 << 30), ("1.5GiB", 3 << 29), ("100", 100), ("4KB", 4096)],
)
def test_parse_size(text, size):
    assert limits.parse_size(text) == size


@pytest.mark.parametrize("bad", ["", "-1G", "0", "12X", "G", "1e9"])
def test_parse_size_refuses(bad):
    with pytest.raises(InvalidInputError, match="--max-memory must be a size > 0"):
        limits.parse_size(bad)


def test_none_and_inf_mean_no_limit():
    assert limits.parse_size("none") == math.inf
    limits.check_memory(10**30, math.inf, what="anything")


def test_default_limit_is_half_the_machine_and_can_be_set():
    assert limits.default_max_memory() == 0.5 * limits.physical_memory()
    with limits.memory_limit(1234.0):
        assert limits.default_max_memory() == 1234.0
        with pytest.raises(ResourceLimitError, match=r"over the memory limit of 1\.2 KiB"):
            limits.check_memory(2000, what="x")
    assert limits.default_max_memory() == 0.5 * limits.physical_memory()


@pytest.mark.parametrize("bad", [0, -5, float("nan"), True, [1]])
def test_resolve_max_memory_refuses(bad):
    with pytest.raises(InvalidInputError, match="max_memory must be"):
        limits.resolve_max_memory(bad)


def test_estimate_grows_with_cells_agents_and_bfs():
    small = limits.transition_memory((10, 10), 5, bfs=False)
    assert limits.transition_memory((100, 100), 5, bfs=False) > small
    assert limits.transition_memory((10, 10), 50, bfs=False) > small
    assert limits.transition_memory((10, 10), 5, bfs=True) > small
    # the N x N term: 4x the agents, over 10x the bytes on a fixed grid
    a = limits.transition_memory((5000, 5000), 1000, bfs=False, span=0)
    b = limits.transition_memory((5000, 5000), 4000, bfs=False, span=0)
    assert b - a >= (4000**2 - 1000**2) * limits.BYTES_PER_PAIR


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"shape": (10**18, 10**18)}, r"on a 1000000000000000000x1000000000000000000 grid"),
        ({"shape": (100_000, 100_000)}, r"3 agents on a 100000x100000 grid needs about"),
    ],
)
def test_plan_transition_refuses_huge_grids_before_allocating(kwargs, match):
    tracemalloc.start()  # numpy reports its buffers to tracemalloc too
    try:
        with pytest.raises(ResourceLimitError, match=match):
            plan_transition(
                [[0, 0], [0, 1], [0, 2]], [[5, 0], [5, 1], [5, 2]], max_memory=8 << 30, **kwargs
            )
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20  # nothing grid-sized was allocated (one row would be 100 kB+)


def test_plan_transition_refuses_a_million_agents_before_checking_cells():
    side = 2001
    start = np.stack(np.divmod(np.arange(10**6), 1000), axis=1)
    with pytest.raises(ResourceLimitError, match=r"1000000 agents .* raise it with max_memory="):
        plan_transition(start, start + np.array([1000, 0]), shape=(side, side), max_memory="8G")


def test_max_memory_inf_and_small_limits():
    plan = plan_transition([[0, 0]], [[0, 3]], shape=(1, 4), max_memory=math.inf)
    assert plan.done and validate(plan) == []
    with pytest.raises(ResourceLimitError, match="over the memory limit of 100 B"):
        plan_transition([[0, 0]], [[0, 3]], shape=(1, 4), max_memory=100)


def test_optimal_method_checks_its_time_expanded_model():
    from gridform.grid import named_formation

    s, t = named_formation("column", 12), named_formation("line", 12)
    pipeline = plan_transition(s, t, method="pipeline")
    need = limits.transition_memory(pipeline.shape, 12, bfs=False)
    # room for the pipeline, not for the exact model
    with pytest.raises(ResourceLimitError, match=r"method='optimal' \(a time-expanded model"):
        plan_transition(s, t, method="optimal", max_memory=need + 1000)


def test_solve_unlabeled_passes_max_memory():
    with pytest.raises(ResourceLimitError, match="10 agents on a 1000x1000 grid"):
        solve_unlabeled(
            [[0, i] for i in range(10)],
            [[999, i] for i in range(10)],
            np.zeros((1000, 1000), bool),
            max_memory="64M",
        )


# ------------------------------------------------------------------------ time


def test_time_limit_before_any_complete_plan_raises():
    with pytest.raises(TimeLimitError, match="before a complete plan"):
        plan_transition(
            CE_START, CE_TARGET, shape=CE_SHAPE, objective="sum", balance=False, time_limit=1e-9
        )
    # without a limit the same call completes (repairs and the completion phase)
    plan = plan_transition(CE_START, CE_TARGET, shape=CE_SHAPE, objective="sum", balance=False)
    assert plan.done and plan.metrics.repairs > 0 and validate(plan) == []


def test_time_limit_reached_returns_the_pipeline_plan(monkeypatch):
    blocked = np.zeros((12, 12), bool)
    blocked[3:9, 5] = True
    rng = np.random.default_rng(3)
    free = np.argwhere(~blocked)
    idx = rng.choice(len(free), 40, replace=False)
    start, goal = free[idx[:20]], free[idx[20:]]
    calls = []
    real = transition_module._schedule

    def first_pass_then_expire(*a):  # the limit passes as the first pass ends
        out = real(*a)
        calls.append(1)
        return out

    monkeypatch.setattr(transition_module, "_schedule", first_pass_then_expire)
    monkeypatch.setattr(limits.Deadline, "expired", lambda self: self.end is not None and calls)
    plan = solve_unlabeled(start, goal, blocked, improve=50, time_limit=3600)
    assert plan.done and validate(plan) == []
    assert len(calls) == 1  # the first pass only: no re-plan started after the limit
    assert plan.metrics.replans == 0 and plan.metrics.method == "pipeline"


def test_replanning_stops_when_rounds_stop_improving(monkeypatch):
    """improve=10**6 makes a bounded number of re-plans, each from a new state."""
    blocked = np.zeros((16, 16), bool)
    blocked[2:14, 7:9] = True
    blocked[7:9, 7:9] = False
    rng = np.random.default_rng(0)
    free = np.argwhere(~blocked)
    idx = rng.choice(len(free), 60, replace=False)
    start, goal = free[idx[:30]], free[idx[30:]]
    seen: list[bytes] = []
    real = transition_module._schedule

    def spy(s, *rest):
        seen.append(np.asarray(s).tobytes())
        return real(s, *rest)

    monkeypatch.setattr(transition_module, "_schedule", spy)
    plan = solve_unlabeled(start, goal, blocked, improve=10**6, method="pipeline")
    assert plan.done and validate(plan) == []
    replans = len(seen) - 1 - plan.metrics.repairs
    assert replans <= (plan.metrics.replans + 1) * REPLAN_PATIENCE + plan.metrics.replans
    # never the same state twice between two kept re-plans
    assert len(seen) < 200


class _TickingWallClock:
    """A fake ``time`` module for the campaign: ``time()`` advances ``tick`` seconds
    each time it is read (the campaign reads it once before each trial), so a time
    limit of ``L`` leaves room for a known number of trials on any machine (the
    ticks are long: each trial's own limit, what is left, is real seconds)."""

    perf_counter = staticmethod(time.perf_counter)

    def __init__(self, tick: float) -> None:
        self.now, self.tick = 0.0, tick

    def time(self) -> float:
        self.now += self.tick
        return self.now


def test_campaign_time_limit_reports_what_finished(monkeypatch):
    # reads: 100 (end = 400), then 200, 300 before trials 0-1 (each trial gets what
    # is left, 200 and 100 s: far more than it needs on any machine), 400: stop
    monkeypatch.setattr(campaign_module, "time", _TickingWallClock(100.0))
    cfg = CampaignConfig(trials=10**6, agents=(5, 10), seed=2, workers=1, time_limit=300)
    report = run_campaign(cfg)
    assert report.stopped and report.finished == 2
    assert sum(report.counts.values()) == report.finished
    assert report.to_dict()["stopped_at_time_limit"] is True
    assert "stopped at the time limit (300 s)" in report.summary()


def test_campaign_time_limit_on_processes(monkeypatch):
    import multiprocessing

    if multiprocessing.get_start_method() != "fork":  # pragma: no cover
        pytest.skip("the fake clock reaches the workers only when they are forked")
    # each worker starts from the parent's first read (100, end = 550) and reads
    # 200, 300, 400, 500 before its first four trials (left: 350 ... 50 s), then
    # 600: it stops
    monkeypatch.setattr(campaign_module, "time", _TickingWallClock(100.0))
    cfg = CampaignConfig(trials=10**5, agents=(5, 8), seed=2, workers=2, time_limit=450)
    report = run_campaign(cfg)
    assert report.stopped and 0 < report.finished <= 2 * 4
    assert sum(report.counts.values()) == report.finished
    assert not multiprocessing.active_children()  # no worker left running


def test_campaign_without_a_limit_is_not_stopped():
    report = run_campaign(CampaignConfig(trials=3, agents=(3, 4), seed=1, workers=1))
    assert not report.stopped and report.finished == 3


def test_campaign_memory_is_checked_before_any_trial():
    cfg = CampaignConfig(trials=1, agents=(100_000, 100_000), workers=1, max_memory="8G")
    with pytest.raises(ResourceLimitError, match="a campaign with 100000 agents on 200001x200001"):
        run_campaign(cfg)


def test_campaign_accepts_workers_minus_one():
    import os

    assert CampaignConfig(workers=-1).workers == (os.cpu_count() or 1)


def test_check_time_refuses_only_within_a_deadline():
    from gridform.limits import Deadline, check_time, deadline_in_force

    check_time(1e9, what="a step")  # no deadline in force: nothing to refuse
    with deadline_in_force(Deadline.after(3600.0)):
        check_time(1.0, what="a step")
        with pytest.raises(TimeLimitError, match=r"a step would take about 7.2e\+03 s"):
            check_time(7200.0, what="a step")
    with deadline_in_force(Deadline(None)):
        check_time(1e9, what="a step")


def test_a_dense_assignment_is_refused_by_its_estimate_not_run():
    """scipy's assignment cannot be interrupted: one whose estimate exceeds the time
    left (and the floor) raises before it starts; one under the floor runs."""
    from gridform import assignment as asg
    from gridform.limits import (
        DENSE_ASSIGNMENT_SECONDS,
        UNINTERRUPTIBLE_FLOOR_SECONDS,
        Deadline,
        deadline_in_force,
    )

    n = 400
    assert DENSE_ASSIGNMENT_SECONDS * n**3 > UNINTERRUPTIBLE_FLOOR_SECONDS
    assert DENSE_ASSIGNMENT_SECONDS * (n // 2) ** 3 < UNINTERRUPTIBLE_FLOOR_SECONDS
    cost = np.random.default_rng(0).random((n, n))
    left = 0.5 * DENSE_ASSIGNMENT_SECONDS * n**3  # half the estimate
    with deadline_in_force(Deadline.after(left)):
        with pytest.raises(TimeLimitError, match=f"a dense {n} x {n} assignment"):
            asg.assign_targets(cost)
        half = n // 2  # under the floor: it runs
        assert sorted(asg.assign_targets(cost[:half, :half]).tolist()) == list(range(half))
    assert sorted(asg.assign_targets(cost).tolist()) == list(range(n))


@pytest.mark.parametrize("workers", [1, 2])
def test_searches_stop_between_chunks_at_the_deadline(workers):
    """run_all runs its first job, then stops at a passed deadline (issue 23: limits hold
    inside the first pass); no deadline in force: every job runs."""
    from gridform.searches import run_all

    ran: list[int] = []
    with limits.deadline_in_force(limits.Deadline.after(0.0)):
        with pytest.raises(TimeLimitError, match="during the BFS searches"):
            run_all(ran.append, [0, 1, 2, 3], workers, step="the BFS searches")
        run_all(ran.append, [4, 5], workers)  # no step: no check
    assert 0 in ran and 3 not in ran and {4, 5} <= set(ran)
    ran.clear()
    run_all(ran.append, [0, 1, 2, 3], workers)
    assert sorted(ran) == [0, 1, 2, 3]


def test_a_first_pass_of_many_searches_honours_the_time_limit(monkeypatch):
    """200 agents on a 250x250 map search in 4 chunks (scipy's BFS); a limit that has
    passed by the second chunk stops the pipeline before a complete plan: TimeLimitError,
    not a plan that overran the limit."""
    blocked = np.zeros((250, 250), bool)
    blocked[20:230, 125] = True
    free = np.argwhere(~blocked)
    idx = np.random.default_rng(1).choice(len(free), 400, replace=False)
    start, goal = free[idx[:200]], free[idx[200:]]
    monkeypatch.setattr(limits.Deadline, "expired", lambda self: self.end is not None)
    with pytest.raises(TimeLimitError, match="time limit passed during the BFS searches"):
        solve_unlabeled(start, goal, blocked, method="pipeline", time_limit=100)
    plan = solve_unlabeled(start, goal, blocked, method="pipeline")  # no limit: a plan
    assert plan.done


def _two_crossing_paths() -> list[np.ndarray]:
    return [np.array([[0, 0], [0, 1], [0, 2]]), np.array([[1, 1], [0, 1]])]


@pytest.mark.parametrize("engine", ["matrix", "fast"])
def test_every_stage_of_a_pass_stops_at_a_passed_deadline(engine):
    """Issue 23: the paths, the balancing and both engines check the deadline in
    force in their loops, so a first pass stops near the limit instead of running
    every remaining stage; without a deadline in force they run."""
    from gridform.des import build_model, run_engine
    from gridform.paths import allocate_paths, balance_paths

    free = np.ones((4, 5), dtype=bool)
    s, t = np.array([[0, 0], [3, 4]]), np.array([[3, 0], [0, 4]])
    model = build_model(_two_crossing_paths())
    with limits.deadline_in_force(limits.Deadline.after(0.0)):
        with pytest.raises(TimeLimitError, match="during the paths"):
            allocate_paths(s, t, free, spread=False)
        with pytest.raises(TimeLimitError, match="during the path balancing"):
            balance_paths(_two_crossing_paths())
        with pytest.raises(TimeLimitError, match="during the schedule"):
            run_engine(model, following=False, engine=engine)
    with limits.deadline_in_force(limits.Deadline.after(3600.0)):
        assert len(allocate_paths(s, t, free, spread=False)) == 2
        assert run_engine(model, following=False, engine=engine)[0].status == "done"


def test_the_sparse_path_stops_after_its_bottleneck_at_a_passed_deadline(monkeypatch):
    """The sparse path (forced on 60 agents) checks the deadline between its library
    calls: a deadline that passes during the bottleneck search stops it before the
    matching within the bottleneck and the min-sum bound (one OR-Tools call each)."""
    import gridform._grid_matching as grid_matching
    import gridform._sparse_assignment as sparse_module
    import gridform.assignment as asg
    from gridform.graph import free_labels

    monkeypatch.setattr(asg, "SPARSE_ABOVE", 5)
    rng = np.random.default_rng(3)
    blocked = rng.random((24, 26)) < 0.2
    blocked[:, :2] = False
    free = np.argwhere(~blocked)
    lab = free_labels(~blocked)
    free = free[lab[tuple(free.T)] == np.bincount(lab[lab > 0]).argmax()]
    cells = free[rng.permutation(len(free))]
    s, t = cells[:60], cells[60:120]
    real = grid_matching.certified_bottleneck  # (the sparse path's name for it is patched)
    state = {"armed": True, "passed": False}

    def bottleneck_then_expire(*args, **kwargs):
        out = real(*args, **kwargs)
        state["passed"] = state["armed"]  # the deadline passes as the search returns
        return out

    monkeypatch.setattr(sparse_module, "certified_bottleneck", bottleneck_then_expire)
    monkeypatch.setattr(limits.Deadline, "expired", lambda self: state["passed"])
    with pytest.raises(TimeLimitError, match="during the bottleneck assignment"):
        solve_unlabeled(s, t, blocked, following=True, method="pipeline", time_limit=100)
    state["armed"] = state["passed"] = False
    plan = solve_unlabeled(s, t, blocked, following=True, method="pipeline", time_limit=100)
    assert plan.done and validate(plan) == []
