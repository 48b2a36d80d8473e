"""plan_transition: the whole pipeline, checked by the independent validator."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gridform
from gridform import (
    InfeasibleTransitionError,
    InvalidFormationError,
    InvalidInputError,
    InvalidObstaclesError,
    named_formation,
    plan_transition,
    validate,
)
from gridform.grid import parse_ascii
from gridform.paths import allocate_paths, balance_paths, bfs_path, l1_path

# The counterexample of issue 3, on a 3x4 grid (found by search, written out):
# agent 0 sits on (1, 1) and must go up to (0, 1) then (0, 0); agent 1, behind it
# at (2, 1), must pass (1, 1) and (0, 1) on its way to (0, 3). LBFS gives the token
# of (0, 1) to agent 1 (3 rules left after it, against 1 for agent 0): agent 0
# waits for the token, agent 1 waits for agent 0's cell. Min-sum assignment and
# goal-cell balancing do not see it.
CE_START = [[1, 1], [2, 1]]
CE_TARGET = [[0, 3], [0, 0]]
CE_SHAPE = (3, 4)


def test_counterexample_deadlocks_under_paper_policy():
    plan = plan_transition(CE_START, CE_TARGET, shape=CE_SHAPE, policy="paper")
    assert plan.status == "deadlock"
    assert [p.tolist() for p in plan.paths] == [
        [[1, 1], [0, 1], [0, 0]],
        [[2, 1], [1, 1], [0, 1], [0, 2], [0, 3]],
    ]
    assert plan.deadlock is not None and plan.deadlock.step == 0
    assert {(w.agent, w.reason, w.blocker) for w in plan.deadlock.waits} == {
        (0, "token", 1),
        (1, "occupied", 0),
    }
    assert "waits for (0, 1), whose token is held by agent 1" in plan.deadlock.describe()
    # the kinematics up to the deadlock are still valid
    assert validate(plan) == []


def test_counterexample_completes_under_safe_policy():
    plan = plan_transition(CE_START, CE_TARGET, shape=CE_SHAPE, method="pipeline")
    assert plan.status == "done"
    assert validate(plan) == []
    assert plan.metrics.makespan == 4
    assert plan.metrics.lb_makespan == 3  # (1,1)->(0,3) and (2,1)->(0,0), 3 moves each
    assert not plan.metrics.optimal
    # the exact model finds the 3-step plan the pipeline misses, and proves it
    best = plan_transition(CE_START, CE_TARGET, shape=CE_SHAPE)
    assert best.metrics.method == "auto" and validate(best) == []
    assert (best.metrics.makespan, best.metrics.optimal) == (3, True)


def test_paper_balancing_taken_literally_never_settles():
    # n (longer) crosses m's goal (0, 1) -> swap; then m is the longer one and crosses
    # n's new goal (0, 1) -> swap back, and so on: only the bound stops it
    p = [np.array([[0, 0], [0, 1], [0, 2], [0, 3]]), np.array([[1, 1], [0, 1]])]
    _, swaps = balance_paths(p, mode="literal", max_swaps=10)
    assert swaps == 10
    # the arrival reading: n reaches (0, 1) no later than m, nothing to do
    assert balance_paths(p, mode="paper", max_swaps=10)[1] == 0
    q = [np.array([[0, 0], [0, 1], [0, 2], [0, 3]]), np.array([[1, 2], [0, 2]])]
    assert balance_paths(q, mode="paper", max_swaps=10)[1] == 1


def test_bfs_paths_equal_l1_paths_on_open_grid():
    rng = np.random.default_rng(5)
    free = np.ones((7, 9), dtype=bool)
    for _ in range(50):
        a, b = rng.integers(0, 7, 2), rng.integers(0, 9, 2)
        a[0], b[0] = a[0] % 7, b[0] % 7
        assert bfs_path(free, a, b).tolist() == l1_path(a, b).tolist()


def test_paper_v_to_line_five_agents():
    plan = plan_transition(named_formation("v", 5), named_formation("line", 5))
    assert plan.status == "done" and validate(plan) == []
    # V apex (4,5) -> line row 5: arms at rows 5, 6 -> lower bound 1 step
    assert plan.metrics.lb_makespan == 1
    assert plan.metrics.makespan == 1
    assert plan.metrics.sum_of_costs == plan.metrics.lb_sum_of_costs == 3


def test_matrix_inputs_and_obstacles():
    shape, O, F_s = parse_ascii(
        """
        o.#..
        o.#..
        .....
        """
    )
    target = [[0, 4], [1, 4]]
    plan = plan_transition(F_s, target, O, shape=shape)
    assert plan.status == "done"
    assert validate(plan) == []
    assert plan.metrics.lb_sum_of_costs == 14  # 8 + 6: around the wall


@st.composite
def instances(draw, dense=False):
    rows = draw(st.integers(2, 8))
    cols = draw(st.integers(2, 8))
    n_cells = rows * cols
    density = draw(st.sampled_from([0.0, 0.1, 0.25]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    O = rng.random((rows, cols)) < density
    free = np.flatnonzero(~O.ravel())
    if len(free) < 2:
        O[:] = False
        free = np.arange(n_cells)
    hi = max(1, len(free) // 2) if dense else max(1, min(8, len(free) // 2))
    n = draw(st.integers(1, hi))
    s = free[rng.permutation(len(free))[:n]]
    t = free[rng.permutation(len(free))[:n]]
    to_cells = lambda f: np.stack([f // cols, f % cols], axis=1)  # noqa: E731
    return to_cells(s), to_cells(t), O


@given(instances())
def test_property_safe_always_done_and_valid(inst):
    s, t, O = inst
    try:
        plan = plan_transition(s, t, O)
    except InfeasibleTransitionError:
        return
    assert plan.status == "done"
    assert validate(plan) == []
    assert plan.metrics.makespan >= plan.metrics.lb_makespan
    assert plan.metrics.sum_of_costs >= plan.metrics.lb_sum_of_costs


@given(instances(dense=True))
def test_property_safe_dense_instances(inst):
    s, t, O = inst
    try:
        plan = plan_transition(s, t, O)
    except InfeasibleTransitionError:
        return
    assert plan.status == "done"
    assert validate(plan) == []


@given(instances())
def test_property_paper_valid_and_deadlocks_reported(inst):
    s, t, O = inst
    try:
        plan = plan_transition(s, t, O, policy="paper")
    except InfeasibleTransitionError:
        return
    assert validate(plan) == []
    total_rules = sum(len(p) - 1 for p in plan.paths)
    assert plan.metrics.makespan <= total_rules  # bounded: one firing per step at least
    if plan.status == "deadlock":
        assert plan.deadlock is not None and plan.deadlock.waits
    else:
        assert plan.deadlock is None


@given(st.integers(3, 12), st.integers(0, 2**32 - 1))
def test_property_narrow_corridor(length, seed):
    # a one-cell-wide corridor with two bays: agents must pass one another in it
    rng = np.random.default_rng(seed)
    O = np.ones((3, length + 2), dtype=bool)
    O[1, :] = False
    O[0, 0] = O[2, 0] = O[0, -1] = O[2, -1] = False
    free = np.argwhere(~O)
    n = int(rng.integers(1, min(5, len(free) // 2) + 1))
    s = free[rng.permutation(len(free))[:n]]
    t = free[rng.permutation(len(free))[:n]]
    plan = plan_transition(s, t, O)
    assert plan.status == "done"
    assert validate(plan) == []


def _maze_instance():
    _, O, _ = parse_ascii(
        """
        ........
        .##.###.
        .#....#.
        .#.##.#.
        ...#....
        """
    )
    free = np.argwhere(~O)
    rng = np.random.default_rng(11)
    s, t = free[rng.permutation(len(free))[:10]], free[rng.permutation(len(free))[:10]]
    return s, t, O


@pytest.mark.parametrize(
    ("case", "options"),
    [
        ("wedge-circle", {}),
        ("wedge-circle", {"following": True}),
        ("wedge-circle", {"policy": "paper"}),
        ("maze", {}),
        ("maze", {"following": True, "spread": True}),
        ("maze", {"policy": "paper", "balance": False}),
        ("counterexample", {"policy": "paper"}),  # deadlocks: both engines stop alike
    ],
)
def test_engines_give_same_plan(case, options):
    """The matrix engine and the fast engine schedule the same paths the same way."""
    if case == "wedge-circle":
        s, t, O = named_formation("wedge", 12), named_formation("circle", 12), None
    elif case == "maze":
        s, t, O = _maze_instance()
    else:
        s, t, O = CE_START, CE_TARGET, np.zeros(CE_SHAPE, dtype=bool)
    a = plan_transition(s, t, O, method="pipeline", engine="matrix", **options)
    b = plan_transition(s, t, O, method="pipeline", engine="fast", **options)
    assert (a.engine, b.engine) == ("matrix", "fast")
    assert validate(a) == [] and validate(b) == []
    assert a.status == b.status
    np.testing.assert_array_equal(a.trajectory, b.trajectory)
    if case == "counterexample":
        assert a.status == "deadlock" and a.deadlock is not None and b.deadlock is not None
        assert a.deadlock.describe() == b.deadlock.describe()


def test_following_semantics():
    # three in a row moving right by one: a chain, one step under following
    s = [[0, 0], [0, 1], [0, 2]]
    t = [[0, 1], [0, 2], [0, 3]]
    strict = plan_transition(s, t, shape=(1, 4))
    assert strict.metrics.makespan == 3
    chain = plan_transition(s, t, shape=(1, 4), following=True)
    assert chain.metrics.makespan == 1
    assert validate(chain) == []
    assert validate(strict) == []


def test_top_level_api():
    for name in gridform.__all__:  # every exported name resolves (lazy ones too)
        assert getattr(gridform, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = gridform.nope


# ---------------------------------------------------------------- bad input
def test_different_agent_counts():
    with pytest.raises(InvalidFormationError, match="target has 3 agents, start has 2"):
        plan_transition([[0, 0], [0, 1]], [[1, 0], [1, 1], [1, 2]], shape=(3, 3))


def test_cells_off_grid():
    with pytest.raises(InvalidFormationError, match=r"start cell \(5, 0\) of agent 1 is off"):
        plan_transition([[0, 0], [5, 0]], [[1, 0], [1, 1]], shape=(3, 3))


def test_agent_on_obstacle():
    O = np.zeros((3, 3), bool)
    O[1, 1] = True
    with pytest.raises(InvalidObstaclesError, match=r"target cell \(1, 1\) of agent 0 is on"):
        plan_transition([[0, 0]], [[1, 1]], O)


def test_duplicate_cells():
    with pytest.raises(InvalidFormationError, match=r"start has agents \[0, 1\] on the same"):
        plan_transition([[0, 0], [0, 0]], [[1, 0], [1, 1]], shape=(3, 3))


def test_unreachable_target():
    O = np.zeros((3, 3), bool)
    O[0, 1] = O[1, 0] = O[1, 1] = True
    with pytest.raises(InfeasibleTransitionError, match=r"target cell \(0, 0\) cannot be"):
        plan_transition([[2, 2]], [[0, 0]], O)


def test_unmatchable_targets_name_a_cell():
    # two targets in a pocket that only one... both reachable but walled: (0,0),(0,1)
    # reachable from nowhere except each other -> infeasible
    O = np.zeros((3, 3), bool)
    O[1, 0] = O[1, 1] = O[0, 2] = True
    with pytest.raises(InfeasibleTransitionError, match=r"target cell \(0, [01]\)"):
        plan_transition([[2, 0], [0, 0]], [[0, 0], [0, 1]], O)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"policy": "fast"}, "policy must be 'paper' or 'safe', got 'fast'"),
        ({"engine": "gpu"}, "engine must be 'auto', 'matrix' or 'fast', got 'gpu'"),
        ({"distance": "l2"}, "distance must be 'auto', 'l1' or 'bfs', got 'l2'"),
        ({"following": "yes"}, "following must be True or False, got 'yes'"),
        ({"max_repairs": -1}, "max_repairs must be an integer >= 0, got -1"),
        (
            {"objective": "max"},
            "objective must be 'auto', 'sum', 'bottleneck' or 'balanced', got 'max'",
        ),
        ({"shape": (0, 3)}, r"shape must be positive, got \(0, 3\)"),
    ],
)
def test_bad_options(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        plan_transition([[0, 0]], [[0, 1]], **{"shape": (2, 2), **kwargs})


def test_l1_with_obstacles_rejected():
    O = np.zeros((2, 2), bool)
    O[1, 1] = True
    with pytest.raises(InvalidInputError, match="distance='l1' cannot be used with obstacles"):
        plan_transition([[0, 0]], [[0, 1]], O, distance="l1")


def test_allocate_paths_bfs_reports_unreachable():
    free = np.array([[True, False, True]])
    with pytest.raises(
        InfeasibleTransitionError, match=r"targets\[0\] \(0, 2\) cannot be reached from start"
    ):
        allocate_paths(np.array([[0, 0]]), np.array([[0, 2]]), free)


def test_safe_repair_and_completion_phase_are_exercised():
    # without balancing and with the paper's min-sum assignment, the counterexample
    # stops the engine at step 0; each repair re-plans from the same state and stops
    # again, so the completion phase has to finish the job
    plan = plan_transition(CE_START, CE_TARGET, shape=CE_SHAPE, objective="sum", balance=False)
    assert plan.status == "done"
    assert plan.metrics.repairs == 3
    assert plan.metrics.completion_rounds >= 1
    assert validate(plan) == []
    # the paths reported are the ones walked, ending where the agents end
    assert [tuple(p[-1]) for p in plan.paths] == [tuple(c) for c in plan.trajectory[-1]]
    again = plan_transition(
        CE_START, CE_TARGET, shape=CE_SHAPE, objective="sum", balance=False, max_repairs=0
    )
    assert again.status == "done" and again.metrics.repairs == 0
    assert validate(again) == []


@given(instances(dense=True))
def test_property_completion_phase_alone_reaches_the_targets(inst):
    from gridform.transition import _complete_by_shifts

    s, t, O = inst
    try:
        plan_transition(s, t, O)  # only to filter out infeasible instances
    except InfeasibleTransitionError:
        return
    frames, rounds = _complete_by_shifts(s, t, ~O)
    traj = np.concatenate([s[None], np.array(frames, dtype=np.int64).reshape(-1, len(s), 2)])
    from gridform.validator import validate_trajectory

    assert validate_trajectory(traj, shape=O.shape, obstacles=O, start=s, target=t) == []
    assert rounds <= len(s)


def _crowded_instance(seed: int = 101, side: int = 12, n: int = 40):
    rng = np.random.default_rng(seed)
    O = rng.random((side, side)) < 0.2
    free = np.flatnonzero(~O.ravel())
    cells = lambda f: np.stack([f // side, f % side], axis=1)  # noqa: E731
    s = cells(free[rng.permutation(len(free))[:n]])
    t = cells(free[rng.permutation(len(free))[:n]])
    return s, t, O


def test_improve_replans_to_a_shorter_makespan():
    s, t, O = _crowded_instance()
    kw = {"following": True, "objective": "bottleneck", "method": "pipeline"}
    base = plan_transition(s, t, O, **kw)
    better = plan_transition(s, t, O, improve=2, **kw)
    assert better.metrics.replans >= 1
    assert better.metrics.makespan < base.metrics.makespan
    assert better.metrics.makespan >= better.metrics.lb_makespan
    assert validate(better) == []
    # the re-planned schedule starts as the first one did
    tau = max(1, round(better.metrics.lb_makespan / 3))
    assert np.array_equal(better.trajectory[: tau + 1], base.trajectory[: tau + 1])


def test_replans_reuse_the_first_plans_searches(monkeypatch):
    """Re-plans go to the same targets on the same map: the BFS searches are made once."""
    import gridform.searches as A

    made = []
    original = A.TargetSearches.__init__
    monkeypatch.setattr(
        A.TargetSearches,
        "__init__",
        lambda self, *a, **k: made.append(1) or original(self, *a, **k),
    )
    s, t, O = _crowded_instance()
    plan = plan_transition(s, t, O, following=True, objective="bottleneck", improve=2)
    assert plan.metrics.replans >= 1
    assert len(made) == 1
    assert validate(plan) == []


@pytest.mark.parametrize("objective", ["sum", "balanced"])
def test_threads_do_not_change_the_plan(objective):
    s, t, O = _crowded_instance()
    one = plan_transition(s, t, O, following=True, objective=objective, improve=2)
    two = plan_transition(s, t, O, following=True, objective=objective, improve=2, workers=2)
    assert np.array_equal(one.trajectory, two.trajectory)
    assert one.metrics.lb_sum_of_costs == two.metrics.lb_sum_of_costs
    assert validate(two) == []
    with pytest.raises(InvalidInputError, match="workers must be a positive integer or -1"):
        plan_transition(s, t, O, workers=0)


@given(instances(dense=True), st.booleans())
def test_property_improve_never_worse_and_valid(inst, following):
    s, t, O = inst
    try:
        base = plan_transition(s, t, O, following=following)
    except InfeasibleTransitionError:
        return
    plan = plan_transition(s, t, O, following=following, improve=2)
    assert plan.status == "done"
    assert validate(plan) == []
    assert plan.metrics.makespan <= base.metrics.makespan


@pytest.mark.parametrize("bad", [-1, 1.5, True, "2"])
def test_bad_improve(bad):
    with pytest.raises(InvalidInputError, match="improve"):
        plan_transition([[0, 0]], [[0, 1]], shape=(1, 2), improve=bad)
