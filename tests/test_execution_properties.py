"""Property tests: random valid plans x random delay models, checked by the validator.

Whatever the delays, an execution never brings two robots closer than one cell,
never deadlocks, and ends every robot on its target — judged by
:func:`gridform.validator.validate_execution`, which shares no code with the executor.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gridform import plan_transition
from gridform.exceptions import InfeasibleError
from gridform.execution import DelayModel, execute
from gridform.mapf import solve_unlabeled
from gridform.validator import validate, validate_execution

delay_models = st.builds(
    DelayModel,
    p_stall=st.floats(0, 1),
    stall_mean=st.floats(0.05, 3),
    stall_distribution=st.sampled_from(["exponential", "uniform", "fixed"]),
    jitter=st.floats(0, 2),
    speed_min=st.floats(0.3, 1),
    speed_max=st.floats(1, 3),
    late_start=st.floats(0, 4),
)


@st.composite
def instances(draw):
    rows, cols = draw(st.integers(3, 12)), draw(st.integers(3, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    blocked = rng.random((rows, cols)) < draw(st.floats(0, 0.25))
    free = np.argwhere(~blocked)
    n = draw(st.integers(1, max(1, min(30, len(free) // 2))))
    if len(free) < 2 * n:
        blocked[:] = False
        free = np.argwhere(~blocked)
    idx = rng.permutation(len(free))
    return blocked, free[idx[:n]], free[idx[n : 2 * n]]


def _check(plan, model, seed):
    assert validate(plan) == []
    ex = execute(plan, model, rng=seed)
    doc = ex.to_dict()
    assert validate_execution(doc) == []  # separation >= 1, times, moves, targets, metrics
    final = np.array([r["samples"][-1][1:] for r in doc["robots"]])
    assert np.array_equal(final, plan.trajectory[-1])  # every robot on its target
    assert ex.metrics.min_separation is None or ex.metrics.min_separation >= 1 - 1e-9
    assert (ex.waiting >= 0).all()
    _check_recurrence(ex)


def _check_recurrence(ex):
    """The event loop's times obey the supervisor's rule, move by move."""
    p, d = ex.precedence, ex.delays
    first = np.zeros(p.n_moves, dtype=bool)
    first[p.move_offset[:-1][p.move_offset[:-1] < p.move_offset[1:]]] = True
    ready = np.where(first, d.late[p.agent], np.r_[0.0, ex.arrive[:-1]])
    released = np.where(p.after >= 0, ex.arrive[np.maximum(p.after, 0)], 0.0)
    assert np.array_equal(ex.start, np.maximum(ready + d.stall, released))
    assert np.allclose(ex.arrive, ex.start + d.duration)


@settings(max_examples=150)
@given(instances(), st.booleans(), delay_models, st.integers(0, 1000))
def test_transition_plans_execute_safely(inst, following, model, seed):
    blocked, start, target = inst
    try:
        plan = plan_transition(start, target, blocked, following=following)
    except InfeasibleError:
        return
    if plan.status == "done":
        _check(plan, model, seed)


@settings(max_examples=80)
@given(instances(), st.booleans(), delay_models, st.integers(0, 1000))
def test_solve_plans_execute_safely(inst, following, model, seed):
    blocked, start, target = inst
    try:
        plan = solve_unlabeled(start, target, blocked, following=following)
    except InfeasibleError:
        return
    if plan.status == "done":
        _check(plan, model, seed)
