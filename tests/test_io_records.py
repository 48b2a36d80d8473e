"""The typed readers of plan and run files (gridform.io.records)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from gridform import plan_transition
from gridform.exceptions import FileFormatError
from gridform.execution import plan_precedence
from gridform.io import (
    PlanRecord,
    RunFile,
    TransitionMetrics,
    load_plan,
    load_run,
    plan_to_dict,
    save_plan,
)
from gridform.io.records import cell_rows
from gridform.validator import validate, validate_run
from gridform.world import load_scenario, run_scenario

DATA = Path(__file__).parent / "data"


def test_a_plan_file_reads_as_the_plan_it_was(tmp_path):
    plan = plan_transition([[0, 0], [1, 0]], [[0, 3], [1, 3]], [[0, 1]], shape=(2, 4))
    path = tmp_path / "p.json"
    save_plan(plan, path)
    got = load_plan(path)
    assert isinstance(got, PlanRecord) and got.model is None  # the planners' record
    for name in ("start", "target", "assigned", "trajectory", "obstacles"):
        assert np.array_equal(getattr(got, name), getattr(plan, name)), name
    assert got.shape == plan.shape and got.status == plan.status and got.done
    assert got.makespan == plan.metrics.makespan and got.n_agents == 2
    assert all(np.array_equal(a, b) for a, b in zip(got.paths, plan.paths))
    assert isinstance(got.metrics, TransitionMetrics) and got.metrics == plan.metrics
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
        cell_rows(bad, "run route")
    assert cell_rows([[1.0, 2.0]], "x").tolist() == [[1, 2]]
    assert cell_rows(None, "x").shape == (0, 2)


# ------------------------------------- every consumer takes every form, refuses the rest


def _plan_forms(tmp_path):
    """A deadlock-free plan with obstacles in each form the package produces."""
    from gridform.io import plan_to_compact

    plan = plan_transition(
        [[0, 0], [1, 0], [2, 0]], [[0, 4], [1, 4], [2, 4]], [[1, 2]], shape=(3, 5)
    )
    v2 = tmp_path / "plan2.json"
    save_plan(plan, v2)
    v1 = tmp_path / "plan1.json"
    v1.write_text(json.dumps(plan_to_dict(plan)))
    return plan, {
        "record": plan,
        "plan@2 file": v2,
        "plan@2 file as str": str(v2),
        "plan@1 file": v1,
        "plan@2 dict": json.loads(v2.read_text()),
        "plan@1 dict": plan_to_dict(plan),
        "plan_to_compact": plan_to_compact(plan),
        "loaded record": load_plan(v2),
    }


def _pixels(ax):
    ax.figure.canvas.draw()
    out = np.asarray(ax.figure.canvas.buffer_rgba()).copy()
    import matplotlib.pyplot as plt

    plt.close(ax.figure)
    return out


def test_every_plan_consumer_takes_every_form_with_the_same_result(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from gridform.execution import execute
    from gridform.io import as_plan
    from gridform.viz import plot_transition
    from gridform.viz.viewer import scene

    plan, forms = _plan_forms(tmp_path)
    ref_prec = plan_precedence(plan)
    ref_ex = execute(plan, rng=0)
    ref_scene = scene(plan)
    ref_px = _pixels(plot_transition(plan))
    for what, form in forms.items():
        rec = as_plan(form)
        assert isinstance(rec, PlanRecord), what
        assert np.array_equal(rec.trajectory, plan.trajectory), what
        assert rec.metrics == plan.metrics, what  # a TransitionMetrics again, all fields
        prec = plan_precedence(form)
        for name in ("agent", "step", "src", "dst", "after"):
            assert np.array_equal(getattr(prec, name), getattr(ref_prec, name)), (what, name)
        assert prec.shape == ref_prec.shape, what
        assert np.array_equal(prec.obstacles, ref_prec.obstacles), what
        ex = execute(form, rng=0)
        assert [ex.samples(i).tolist() for i in range(3)] == [
            ref_ex.samples(i).tolist() for i in range(3)
        ], what
        assert scene(form) == ref_scene, what
        assert np.array_equal(_pixels(plot_transition(form)), ref_px), what
        if not isinstance(form, (str, Path)):
            assert validate(form) == [], what  # the validator takes records and dicts


def _broken_plans(tmp_path):
    """Plans that claim a format and break it, each with the field the error names."""
    plan = plan_transition([[0, 0], [1, 0]], [[0, 3], [1, 3]], shape=(2, 4))
    from gridform.io import plan_to_compact

    out = []
    d = plan_to_compact(plan)
    d["trajectory"]["agents"] = 3
    out.append((d, "trajectory"))
    d = plan_to_compact(plan)
    d["paths"]["lengths"] = [0, 4]
    out.append((d, "paths.lengths"))
    d = plan_to_compact(plan)
    d["map"] = ["....", "..x."]
    out.append((d, "map"))
    d = plan_to_dict(plan)
    d["trajectory"][1] = d["trajectory"][1][:1]
    out.append((d, r"trajectory\[1\]"))
    d = plan_to_dict(plan)
    del d["targets"]
    out.append((d, "targets"))
    d = plan_to_dict(plan)
    d["following"] = "no"
    out.append((d, "following"))
    return out


def test_every_plan_consumer_refuses_a_broken_plan(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from gridform.execution import execute
    from gridform.viz import plot_transition
    from gridform.viz.viewer import scene

    for k, (d, field) in enumerate(_broken_plans(tmp_path)):
        path = tmp_path / f"bad{k}.json"
        path.write_text(json.dumps(d))
        for form in (d, path):
            for consumer in (plan_precedence, execute, plot_transition, scene, load_plan):
                if consumer is load_plan and isinstance(form, dict):
                    continue
                with pytest.raises(FileFormatError, match=f"field '{field}"):
                    consumer(form)


def test_the_run_consumers_take_every_form(tmp_path):
    from gridform.io import as_run
    from gridform.viz.viewer import scene

    run = run_scenario(load_scenario(DATA / "tiny-scenario.toml"))
    path = tmp_path / "run.json"
    path.write_text(json.dumps(run.to_dict()))
    forms = [run, run.to_dict(), path, str(path), load_run(path), as_run(run)]
    ref = plan_precedence(RunFile.from_dict(run.to_dict()))
    ref_scene = scene(run)
    for form in forms:
        p = plan_precedence(form)
        assert p.after.tolist() == ref.after.tolist() and p.dst.tolist() == ref.dst.tolist()
        assert scene(form) == ref_scene
    with pytest.raises(FileFormatError, match="field 'format'"):
        as_run({**run.to_dict(), "format": "gridform/run@2"})


def _execution_forms(tmp_path):
    from gridform.execution import execute, save_execution

    plan = plan_transition([[0, 0], [1, 0]], [[0, 3], [1, 3]], shape=(2, 4))
    ex = execute(plan, rng=0)
    path = tmp_path / "exec.json"
    save_execution(ex.to_dict(), path)
    return ex, path


@pytest.mark.parametrize(
    ("breaks", "match"),
    [
        (lambda s: s[1].__setitem__(0, float("nan")), r"malformed: .*finite times"),
        (lambda s: s[2].__setitem__(0, 0.5), r"time: robot 0: t goes from"),
        (lambda s: s[1].__setitem__(2, 3), r"jump: "),
    ],
)
def test_the_execution_consumers_refuse_what_validate_calls_broken(tmp_path, breaks, match):
    from gridform.execution import load_execution
    from gridform.io import as_execution
    from gridform.viz.viewer import scene

    ex, path = _execution_forms(tmp_path)
    ref = scene(ex)
    for form in (ex, ex.to_dict(), path, str(path), load_execution(path)):
        assert scene(form) == ref
        assert as_execution(form)["robots"] == ex.to_dict()["robots"]
    d = json.loads(path.read_text())
    breaks(d["robots"][0]["samples"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    for form in (d, bad):
        for consumer in (as_execution, scene):
            with pytest.raises(FileFormatError, match=match):
                consumer(form)
    with pytest.raises(FileFormatError, match=match):
        load_execution(bad)


# ------------------------------------------------ the commands: every file form, refuse the rest


def _cli(argv, capsys):
    from gridform.cli import main

    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def _no_times(text):
    return re.sub(r"time [0-9.]+ s", "time _ s", text)


def test_the_commands_take_plan_v1_and_v2_files_alike(tmp_path, capsys):
    from gridform.cli import EXIT_OK

    _, forms = _plan_forms(tmp_path)
    v1, v2 = forms["plan@1 file"], forms["plan@2 file"]
    outs = {}
    for tag, path in (("v1", v1), ("v2", v2)):
        code, out, _ = _cli(["execute", path, "--out", tmp_path / f"ex{tag}.json"], capsys)
        assert code == EXIT_OK
        outs[tag] = _no_times(out)
        code, _, _ = _cli(["export", path, "--csv", tmp_path / f"t{tag}.csv"], capsys)
        assert code == EXIT_OK
        code, _, _ = _cli(["view", path, "--out", tmp_path / f"p{tag}.html"], capsys)
        assert code == EXIT_OK
        code, out, _ = _cli(["validate", path], capsys)
        assert code == EXIT_OK and out.startswith(f"{path}: valid gridform/plan@")
    assert outs["v1"] == outs["v2"]
    assert (tmp_path / "tv1.csv").read_bytes() == (tmp_path / "tv2.csv").read_bytes()
    assert (tmp_path / "pv1.html").read_bytes() == (tmp_path / "pv2.html").read_bytes()
    a, b = (json.loads((tmp_path / f"ex{t}.json").read_text()) for t in ("v1", "v2"))
    for d in (a, b):
        d.pop("source"), d["metrics"].pop("t_execute"), d["metrics"].pop("t_separation")
    assert a == b


@pytest.mark.parametrize(
    ("breaks", "validate_code"),
    [
        (lambda s: s[1].__setitem__(0, float("nan")), 2),  # malformed
        (lambda s: s[2].__setitem__(0, 0.5), 1),  # times go backwards: invalid
    ],
)
def test_export_and_view_refuse_an_execution_validate_refuses(
    tmp_path, capsys, breaks, validate_code
):
    from gridform.cli import EXIT_BAD_INPUT, EXIT_OK

    _, path = _execution_forms(tmp_path)
    assert _cli(["export", path, "--csv", tmp_path / "ok.csv"], capsys)[0] == EXIT_OK
    d = json.loads(path.read_text())
    breaks(d["robots"][0]["samples"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    assert _cli(["validate", bad], capsys)[0] == validate_code
    csv, page = tmp_path / "t.csv", tmp_path / "bad.html"
    code, _, err = _cli(["export", bad, "--csv", csv, "--json", tmp_path / "t.json"], capsys)
    assert code == EXIT_BAD_INPUT and len(err.strip().splitlines()) == 1 and "bad.json" in err
    assert not csv.exists() and not (tmp_path / "t.json").exists()
    code, _, err = _cli(["view", bad], capsys)
    assert code == EXIT_BAD_INPUT and not page.exists()


def test_the_commands_refuse_a_broken_plan_file(tmp_path, capsys):
    from gridform.cli import EXIT_BAD_INPUT

    for k, (d, field) in enumerate(_broken_plans(tmp_path)):
        path = tmp_path / f"bad{k}.json"
        path.write_text(json.dumps(d))
        for argv in (
            ["execute", path, "--out", tmp_path / "ex.json"],
            ["export", path, "--csv", tmp_path / "t.csv"],
            ["view", path],
            ["validate", path],
        ):
            code, _, err = _cli(argv, capsys)
            assert code == EXIT_BAD_INPUT, argv
            assert re.search(f"field '{field}", err), (argv, err)
        assert not any((tmp_path / n).exists() for n in ("ex.json", "t.csv", f"bad{k}.html"))


def test_a_plan_file_round_trips_byte_for_byte_through_the_record(tmp_path):
    """A deadlocked plan: typed metrics and deadlock, and the same file written again."""
    from gridform.io import load_instance
    from gridform.transition import Deadlock

    inst = load_instance(Path(__file__).parents[1] / "examples" / "counterexample.json")
    plan = plan_transition(inst.start, inst.target, inst.obstacles, policy="paper")
    assert plan.status == "deadlock"
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    save_plan(plan, a)
    got = load_plan(a)
    assert isinstance(got.deadlock, Deadlock) and got.deadlock == plan.deadlock
    assert got.metrics == plan.metrics
    save_plan(got, b)
    assert a.read_bytes() == b.read_bytes()


def test_metrics_that_are_not_transition_metrics_are_kept_as_written(tmp_path):
    plan = plan_transition([[0, 0]], [[0, 2]], shape=(1, 3))
    d = plan_to_dict(plan)
    for metrics in ({"makespan": 2}, {**d["metrics"], "future": 1}, {**d["metrics"], "moves": 2.0}):
        got = load_plan_dict({**d, "metrics": metrics})
        assert not isinstance(got.metrics, TransitionMetrics)
        assert dict(got.metrics) == metrics
        with pytest.raises(TypeError):
            got.metrics["makespan"] = 3  # type: ignore[index]  # read-only
        assert plan_to_dict(got)["metrics"] == metrics
    assert load_plan_dict(d).metrics == plan.metrics


def load_plan_dict(d):
    from gridform.io import plan_from_dict

    return plan_from_dict(d)
