"""The validator, the oracle of every other test: hand-made bad plans and runs."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gridform.validator import Violation, validate, validate_run, validate_trajectory

DATA = Path(__file__).parent / "data"


def kinds(violations: list[Violation]) -> list[str]:
    return [v.kind for v in violations]


def only(violations: list[Violation], kind: str) -> Violation:
    found = [v for v in violations if v.kind == kind]
    assert len(found) == 1, violations
    return found[0]


# ------------------------------------------------------------------ trajectories


def test_valid_trajectory_has_no_violation():
    traj = [
        [[0, 0], [2, 2]],
        [[0, 1], [2, 2]],
        [[1, 1], [2, 1]],
        [[1, 1], [2, 0]],
    ]
    assert (
        validate_trajectory(traj, shape=(3, 3), start=[[0, 0], [2, 2]], target=[[2, 0], [1, 1]])
        == []
    )


def test_vertex_conflict():
    traj = [[[0, 0], [0, 2]], [[0, 1], [0, 1]]]
    v = only(validate_trajectory(traj, shape=(1, 3)), "vertex")
    assert (v.step, v.agents, v.cells) == (1, (0, 1), ((0, 1),))
    assert "agents 0 and 1 both on (0, 1)" in v.message


def test_three_agents_on_one_cell_is_one_vertex_violation():
    traj = [[[0, 1], [1, 1], [1, 1], [1, 1]]]
    v = only(validate_trajectory(traj, shape=(2, 2)), "vertex")
    assert (v.step, v.agents, v.cells) == (0, (1, 2, 3), ((1, 1),))


@pytest.mark.parametrize("following", [False, True])
def test_swap_is_always_rejected(following):
    traj = [[[0, 0], [0, 1]], [[0, 1], [0, 0]]]
    out = validate_trajectory(traj, shape=(1, 2), following=following)
    assert kinds(out) == ["swap"]
    assert (out[0].step, out[0].agents, out[0].cells) == (1, (0, 1), ((0, 0), (0, 1)))


def test_following_rejected_by_default_allowed_with_following_true():
    traj = [[[0, 1], [0, 0]], [[0, 2], [0, 1]]]
    v = only(validate_trajectory(traj, shape=(1, 3)), "following")
    assert (v.step, v.agents, v.cells) == (1, (1, 0), ((0, 1),))
    assert validate_trajectory(traj, shape=(1, 3), following=True) == []


def test_rotation_is_following_not_swap():
    # four agents turn around a 2x2 square: allowed in MAPF, not under the paper's rule
    traj = [[[0, 0], [0, 1], [1, 1], [1, 0]], [[0, 1], [1, 1], [1, 0], [0, 0]]]
    assert validate_trajectory(traj, shape=(2, 2), following=True) == []
    out = validate_trajectory(traj, shape=(2, 2))
    assert kinds(out) == ["following"] * 4
    assert sorted(v.agents for v in out) == [(0, 1), (1, 2), (2, 3), (3, 0)]


def test_jump_diagonal_and_long():
    traj = [[[0, 0], [2, 2]], [[1, 1], [2, 0]]]
    out = validate_trajectory(traj, shape=(3, 3))
    assert kinds(out) == ["jump", "jump"]
    assert [(v.step, v.agents, v.cells) for v in out] == [
        (1, (0,), ((0, 0), (1, 1))),
        (1, (1,), ((2, 2), (2, 0))),
    ]


@pytest.mark.parametrize(
    "obstacles", [np.array([[False, True, False]]), [[0, 1]], np.array([[0, 1, 0]])]
)
def test_obstacle_matrix_or_cells(obstacles):
    traj = [[[0, 0]], [[0, 1]], [[0, 2]]]
    v = only(validate_trajectory(traj, shape=(1, 3), obstacles=obstacles), "obstacle")
    assert (v.step, v.agents, v.cells) == (1, (0,), ((0, 1),))


def test_off_grid_is_reported_and_not_looked_up_as_obstacle():
    traj = [[[0, 0]], [[0, -1]], [[1, -1]], [[1, 0]]]
    out = validate_trajectory(traj, shape=(2, 1), obstacles=np.ones((2, 1), bool) * False)
    assert kinds(out) == ["off_grid", "off_grid"]
    assert [(v.step, v.cells) for v in out] == [(1, ((0, -1),)), (2, ((1, -1),))]
    assert "off the 2x1 grid" in out[0].message


def test_start_mismatch_agent_by_agent():
    traj = [[[0, 0], [0, 1]]]
    out = validate_trajectory(traj, shape=(1, 2), start=[[0, 1], [0, 0]])
    assert kinds(out) == ["start", "start"]
    assert out[0].agents == (0,) and out[0].cells == ((0, 0), (0, 1))


def test_target_is_a_set_order_does_not_matter():
    traj = [[[0, 0], [0, 1]]]
    assert validate_trajectory(traj, shape=(1, 2), target=[[0, 1], [0, 0]]) == []


def test_wrong_final_formation_reports_missing_and_extra():
    traj = [[[0, 0], [0, 1]], [[1, 0], [0, 1]]]
    out = validate_trajectory(traj, shape=(2, 2), target=[[0, 1], [1, 1]])
    assert kinds(out) == ["target", "target"]
    extra, missing = out
    assert (extra.step, extra.agents, extra.cells) == (1, (0,), ((1, 0),))
    assert (missing.step, missing.agents, missing.cells) == (1, (), ((1, 1),))
    assert "not reached by any agent" in missing.message


def test_every_violation_is_reported_not_only_the_first():
    traj = [[[0, 0], [0, 2]], [[1, 1], [0, 2]], [[0, 1], [0, 1]], [[0, 1], [0, 3]]]
    out = validate_trajectory(traj, shape=(2, 3), obstacles=[[1, 1]])
    assert [(v.kind, v.step) for v in out] == [
        ("jump", 1),
        ("obstacle", 1),
        ("vertex", 2),
        ("jump", 3),
        ("off_grid", 3),
    ]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"trajectory": [[[0, 0]], [[0, 1], [0, 0]]]}, "not a rectangular array"),
        ({"trajectory": [[0, 0], [0, 1]]}, r"shape \(T\+1, N, 2\)"),
        ({"trajectory": [[[0, 0.5]]]}, "must be integers"),
        ({"trajectory": [[["a", "b"]]]}, "integer cells"),
        ({"shape": (0, 3)}, "shape must be positive"),
        ({"shape": "big"}, "shape must be a pair"),
        ({"start": [[0, 0], [0, 1]]}, "start has 2 agents, the trajectory has 1"),
        ({"target": [[0, 0, 0]]}, r"target must have shape \(N, 2\)"),
        ({"obstacles": [[5, 5]]}, r"obstacles cell \(5, 5\) is off"),
        ({"trajectory": np.zeros((0, 1, 2), int)}, "no steps"),
    ],
)
def test_malformed_input_is_a_shape_violation(kwargs, match):
    args: dict[str, Any] = {"trajectory": [[[0, 0]]], "shape": (2, 2), **kwargs}
    out = validate_trajectory(args.pop("trajectory"), **args)
    assert kinds(out) == ["malformed"]
    assert re.search(match, out[0].message), out[0].message


# ------------------------------------------------------------- property tests


def reference(traj: np.ndarray, shape: tuple[int, int], following: bool) -> set[tuple]:
    """A brute-force pure-Python reading of the rules, for differential tests."""
    rows, cols = shape
    found: set[tuple] = set()
    steps, n = traj.shape[0], traj.shape[1]
    for k in range(steps):
        for i in range(n):
            r, c = traj[k, i]
            if not (0 <= r < rows and 0 <= c < cols):
                found.add(("off_grid", k, (i,)))
        cells: dict[tuple[int, int], list[int]] = {}
        for i in range(n):
            cells.setdefault(tuple(traj[k, i]), []).append(i)
        for agents in cells.values():
            if len(agents) > 1:
                found.add(("vertex", k, tuple(agents)))
        if k == 0:
            continue
        for i in range(n):
            a, b = traj[k - 1, i], traj[k, i]
            if abs(a[0] - b[0]) + abs(a[1] - b[1]) > 1:
                found.add(("jump", k, (i,)))
            if (a == b).all():
                continue
            for j in range(n):
                if j == i or not (traj[k - 1, j] == b).all():
                    continue
                if (traj[k, j] == a).all():
                    found.add(("swap", k, (min(i, j), max(i, j))))
                elif not following:
                    found.add(("following", k, (i, j)))
    return found


@given(
    data=st.lists(
        st.lists(st.tuples(st.integers(-1, 3), st.integers(-1, 3)), min_size=3, max_size=3),
        min_size=1,
        max_size=5,
    ),
    following=st.booleans(),
)
def test_matches_a_brute_force_reading_of_the_rules(data, following):
    traj = np.array(data, dtype=np.int64)
    out = validate_trajectory(traj, shape=(3, 3), following=following)
    assert {(v.kind, v.step, v.agents) for v in out} == reference(traj, (3, 3), following)
    assert len(out) == len({(v.kind, v.step, v.agents) for v in out})  # no duplicates


@given(moves=st.lists(st.sampled_from([(0, 0), (0, 1), (1, 0), (0, -1), (-1, 0)]), max_size=20))
def test_a_single_agent_walking_on_an_open_grid_is_valid(moves):
    pos = [(20, 20)]
    for dr, dc in moves:
        pos.append((pos[-1][0] + dr, pos[-1][1] + dc))
    traj = np.array(pos)[:, None, :]
    assert validate_trajectory(traj, shape=(41, 41), start=[[20, 20]], target=[pos[-1]]) == []


# -------------------------------------------------------------------------- plans


def plan_dict() -> dict[str, Any]:
    return json.loads((DATA / "plan-ok.json").read_text())


def test_good_plan_dict_is_valid():
    assert validate(plan_dict()) == []


def test_plan_object_duck_typed():
    d = plan_dict()
    obstacles = np.zeros((2, 3), bool)
    obstacles[0, 2] = True
    plan = SimpleNamespace(
        shape=(2, 3),
        obstacles=obstacles,
        start=np.array(d["start"]),
        target=np.array(d["target"]),
        assigned=np.array(d["targets"]),
        paths=tuple(np.array(p) for p in d["paths"]),
        trajectory=np.array(d["trajectory"]),
        status="done",
        following=False,
    )
    assert validate(plan) == []
    bad = SimpleNamespace(**{**vars(plan), "obstacles": np.ones((2, 3), bool)})
    assert set(kinds(validate(bad))) == {"obstacle", "path"}


def test_deadlocked_plan_skips_target_but_checks_moves():
    d = plan_dict()
    d["status"] = "deadlock"
    d["trajectory"] = d["trajectory"][:2]
    d["metrics"] = {}  # the full plan's counts are not this trajectory's
    assert validate(d) == []
    d["trajectory"].append([[1, 1], [1, 1]])
    out = validate(d)
    assert kinds(out) == ["following", "vertex"]


def test_done_plan_that_stops_early_misses_its_target():
    d = plan_dict()
    d["trajectory"] = d["trajectory"][:2]
    out = validate(d)
    # cut short, the walks also stop before the paths end and the makespan is not 3
    assert set(kinds(out)) == {"target", "path", "metrics"}
    assert any("assigned target is (1, 2)" in v.message for v in out)


def test_targets_must_be_a_permutation_of_target():
    d = plan_dict()
    d["targets"] = [[1, 1], [1, 1]]
    d["paths"][1] = [[0, 1], [1, 1]]
    out = validate(d)
    assert "path" in kinds(out)
    assert any("not a permutation" in v.message for v in out)


@pytest.mark.parametrize(
    ("path", "match"),
    [
        ([[0, 0], [1, 1]], r"not 4-connected: \(0, 0\) -> \(1, 1\)"),
        ([[1, 0], [1, 1]], r"starts on \(1, 0\), not on its start \(0, 0\)"),
        ([[0, 0], [1, 0]], r"ends on \(1, 0\), not on its target \(1, 1\)"),
        ([[0, 0], [0, -1], [1, -1], [1, 0], [1, 1]], r"leaves the grid at \(0, -1\)"),
        ([[0, 0], [0, 1], [0, 2], [1, 2], [1, 1]], r"crosses the obstacle \(0, 2\)"),
        ([[0, 0], [0, 0], [1, 0], [1, 1]], None),  # a repeated cell (a wait) is fine
    ],
)
def test_bad_paths(path, match):
    d = plan_dict()
    d["paths"][0] = path
    out = validate(d)
    if match is None:
        assert out == []
    else:
        assert set(kinds(out)) == {"path"}
        assert all(v.agents == (0,) for v in out)
        assert re.search(match, out[0].message), out[0].message


def test_plan_checked_against_an_instance():
    d = plan_dict()
    inst = SimpleNamespace(
        shape=(2, 3),
        obstacles=None,
        start=[[0, 1], [0, 0]],
        target=[[1, 1], [1, 2]],
        following=False,
    )
    out = validate(d, inst)
    assert set(kinds(out)) == {"start", "path"}


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"grid": None}, "no 'grid'"),
        ({"trajectory": None}, "no 'trajectory'"),
        ({"status": "lost"}, "status must be 'done' or 'deadlock'"),
        ({"following": "yes"}, "following must be true or false"),
        ({"targets": [[1, 1]]}, "targets has 1 agents, start has 2"),
        ({"paths": "x"}, "paths must be a list"),
    ],
)
def test_malformed_plan_is_a_shape_violation(change, match):
    d = {**plan_dict(), **change}
    out = validate(d)
    assert kinds(out) == ["malformed"]
    assert match in out[0].message


# ---------------------------------------------------------------------------- runs


def run_dict() -> dict[str, Any]:
    return json.loads((DATA / "run-ok.json").read_text())


def test_good_run_is_valid():
    assert validate_run(run_dict()) == []


def test_run_jump():
    run = run_dict()
    run["frames"][2]["agents"][0] = [3, 2]  # two rows down while the center stays
    v = only(validate_run(run), "jump")
    assert (v.step, v.agents) == (2, (0,))


def test_run_collision_with_moving_obstacle():
    run = run_dict()
    run["frames"][2]["moving_obstacles"] = [[2, 2]]
    v = only(validate_run(run), "moving_obstacle")
    assert (v.step, v.agents, v.cells) == (2, (0,), ((2, 2),))


def test_run_agent_through_a_wall():
    run = run_dict()
    run["world"]["blocked"].append([2, 2])
    v = only(validate_run(run), "blocked")
    assert (v.step, v.agents, v.cells) == (2, (0,), ((2, 2),))


def test_run_non_uniform_shift():
    run = run_dict()
    run["frames"][1]["agents"] = [[1, 2], [1, 2]]  # agent 1 does not move with the center
    out = validate_run(run)
    v = only(out, "shift")
    assert (v.step, v.agents) == (1, (1,))
    assert "vertex" in kinds(out)


def test_run_shift_that_is_not_an_8_neighbour():
    run = run_dict()
    for f in run["frames"][1:]:
        f["center"] = [f["center"][0], f["center"][1] + 1]
        f["agents"] = [[r, c + 1] for r, c in f["agents"]]
    v = only(validate_run(run), "shift")
    assert v.step == 1 and "no 8-neighbour" in v.message


def test_run_diagonal_group_shift_is_allowed():
    run = run_dict()
    f = run["frames"][1]
    f["center"] = [2, 2]
    f["agents"] = [[2, 2], [2, 3]]
    run["frames"] = run["frames"][:2]
    run["status"] = "max_steps"  # it no longer ends on its goal
    assert validate_run(run) == []


def test_run_agent_moves_follow_the_paper_rule():
    run = run_dict()
    frames = run["frames"][:2]
    frames.append({**frames[1], "t": 2, "agents": [[1, 3], [1, 4]]})  # 0 follows 1
    frames.append({**frames[1], "t": 3, "agents": [[1, 4], [1, 3]]})  # then they swap
    run["frames"] = frames
    run["status"] = "max_steps"  # it no longer ends on its goal
    out = validate_run(run)
    assert kinds(out) == ["following", "swap"]
    run["following"] = True
    assert kinds(validate_run(run)) == ["swap"]


def mini_run(agents: list[list[list[int]]], times: list[int] | None = None) -> dict[str, Any]:
    """A run on an open 3x3 world whose center stays at (1, 1)."""
    frames = [
        {"t": t, "step": 0, "center": [1, 1], "agents": a, "moving_obstacles": []}
        for t, a in zip(times or range(len(agents)), agents, strict=True)
    ]
    return {
        "format": "gridform/run@1",
        "world": {"rows": 3, "cols": 3, "blocked": []},
        "moves_per_step": 1,
        "desired": [[0, 0]],
        "goal": [1, 1],
        "frames": frames,
        "status": "goal",
        "metrics": {},
    }


def test_run_off_world():
    v = only(validate_run(mini_run([[[0, 0]], [[0, -1]]])), "off_grid")
    assert (v.step, v.agents, v.cells) == (1, (0,), ((0, -1),))


def test_run_vertex():
    out = validate_run(mini_run([[[0, 0], [0, 2]], [[0, 1], [0, 1]]]))
    assert kinds(out) == ["vertex"]
    assert out[0].agents == (0, 1)


def test_run_time_must_increase_by_one():
    out = validate_run(mini_run([[[0, 0]], [[0, 0]]], times=[0, 2]))
    assert kinds(out) == ["time"]
    assert "t goes from 0 to 2" in out[0].message


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda r: r.pop("world"), "no 'world'"),
        (lambda r: r.update(format="gridform/plan@1"), "run format must be"),
        (lambda r: r.update(frames=[]), "no 'frames'"),
        (lambda r: r["frames"][1].pop("center"), r"frames\[1\] has no 'center'"),
        (lambda r: r["frames"][1]["agents"].pop(), r"frames\[1\] has 1 agents"),
        (lambda r: r["frames"][0].update(t=0.5), "must be integers"),
    ],
)
def test_malformed_run_is_a_shape_violation(change, match):
    run = copy.deepcopy(run_dict())
    change(run)
    out = validate_run(run)
    assert kinds(out) == ["malformed"]
    assert re.search(match, out[0].message), out[0].message


def test_run_must_be_a_dict():
    assert kinds(validate_run([1, 2])) == ["malformed"]  # type: ignore[arg-type]


# -------------------------------------------------------------- dataclass details


def test_violation_is_frozen_and_prints_on_one_line():
    v = Violation("jump", 1, (0,), ((0, 0), (1, 1)), "step 1: agent 0 jumps")
    with pytest.raises(AttributeError):
        v.kind = "x"  # type: ignore[misc]
    assert str(v) == "jump: step 1: agent 0 jumps"


def test_validator_imports_no_planner_code():
    import ast

    src = Path(__file__).parents[1] / "src" / "gridform" / "validator.py"
    tree = ast.parse(src.read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            imported.add(("." * node.level) + (node.module or ""))
        elif isinstance(node, ast.Import):
            imported.update(a.name for a in node.names)
    # .formats: the format strings only, a module that imports nothing (checked here)
    allowed = {"__future__", "collections.abc", "dataclasses", "typing", "numpy", ".formats"}
    assert imported <= allowed, imported - allowed
    formats = ast.parse((src.parent / "formats.py").read_text())
    assert [n.module for n in ast.walk(formats) if isinstance(n, (ast.Import, ast.ImportFrom))] == [
        "__future__"
    ]


# ------------------------------------------------------------------ integration


@pytest.mark.parametrize("following", [False, True])
@pytest.mark.parametrize(("a", "b"), [("v", "line"), ("line", "column"), ("box", "circle")])
def test_planned_transitions_validate_and_survive_a_file_round_trip(tmp_path, a, b, following):
    import gridform
    from gridform.io import load_plan, save_plan

    plan = gridform.plan_transition(
        gridform.named_formation(a, 7), gridform.named_formation(b, 7), following=following
    )
    assert validate(plan) == []
    save_plan(plan, tmp_path / "plan.json")
    assert validate(load_plan(tmp_path / "plan.json")) == []


def random_plans(balance: bool = True) -> list[Any]:
    import gridform

    rng = np.random.default_rng(7)
    plans = []
    for _ in range(20):
        cells = rng.permutation([(r, c) for r in range(9) for c in range(9)])
        start, target, obstacles = cells[:6], cells[6:12], cells[12:22]
        try:
            plans.append(
                gridform.plan_transition(start, target, obstacles, shape=(9, 9), balance=balance)
            )
        except gridform.InfeasibleError:
            continue
    assert len(plans) >= 10
    return plans


def test_planned_transitions_with_random_obstacles_are_kinematically_valid():
    for plan in random_plans():
        out = validate_trajectory(
            plan.trajectory,
            shape=plan.shape,
            obstacles=plan.obstacles,
            start=plan.start,
            target=plan.target if plan.status == "done" else None,
            following=plan.following,
        )
        assert out == [], out


def test_planned_transitions_keep_targets_paths_and_trajectory_consistent():
    bad = [validate(plan) for plan in random_plans()]
    assert not any(bad), [v for out in bad for v in out][:4]


def test_tampered_plan_is_caught():
    import gridform

    plan = gridform.plan_transition(
        gridform.named_formation("line", 5), gridform.named_formation("column", 5)
    )
    traj = np.delete(plan.trajectory, 1, axis=0)  # drop a step: somebody jumps
    assert "jump" in kinds(
        validate_trajectory(traj, shape=plan.shape, start=plan.start, target=plan.target)
    )


@pytest.mark.parametrize("name", ["corridor", "pillars"])
def test_simulated_runs_validate(name):
    from gridform.world import builtin_scenario, run_scenario

    run = json.loads(json.dumps(run_scenario(builtin_scenario(name)).to_dict()))
    assert validate_run(run) == []
    # and the oracle notices a teleport in the middle of the run
    k = len(run["frames"]) // 2
    r, c = run["frames"][k]["agents"][0]
    run["frames"][k]["agents"][0] = [r + 3, c]
    assert {"jump", "shift"} & set(kinds(validate_run(run)))


def test_plan_dict_obstacles_are_cells_even_on_a_two_column_grid():
    # grid 3x2, obstacle *cells* (0,1), (1,0), (1,1): not to be read as a 0/1 matrix
    plan = {
        "grid": {"rows": 3, "cols": 2},
        "start": [[0, 0]],
        "target": [[2, 1]],
        "obstacles": [[0, 1], [1, 0], [1, 1]],
        "trajectory": [[[0, 0]], [[1, 0]], [[2, 0]], [[2, 1]]],
    }
    out = validate(plan)
    assert [(v.kind, v.step) for v in out] == [("obstacle", 1)]
    traj = plan["trajectory"]
    assert validate_trajectory(traj, shape=(3, 2), obstacles=np.array([[1, 0], [0, 0], [1, 0]]))
    assert kinds(validate_trajectory(traj, shape=(3, 2), obstacles=[[2, 0]])) == ["obstacle"]


# ------------------------------------------------------------ issue 12: holes


def test_run_following_must_be_a_bool_not_a_string():
    run = run_dict()
    frames = run["frames"][:2]
    frames.append({**frames[1], "t": 2, "agents": [[1, 3], [1, 4]]})  # 0 follows 1
    run["frames"], run["status"] = frames, "max_steps"
    run["following"] = "false"  # bool("false") is True: it switched the check off
    assert [
        (v.kind, "following must be true or false" in v.message) for v in validate_run(run)
    ] == [("malformed", True)]
    run["following"] = False
    assert kinds(validate_run(run)) == ["following"]


def test_run_that_claims_goal_is_checked_against_its_goal():
    run = run_dict()
    assert validate_run(run) == []
    run["goal"] = [0, 0]
    v = only(validate_run(run), "status")
    assert "status is 'goal' but the center ends on (1, 3), not (0, 0)" in v.message
    run["status"] = "stuck"
    assert validate_run(run) == []


@pytest.mark.parametrize("status", ["done", "arrived", None, 1])
def test_run_status_must_be_known(status):
    run = {**run_dict(), "status": status}
    assert kinds(validate_run(run)) == ["malformed"]


def test_plan_paths_are_compared_with_the_trajectory():
    d = plan_dict()
    # a path that starts and ends right and is 4-connected, but is not what agent 0 walked
    d["paths"][0] = [[0, 0], [0, 0], [1, 0], [1, 1]]
    assert validate(d) == []  # waits in a path are no detour
    d["paths"][0] = [[0, 0], [1, 0], [1, 1], [1, 0], [1, 1]]
    v = only(validate(d), "path")
    assert v.agents == (0,) and "the trajectory without waits must be the path" in v.message


def test_plan_metrics_are_recomputed():
    d = plan_dict()
    d["metrics"] = {"makespan": 3, "sum_of_costs": 5, "moves": 4, "waiting_steps": 1}
    assert validate(d) == []
    d["metrics"] = {"makespan": 2, "sum_of_costs": 4, "moves": 4, "waiting_steps": 1}
    out = only_kinds(validate(d), "metrics")
    assert [v.message for v in out] == [
        "makespan is 2, the trajectory gives 3",
        "sum_of_costs is 4, the trajectory gives 5",
    ]
    d["metrics"] = {"makespan": 3, "lb_makespan": 4, "optimal": True}
    assert "lb_makespan 4 exceeds the makespan 3" in only(validate(d), "metrics").message
    d["metrics"] = {"makespan": 3, "lb_makespan": 2, "optimal": True}
    assert "optimal is true but the makespan 3" in only(validate(d), "metrics").message
    d["metrics"] = {"makespan": "3"}
    assert kinds(validate(d)) == ["metrics"]


def test_grid_size_must_be_an_integer():
    d = plan_dict()
    d["grid"]["rows"] = 2.0
    assert kinds(validate(d)) == ["malformed"]
    run = run_dict()
    run["world"]["rows"] = 1e18
    assert "shape must be a pair of integers" in only(validate_run(run), "malformed").message


def only_kinds(out, kind):
    assert {v.kind for v in out} == {kind}, out
    return out


def test_the_validator_reads_the_package_format_names():
    """The validator takes its format strings from the constants-only module."""
    from gridform import formats, validator

    assert validator.RUN_V1 is formats.RUN_V1
    assert validator.PLAN_V2 is formats.PLAN_V2
    assert validator.EXECUTION_V1 is formats.EXECUTION_V1
