"""Tests of gridform.execution: precedence, delays, the executor, execution files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gridform import plan_transition
from gridform.cli import main
from gridform.exceptions import FileFormatError, InvalidInputError, ResourceLimitError
from gridform.execution import (
    DelayModel,
    Delays,
    cell_orders,
    clock_samples,
    delay_model,
    execute,
    execute_precedence,
    load_execution,
    min_separation,
    plan_precedence,
    precedence_from_trajectory,
    save_execution,
)
from gridform.grid import FORMATION_NAMES, named_formation
from gridform.io import plan_to_dict
from gridform.validator import validate_execution

# ------------------------------------------------------------------- precedence


def test_precedence_hand_computed():
    # agent 0: (1,1) -> (1,2) at step 1; agent 1: (1,0) -> (1,1) at step 2,
    # then (1,1) -> (0,1) at step 3; agent 2: (0,1) stays, then -> (0,2) at step 2
    traj = [
        [[1, 1], [1, 0], [0, 1]],
        [[1, 2], [1, 0], [0, 1]],
        [[1, 2], [1, 1], [0, 2]],
        [[1, 2], [0, 1], [0, 2]],
    ]
    p = precedence_from_trajectory(traj)
    assert p.agent.tolist() == [0, 1, 1, 2]
    assert p.step.tolist() == [1, 2, 3, 2]
    assert p.dst.tolist() == [[1, 2], [1, 1], [0, 1], [0, 2]]
    # move 1 enters (1,1): after agent 0's exit (move 0); move 2 enters (0,1): after
    # agent 2's exit (move 3); the others enter cells nobody used before
    assert p.after.tolist() == [-1, 0, 3, -1]
    assert p.move_offset.tolist() == [0, 1, 3, 4]
    assert p.targets.tolist() == [[1, 2], [0, 1], [0, 2]]
    assert cell_orders(p)[(1, 1)] == [0, 1]
    assert cell_orders(p)[(0, 1)] == [2, 1]


@pytest.mark.parametrize(
    ("traj", "match"),
    [
        ([[[0, 0]], [[0, 2]]], r"agent 0 jumps from \[0, 0\] to \[0, 2\] at step 1"),
        ([[[0, 0], [0, 2]], [[0, 1], [0, 1]]], r"agents \d and \d both on \[0, 1\] at step 1"),
        ([[[0, 0], [0, 1]], [[0, 1], [0, 0]]], r"agents \[0, 1\] swap or rotate cells at step 1"),
        (
            [[[0, 0], [0, 1], [1, 1], [1, 0]], [[0, 1], [1, 1], [1, 0], [0, 0]]],
            r"agents \[0, 1, 2, 3\] swap or rotate",
        ),
        ([[0, 0]], r"shape \(T\+1, N, 2\), got an array of shape \(1, 2\)"),
        ([[[0.5, 0]]], "integer cells"),
        (np.zeros((2, 0, 2), dtype=int), "trajectory has no agents"),
    ],
)
def test_precedence_refuses(traj, match):
    with pytest.raises(InvalidInputError, match=match):
        precedence_from_trajectory(traj, following=True)


def _model_orders(model):
    """Per shared cell, the agents in the order of the cell's dispatching token."""
    out: dict[tuple[int, int], list[int]] = {}
    for res, rule in zip(model.dispatch_resource.tolist(), model.dispatch_rule.tolist()):
        cell = tuple(int(x) for x in model.resource_cells[res])
        out.setdefault(cell, []).append(int(model.rule_agent[rule]))
    return out


