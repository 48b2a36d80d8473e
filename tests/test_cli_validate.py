"""``gridform validate FILE``: exit codes and output."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from gridform.cli import main

DATA = Path(__file__).parent / "data"


def write(tmp_path: Path, name: str, doc: Any) -> str:
    p = tmp_path / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return str(p)


def test_valid_plan(capsys):
    assert main(["validate", str(DATA / "plan-ok.json")]) == 0
    out = capsys.readouterr().out
    assert "valid gridform/plan@1 (3 steps, 2 agents)" in out


def test_plan_with_violations(tmp_path, capsys):
    d = json.loads((DATA / "plan-ok.json").read_text())
    d["trajectory"][1] = [[1, 1], [1, 1]]
    assert main(["validate", write(tmp_path, "p.json", d)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert "jump: step 1: agent 0 jumps from (0, 0) to (1, 1)" in lines[0]
    assert any(line.startswith("vertex: step 1: agents 0 and 1 both on (1, 1)") for line in lines)
    assert "violation(s) in gridform/plan@1" in lines[-1] and "jump 1" in lines[-1]


def test_quiet_and_max_violations(tmp_path, capsys):
    d = json.loads((DATA / "plan-ok.json").read_text())
    d["trajectory"][1] = [[1, 1], [1, 1]]
    p = write(tmp_path, "p.json", d)
    assert main(["validate", "--quiet", p]) == 1
    assert len(capsys.readouterr().out.splitlines()) == 1
    assert main(["validate", "--max-violations", "1", p]) == 1
    assert len(capsys.readouterr().out.splitlines()) == 2


def test_valid_run(capsys):
    assert main(["validate", str(DATA / "run-ok.json")]) == 0
    assert "valid gridform/run@1 (4 frames)" in capsys.readouterr().out


def test_run_with_a_jump(tmp_path, capsys):
    d = json.loads((DATA / "run-ok.json").read_text())
    d["frames"][2]["agents"][0] = [3, 2]
    assert main(["validate", write(tmp_path, "r.json", d)]) == 1
    assert "jump: step 2: agent 0 jumps" in capsys.readouterr().out


def test_instance(capsys):
    assert main(["validate", str(DATA / "instance-ok.json")]) == 0
    out = capsys.readouterr().out
    assert "well-formed gridform/instance@1 (3 agents, 3x4 grid, 1 obstacle cells)" in out


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (None, "no such file"),
        ("{not json", "not valid JSON"),
        ({"format": "something/else"}, "field 'format' must be one of"),
        ([1, 2], "field 'format' must be one of"),
        ({"format": "gridform/plan@1"}, "missing field 'grid'"),
        ({"format": "gridform/instance@1", "grid": {"rows": 1, "cols": 1}}, "missing field"),
    ],
)
def test_bad_files_exit_2_with_one_line(tmp_path, capsys, content, match):
    path = str(tmp_path / "missing.json") if content is None else write(tmp_path, "f.json", content)
    assert main(["validate", path]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("gridform validate: error: ")
    assert match in captured.err and len(captured.err.splitlines()) == 1


# ------------------------------------------------------------ issue 12


def test_instance_option_checks_the_plan_against_its_instance(tmp_path, capsys):
    # the plan's copy of the problem lost the wall at (1, 0) its trajectory walks through
    plan = json.loads((DATA / "plan-ok.json").read_text())
    inst = {"format": "gridform/instance@1", "grid": {"rows": 2, "cols": 3},
            "start": [[0, 0], [0, 1]], "target": [[1, 1], [1, 2]],
            "obstacles": [[0, 2], [1, 0]]}  # fmt: skip
    p, i = write(tmp_path, "p.json", plan), write(tmp_path, "i.json", inst)
    assert main(["validate", p]) == 0
    capsys.readouterr()
    assert main(["validate", p, "--instance", i]) == 1
    out = capsys.readouterr().out
    assert "obstacle: step 1: agent 0 on an obstacle (1, 0)" in out
    assert "path of agent 0 crosses the obstacle (1, 0)" in out


def test_instance_option_with_another_problem_exits_2(tmp_path, capsys):
    p = write(tmp_path, "p.json", json.loads((DATA / "plan-ok.json").read_text()))
    assert main(["validate", p, "--instance", str(DATA / "instance-ok.json")]) == 2
    err = capsys.readouterr().err
    assert "malformed gridform/plan@1" in err and err.count("\n") == 1


def test_instance_option_is_for_plans_only(capsys):
    argv = ["validate", str(DATA / "run-ok.json"), "--instance", str(DATA / "instance-ok.json")]
    assert main(argv) == 2
    assert "--instance checks plans only" in capsys.readouterr().err


@pytest.mark.parametrize(
    "change",
    [
        {"frames": "x"},
        {"world": None},
        {"world": {"rows": 0, "cols": 0, "blocked": []}},
        {"following": "false"},
        {"status": "arrived"},
    ],
)
def test_broken_run_file_exits_2(tmp_path, capsys, change):
    run = {**json.loads((DATA / "run-ok.json").read_text()), **change}
    assert main(["validate", write(tmp_path, "r.json", run)]) == 2
    err = capsys.readouterr().err
    assert "malformed gridform/run@1" in err and err.count("\n") == 1


def test_max_violations_must_not_be_negative(capsys):
    assert main(["validate", "--max-violations", "-1", str(DATA / "plan-ok.json")]) == 2
    assert "--max-violations must be an integer >= 0, got -1" in capsys.readouterr().err
