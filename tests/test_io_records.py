"""The typed readers of plan and run files (gridform.io.records)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gridform import plan_transition
from gridform.exceptions import FileFormatError
from gridform.execution import plan_precedence
from gridform.io import PlanFile, RunFile, load_plan, load_run, plan_to_dict, save_plan
from gridform.io.records import _cell_rows
from gridform.validator import validate, validate_run
from gridform.world import load_scenario, run_scenario

DATA = Path(__file__).parent / "data"


def test_a_plan_file_reads_as_the_plan_it_was(tmp_path):
    plan = plan_transition([[0, 0], [1, 0]], [[0, 3], [1, 3]], [[0, 1]], shape=(2, 4))
    path = tmp_path / "p.json"
    save_plan(plan, path)
    got = load_plan(path)
    assert isinstance(got, PlanFile)
    for name in ("start", "target", "assigned", "trajectory", "obstacles"):
        assert np.array_equal(getattr(got, name), getattr(plan, name)), name
    assert got.shape == plan.shape and got.status == plan.status and got.done
    assert got.makespan == plan.metrics.makespan and got.n_agents == 2
    assert all(np.array_equal(a, b) for a, b in zip(got.paths, plan.paths))
    assert got.metrics["makespan"] == plan.metrics.makespan
    assert got.to_dict() == plan_to_dict(plan)
    assert validate(got) == []
    assert plan_precedence(got).n_moves == plan_precedence(plan).n_moves


def test_a_run_file_reads_as_its_frames():
    run = load_run(DATA / "run-ok.json")
    raw = json.loads((DATA / "run-ok.json").read_text())
    assert isinstance(run, RunFile)
    assert run.agents.shape == (len(raw["frames"]), len(raw["frames"][0]["agents"]), 2)
    assert run.center.tolist() == [f["center"] for f in raw["frames"]]
    assert run.t.tolist() == [f["t"] for f in raw["frames"]]
    assert run.to_dict()["frames"] == raw["frames"]
    assert validate_run(run) == validate_run(raw) == []
    a, b = plan_precedence(run), plan_precedence(raw)  # the executor reads either
    assert a.n_moves == b.n_moves and a.after.tolist() == b.after.tolist()


def test_a_simulated_run_round_trips():
    run = run_scenario(load_scenario(DATA / "tiny-scenario.toml"))
    rf = RunFile.from_dict(run.to_dict())
    assert np.array_equal(rf.agents, run.trajectory)
    assert rf.to_dict()["frames"] == run.to_dict()["frames"]
    assert validate_run(rf) == validate_run(run.to_dict())


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d["frames"][1].update(t=None), r"run frame 1 t must be an integer, got None"),
        (lambda d: d["frames"][0].update(step="0"), r"run frame 0 step must be an integer"),
        (lambda d: d["world"].update(rows=0), r"rows and cols must be positive"),
        (lambda d: d["world"].update(rows=True), r"run world rows must be an integer"),
        (lambda d: d.update(following="false"), r"following must be true or false"),
        (lambda d: d.update(metrics=[1]), r"metrics must be an object"),
        (lambda d: d.update(frames=[]), r"run has no frames"),
        (lambda d: d["frames"][1]["agents"].pop(), r"run frame 1 has 1 agents, frame 0 has 2"),
        (lambda d: d.update(goal=[1]), r"run goal must be a list of \[row, col\] cells"),
        (lambda d: d.update(name=3), r"run name must be a string"),
    ],
)
def test_malformed_runs_are_refused_with_the_field(change, match):
    d = json.loads((DATA / "run-ok.json").read_text())
    change(d)
    with pytest.raises(FileFormatError, match=match):
        RunFile.from_dict(d)


def test_a_huge_world_is_refused_before_it_is_allocated():
    from gridform.exceptions import ResourceLimitError

    d = json.loads((DATA / "run-ok.json").read_text())
    d["world"].update(rows=10**9, cols=10**9)
    with pytest.raises(ResourceLimitError, match="run world of 1000000000x1000000000"):
        RunFile.from_dict(d)


@pytest.mark.parametrize(
    "bad", [[[0, 1.5]], [[0, float("nan")]], [[1, 2, 3]], "ab", [[2.0**63, 0]]]
)
def test_cell_rows_refuse_what_is_not_integer_cells(bad):
    with pytest.raises(FileFormatError, match=r"run route must be a list of \[row, col\] cells"):
        _cell_rows(bad, "run route")
    assert _cell_rows([[1.0, 2.0]], "x").tolist() == [[1, 2]]
    assert _cell_rows(None, "x").shape == (0, 2)