@pytest.mark.parametrize("following", [False, True])
@pytest.mark.parametrize("n", [6, 15])
def test_cell_order_is_the_des_token_order(following, n):
    """The order read off the trajectory is the order of Algorithm 1's tokens."""
    checked = 0
    grid = (2 * n + 1, 2 * n + 1)
    for a in FORMATION_NAMES:
        for b in FORMATION_NAMES:
            if a == b:
                continue
            plan = plan_transition(
                named_formation(a, n, grid), named_formation(b, n, grid), following=following
            )
            if plan.metrics.repairs or plan.metrics.replans or plan.model is None:
                continue  # the model is that of the first schedule only
            orders = cell_orders(plan_precedence(plan))
            starts = {tuple(c) for c in plan.start.tolist()}
            for cell, token_order in _model_orders(plan.model).items():
                used = orders[cell][1:] if cell in starts else orders[cell]
                assert used == token_order, (a, b, cell)
                checked += 1
    assert checked >= 5  # cells shared by two or more agents (optimal plans share few)


# ---------------------------------------------------------------------- delays


def test_delay_model_checks():
    with pytest.raises(InvalidInputError, match="p_stall must be in"):
        DelayModel(p_stall=-0.1)
    with pytest.raises(InvalidInputError, match="stall_mean must be a positive number, got 0"):
        DelayModel(stall_mean=0)
    with pytest.raises(InvalidInputError, match="speed_min <= speed_max"):
        DelayModel(speed_min=2, speed_max=1)
    with pytest.raises(InvalidInputError, match="jitter must be >= 0"):
        DelayModel(jitter=-1)
    with pytest.raises(InvalidInputError, match="p_stall must be a finite number"):
        DelayModel(p_stall=float("nan"))
    with pytest.raises(InvalidInputError, match="stall_distribution must be"):
        DelayModel(stall_distribution="normal")  # type: ignore[arg-type]


def trajectory_plan(traj, shape, following=False):
    """The whole ``gridform/plan@1`` dict of a trajectory (each agent's path: its cells
    without waits; its last cell its target)."""
    t = np.asarray(traj, dtype=np.int64)
    paths = [
        t[np.r_[True, (np.diff(t[:, i], axis=0) != 0).any(axis=1)], i] for i in range(t.shape[1])
    ]
    return {
        "format": "gridform/plan@1",
        "grid": {"rows": shape[0], "cols": shape[1]},
        "start": t[0].tolist(),
        "target": t[-1].tolist(),
        "targets": t[-1].tolist(),
        "paths": [p.tolist() for p in paths],
        "trajectory": t.tolist(),
        "status": "done",
        "following": following,
        "metrics": {},
    }


def _plan(n=8, following=False, a="line", b="circle"):
    grid = (2 * n + 1, 2 * n + 1)
    return plan_transition(
        named_formation(a, n, grid), named_formation(b, n, grid), following=following
    )


def test_same_seed_same_execution():
    plan = _plan(10)
    m = DelayModel(p_stall=0.4, jitter=0.5, speed_min=0.5, speed_max=1.5, late_start=2)
    a, b = execute(plan, m, rng=11), execute(plan, m, rng=11)
    c = execute(plan, m, rng=12)
    assert np.array_equal(a.arrive, b.arrive) and np.array_equal(a.start, b.start)
    assert not np.array_equal(a.arrive, c.arrive)


# -------------------------------------------------------------------- executor


@pytest.mark.parametrize(("a", "b"), [("line", "circle"), ("v", "box"), ("column", "wedge")])
def test_zero_delay_strict_plan_reproduces_the_plan_timing(a, b):
    plan = _plan(12, following=False, a=a, b=b)
    ex = execute(plan, release="plan")
    p = ex.precedence
    assert np.array_equal(ex.start, p.step - 1.0)
    assert np.array_equal(ex.arrive, p.step.astype(float))
    assert ex.metrics.makespan == plan.metrics.makespan
    # every robot's samples are the plan's trajectory on the clock
    for i in range(plan.n_agents):
        s = ex.samples(i)
        k = s[:, 0].astype(int)
        assert np.array_equal(s[:, 0], k)
        assert np.array_equal(plan.trajectory[np.minimum(k, len(plan.trajectory) - 1), i], s[:, 1:])
    # ASAP never starts a move later than the plan does
    asap = execute(plan)
    assert (asap.start <= p.step - 1.0).all()


