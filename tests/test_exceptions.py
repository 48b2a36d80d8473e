"""The exception tree: builtin bases, and the plan a DeadlockError carries."""

from __future__ import annotations

import pickle

import pytest

from gridform import plan_transition
from gridform.exceptions import DeadlockError, GridformError


def test_deadlock_error_is_a_runtime_error_without_a_plan_by_default() -> None:
    err = DeadlockError("execution stopped")
    assert isinstance(err, GridformError) and isinstance(err, RuntimeError)
    assert err.plan is None and str(err) == "execution stopped"


def test_deadlock_error_keeps_its_plan_through_pickle() -> None:
    # the counterexample of issue 3 under the paper's policy (tests/test_transition.py)
    plan = plan_transition([[1, 1], [2, 1]], [[0, 3], [0, 0]], shape=(3, 4), policy="paper")
    assert plan.status == "deadlock"
    err = DeadlockError("stopped", plan=plan)
    assert err.plan is plan
    back = pickle.loads(pickle.dumps(err))  # campaigns send errors between processes
    assert str(back) == "stopped" and back.plan is not None
    assert back.plan.trajectory.tolist() == plan.trajectory.tolist()


def test_deadlock_error_plan_is_keyword_only() -> None:
    with pytest.raises(TypeError):
        DeadlockError("stopped", None)


def test_budget_warning_is_defined_in_exceptions_and_exported() -> None:
    import gridform
    import gridform.controller
    from gridform.exceptions import BudgetWarning

    assert BudgetWarning.__module__ == "gridform.exceptions"
    assert gridform.BudgetWarning is BudgetWarning is gridform.controller.BudgetWarning
    assert issubclass(BudgetWarning, UserWarning)