def test_following_plan_executes_with_arrival_precedence():
    # agent 1 enters (0, 2) as agent 0 leaves it, at a right angle, in the same step
    traj = [[[0, 2], [0, 1]], [[1, 2], [0, 2]]]
    p = precedence_from_trajectory(traj, following=True, shape=(2, 3))
    assert p.after.tolist() == [-1, 0]
    # executed on the clock (both moves in [0, 1]) they come 0.707 cells close
    clock = [np.array([[0.0, 0, 2], [1.0, 1, 2]]), np.array([[0.0, 0, 1], [1.0, 0, 2]])]
    assert min_separation(clock) == pytest.approx(np.sqrt(0.5))
    ex = execute_precedence(p)
    assert ex.start.tolist() == [0.0, 1.0]
    assert ex.metrics.min_separation == 1.0


def test_clock_execution_collides_and_the_executor_does_not():
    """A strict plan; robot 0 moves at half speed. On the clock, robot 1 drives into it."""
    traj = [[[0, 1], [0, 0]], [[0, 2], [0, 0]], [[0, 3], [0, 1]], [[0, 3], [0, 2]]]
    plan = trajectory_plan(traj, (1, 4))
    prec = plan_precedence(plan)
    d = Delays(
        speed=np.array([0.5, 1.0]),
        late=np.zeros(2),
        stall=np.zeros(prec.n_moves),
        duration=np.where(prec.agent == 0, 2.0, 1.0),
    )
    clock = clock_samples(prec, d)
    clock_doc = {
        "format": "gridform/execution@1",
        "robots": [{"id": i, "samples": s.tolist()} for i, s in enumerate(clock)],
    }
    kinds = [v.kind for v in validate_execution(clock_doc)]
    assert "separation" in kinds
    ex = execute(plan, d)
    assert validate_execution(ex.to_dict()) == []
    assert ex.metrics.min_separation == 1.0
    assert ex.metrics.total_waiting > 0
    assert ex.precedence.targets.tolist() == [[0, 3], [0, 2]]


def test_execute_a_world_run():
    from gridform.world import simulate

    world = np.zeros((9, 14), dtype=bool)
    world[4, 6] = True
    run = simulate(world, named_formation("line", 3, (7, 7)), (2, 3), (6, 10), grid_shape=(7, 7))
    doc = json.loads(json.dumps(run.to_dict()))
    ex = execute(doc, delay_model(0.3, jitter=0.3), rng=5)
    out = ex.to_dict()
    assert validate_execution(out) == []
    assert [s["samples"][-1][1:] for s in out["robots"]] == doc["frames"][-1]["agents"]


def test_execute_refuses_bad_arguments():
    plan = _plan(3)
    with pytest.raises(InvalidInputError, match="release must be 'asap' or 'plan', got 'now'"):
        execute(plan, release="now")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="delay must be a DelayModel or a Delays"):
        execute(plan, 0.3)  # type: ignore[arg-type]
    bad = Delays(np.ones(1), np.zeros(1), np.zeros(1), np.ones(1))
    with pytest.raises(InvalidInputError, match=r"delays.speed must have shape \(3,\), got shape"):
        execute(plan, bad)
    with pytest.raises(InvalidInputError, match="field 'format' must be one of"):
        execute({"format": "gridform/instance@1"})


# ----------------------------------------------------------- files and the CLI


def test_min_separation_agrees_with_the_validator():
    plan = _plan(15, following=True, a="v", b="diamond")
    for seed in range(5):
        ex = execute(plan, DelayModel(p_stall=0.3, speed_min=0.5, speed_max=2.0), rng=seed)
        d = ex.to_dict()
        assert validate_execution(d) == []  # includes metrics.min_separation == recomputed
        d["metrics"]["min_separation"] = 1.25
        assert [v.kind for v in validate_execution(d)] == ["metrics"]


def test_validator_catches_broken_executions():
    ex = execute(_plan(4), delay_model(0.2), rng=1).to_dict()
    broken = json.loads(json.dumps(ex))
    broken["robots"][0]["samples"][1][0] = -1.0
    assert "time" in [v.kind for v in validate_execution(broken)]
    broken = json.loads(json.dumps(ex))
    broken["robots"][0]["samples"].append([1e6, 0, 0])
    assert "jump" in [v.kind for v in validate_execution(broken)]
    broken = json.loads(json.dumps(ex))
    broken["robots"][1]["samples"] = broken["robots"][0]["samples"]
    kinds = {v.kind for v in validate_execution(broken)}
    assert {"separation", "target"} <= kinds
    assert validate_execution({"format": "gridform/execution@1"})[0].kind == "malformed"


def test_save_and_load_execution(tmp_path):
    ex = execute(_plan(4), delay_model(0.5), rng=2)
    path = save_execution(ex.to_dict(source="x.json"), tmp_path / "e.json")
    d = load_execution(path)
    assert d["robots"][2]["samples"] == ex.to_dict()["robots"][2]["samples"]
    with pytest.raises(InvalidInputError, match="already exists"):
        save_execution(d, path)
    assert list(tmp_path.iterdir()) == [path]  # no temp file left behind


def test_cli_execute_and_validate(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    out = tmp_path / "exec.json"
    args = ["transition", "--agents", "10", "--from", "v", "--to", "box", "--following"]
    assert main([*args, "--out", str(plan), "--quiet"]) == 0
    cmd = ["execute", str(plan), "--delay", "0.3", "--seed", "3", "--out", str(out)]
    assert main(cmd) == 0
    assert "min separation 1.000 cells" in capsys.readouterr().out
    d = json.loads(out.read_text())
    assert d["format"] == "gridform/execution@1" and d["seed"] == 3
    assert d["delay"]["p_stall"] == 0.3 and d["following"] is True
    assert main(["validate", str(out)]) == 0
    assert "valid gridform/execution@1" in capsys.readouterr().out
    assert main(cmd) == 2  # exists, no --force
    assert "exists; pass --force" in capsys.readouterr().err
    assert main([*cmd, "--force", "--delay", "2"]) == 2
    assert "p_stall must be in [0, 1], got 2.0" in capsys.readouterr().err
    assert main(["execute", str(tmp_path / "nope.json")]) == 2
    d["robots"][1]["samples"] = d["robots"][0]["samples"]
    out.write_text(json.dumps(d))
    assert main(["validate", str(out)]) == 1
    assert "separation: robots 0 and 1" in capsys.readouterr().out


def test_the_documented_example_is_valid():
    from pathlib import Path

    doc = (Path(__file__).parents[1] / "docs" / "formats.md").read_text()
    section = doc.split("## Execution: `gridform/execution@1`", 1)[1]
    example = json.loads(section.split("```json", 1)[1].split("```", 1)[0])
    assert validate_execution(example) == []
    samples = example["robots"][0]["samples"]
    del samples[1]  # robot 0 now enters (1, 1) at once, as robot 1 leaves it upwards
    samples[1][0] = 1.0
    assert [v.kind for v in validate_execution(example)] == ["separation", "metrics"]


def test_min_separation_above_one_cell():
    """Diagonal neighbours (sqrt 2) and a pair never within 2 cells (None)."""
    ex = execute_precedence(precedence_from_trajectory([[[0, 0], [1, 1]], [[0, 0], [2, 1]]]))
    assert ex.metrics.min_separation == pytest.approx(np.sqrt(2))
    assert validate_execution(ex.to_dict()) == []
    far = execute_precedence(precedence_from_trajectory([[[0, 0], [0, 3]], [[0, 0], [0, 4]]]))
    assert far.metrics.min_separation is None
    d = far.to_dict()
    assert validate_execution(d) == []
    d["metrics"]["min_separation"] = 2.5
    assert [v.kind for v in validate_execution(d)] == ["metrics"]


# ------------------------------------------- the argument checks (gridform._checks)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"p_stall": "0.1"}, "p_stall must be a finite number, got '0.1'"),
        ({"p_stall": 1.5}, r"p_stall must be in \[0, 1\], got 1\.5"),
        ({"stall_mean": -1}, "stall_mean must be a positive number, got -1"),
        ({"late_start": math.inf}, "late_start must be a finite number, got inf"),
        ({"jitter": True}, "jitter must be a finite number, got True"),
        ({"speed_min": 0}, "speed_min must be a positive number, got 0"),
        ({"speed_max": None}, "speed_max must be a finite number, got None"),
        ({"stall_distribution": 3}, "stall_distribution must be 'exponential', 'uniform'"),
    ],
)
def test_delay_model_names_the_bad_parameter(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        DelayModel(**kwargs)


def test_delay_model_keeps_plain_floats():
    model = DelayModel(p_stall=np.float32(0.25), stall_mean=2)
    assert type(model.p_stall) is float and type(model.stall_mean) is float
    assert json.dumps(model.to_dict())  # numpy scalars would not serialise


def test_execute_refuses_bad_delays_and_flags():
    plan = _plan(3)
    prec = plan_precedence(plan)
    n, m = prec.n_agents, prec.n_moves
    durations = np.ones(m)
    durations[1] = 0.0
    bad = Delays(np.ones(n), np.zeros(n), np.zeros(m), durations)
    with pytest.raises(InvalidInputError, match=r"delays\.duration must be a positive number"):
        execute(plan, bad)
    stall = np.zeros(m)
    stall[0] = np.nan
    msg = r"delays\.stall must be finite, got nan at index 0$"
    with pytest.raises(InvalidInputError, match=msg):
        execute(plan, Delays(np.ones(n), np.zeros(n), stall, np.ones(m)))
    with pytest.raises(InvalidInputError, match="separation must be True or False, got 'no'"):
        execute(plan, separation="no")  # type: ignore[arg-type]


def test_plan_precedence_checks_the_dict_fields():
    d = plan_to_dict(_plan(3))
    with pytest.raises(FileFormatError, match="plan: field 'following': expected true or false"):
        plan_precedence({**d, "following": "false"})
    with pytest.raises(
        FileFormatError, match=r"plan: field 'grid': rows and cols must be positive"
    ):
        plan_precedence({**d, "grid": {"rows": 1.5, "cols": 3}})
    huge = {**d, "grid": {"rows": 10**9, "cols": 10**9}}
    with pytest.raises(ResourceLimitError, match="plan: a 1000000000x1000000000 grid needs about"):
        plan_precedence(huge)
    run = {"format": "gridform/run@1", "world": {"rows": 10**18, "cols": 4}, "frames": [{}]}
    with pytest.raises(ResourceLimitError, match=r"a run world of 10{18}x4 cells needs about"):
        plan_precedence(run)
    run["world"] = {"rows": 0, "cols": 4}
    with pytest.raises(FileFormatError, match=r"run world rows and cols must be positive"):
        plan_precedence(run)
    run["world"] = {"rows": 2, "cols": 2}
    run["frames"] = [{"agents": [[0, 10**30]]}]
    with pytest.raises(FileFormatError, match="run frame 0 agents must be a list of"):
        plan_precedence(run)
    run["frames"] = [{"agents": [[0, 0]]}]
    with pytest.raises(FileFormatError, match="run following must be true or false, got 1"):
        plan_precedence({**run, "following": 1})


def test_precedence_from_trajectory_checks_its_flags():
    traj = [[[0, 0]], [[0, 1]]]
    with pytest.raises(InvalidInputError, match="following must be True or False, got 0"):
        precedence_from_trajectory(traj, following=0)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match=r"shape must be positive, got \(0, 2\)"):
        precedence_from_trajectory(traj, shape=(0, 2))
