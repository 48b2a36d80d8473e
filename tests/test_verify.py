"""Tests of the verification campaign (gridform.verify and ``gridform verify``)."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gridform.cli import main
from gridform.exceptions import InvalidInputError
from gridform.io import Instance, load_instance
from gridform.transition import plan_transition
from gridform.validator import validate
from gridform.verify import (
    CampaignConfig,
    feasible,
    generate_instance,
    parse_range,
    run_campaign,
    run_trial,
)

SMALL = CampaignConfig(trials=50, agents=(5, 10), obstacles=(0.0, 0.3), seed=11, workers=1)


# ------------------------------------------------------------------ generator


@pytest.mark.parametrize("i", range(30))
def test_generated_instance_is_well_formed_and_feasible(i: int) -> None:
    inst = generate_instance(3, i, agents=(2, 12), obstacles=(0.0, 0.5))
    n = len(inst.start)
    assert 2 <= n <= 12
    assert inst.shape == (2 * n + 1, 2 * n + 1)
    assert inst.obstacles.shape == inst.shape
    for cells in (inst.start, inst.target):
        assert len({tuple(c) for c in cells.tolist()}) == n
        assert not inst.obstacles[cells[:, 0], cells[:, 1]].any()
    assert feasible(inst.start, inst.target, inst.obstacles)


def test_generated_instance_depends_only_on_seed_and_index() -> None:
    a = generate_instance(5, 17)
    generate_instance(5, 16)  # drawing other trials in between changes nothing
    b = generate_instance(5, 17)
    c = generate_instance(6, 17)
    assert np.array_equal(a.start, b.start) and np.array_equal(a.target, b.target)
    assert np.array_equal(a.obstacles, b.obstacles)
    assert not (a.shape == c.shape and np.array_equal(a.start, c.start))
    assert a.name == "verify seed=5 trial=17"


def test_generated_density_follows_the_range() -> None:
    empty = generate_instance(1, 0, agents=(6, 6), obstacles=(0.0, 0.0))
    assert not empty.obstacles.any()
    dense = generate_instance(1, 0, agents=(6, 6), obstacles=(0.3, 0.3))
    assert int(dense.obstacles.sum()) == round(0.3 * 13 * 13)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seed": -1, "i": 0}, r"seed must be an integer >= 0, got -1"),
        ({"seed": 0, "i": 1.5}, r"i must be an integer >= 0, got 1.5"),
        ({"seed": 0, "i": 0, "agents": (0, 3)}, r"agents must satisfy 1 <= lo <= hi, got \(0, 3\)"),
        ({"seed": 0, "i": 0, "agents": (4, 3)}, r"agents must satisfy 1 <= lo <= hi"),
        ({"seed": 0, "i": 0, "agents": 5}, r"agents must be a pair \(lo, hi\), got 5"),
        ({"seed": 0, "i": 0, "obstacles": (0.2, 1.0)}, r"obstacles must satisfy 0 <= lo <= hi < 1"),
    ],
)
def test_generate_instance_rejects_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        generate_instance(**kwargs)


def test_feasible_counts_starts_and_targets_per_component() -> None:
    O = np.zeros((3, 3), dtype=bool)
    O[:, 1] = True  # two columns walled apart
    left, right = [[0, 0]], [[0, 2]]
    assert feasible(np.array(left), np.array([[2, 0]]), O)
    assert not feasible(np.array(left), np.array(right), O)
    assert feasible(np.array(left + right), np.array([[2, 2], [1, 0]]), O)
    assert not feasible(np.array([*left, [1, 0]]), np.array([[2, 2], [1, 0]]), O)


# ------------------------------------------------------------------ ranges / config


@pytest.mark.parametrize(
    ("text", "kind", "want"),
    [("5..50", int, (5, 50)), (" 3 .. 4 ", int, (3, 4)), ("8", int, (8, 8)),
     ("0..0.3", float, (0.0, 0.3)), ("0.1", float, (0.1, 0.1))],
)  # fmt: skip
def test_parse_range(text: str, kind: type, want: tuple) -> None:
    assert parse_range(text, name="--x", kind=kind) == want


@pytest.mark.parametrize(
    ("text", "kind", "match"),
    [
        (
            "5..x",
            int,
            r"--agents must be a range LO\.\.HI of integers \(e\.g\. 5\.\.50\), got '5\.\.x'",
        ),
        ("5-50", int, r"--agents must be a range LO\.\.HI of integers"),
        ("1..2..3", int, r"got '1\.\.2\.\.3'"),
        ("50..5", int, r"--agents must have LO <= HI, got '50\.\.5'"),
        ("", int, r"--agents must be a range"),
        ("0..nan", float, r"--agents must be finite, got '0\.\.nan'"),
        ("a..b", float, r"--agents must be a range LO\.\.HI of numbers \(e\.g\. 0\.\.0\.3\)"),
    ],
)
def test_parse_range_rejects(text: str, kind: type, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        parse_range(text, name="--agents", kind=kind)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"trials": -1}, r"trials must be an integer >= 0, got -1"),
        ({"trials": 2.0}, r"trials must be an integer >= 0, got 2\.0"),
        ({"policy": "fast"}, r"policy must be 'paper' or 'safe', got 'fast'"),
        ({"workers": 0}, r"workers must be an integer >= 1, -1 or None, got 0"),
        ({"chunk_size": 0}, r"chunk_size must be an integer >= 1 or None, got 0"),
        ({"seed": -3}, r"seed must be an integer >= 0, got -3"),
        ({"obstacles": (-0.1, 0.2)}, r"obstacles must satisfy 0 <= lo <= hi < 1"),
        ({"dask": 3}, r"dask must be 'local', an address or None, got 3"),
    ],
)
def test_config_rejects_bad_values(kwargs: dict, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        CampaignConfig(**kwargs)


# ------------------------------------------------------------------ trials


def test_run_trial_classifies_outcomes() -> None:
    inst = Instance((1, 3), [[0, 0]], [[0, 2]])
    assert run_trial(inst).outcome == "done"
    walled = Instance((1, 3), [[0, 0]], [[0, 2]], np.array([[False, True, False]]))
    r = run_trial(walled)
    assert r.outcome == "infeasible" and "cannot be reached" in r.message

    def crash(*args: object, **kwargs: object) -> object:
        raise RuntimeError("boom")

    r = run_trial(inst, plan=crash, index=7)
    assert (r.outcome, r.index) == ("error", 7) and "RuntimeError: boom" in r.message

    def teleport(*args: object, **kwargs: object) -> object:
        good = plan_transition([[0, 0]], [[0, 2]], shape=(1, 3))
        return replace(good, trajectory=good.trajectory[[0, -1]])  # jumps two cells

    r = run_trial(inst, plan=teleport)
    assert r.outcome == "invalid" and "jump" in r.message

    def stuck(*args: object, **kwargs: object) -> object:
        good = plan_transition([[0, 0]], [[0, 2]], shape=(1, 3))
        # one step of the plan, with the counts of that step (the validator checks them)
        m = replace(good.metrics, makespan=1, sum_of_costs=1, moves=1, waiting_steps=0)
        return replace(
            good, status="deadlock", deadlock=None, trajectory=good.trajectory[:2], metrics=m
        )

    assert run_trial(inst, plan=stuck).outcome == "deadlock"


# ------------------------------------------------------------------ campaigns


def _comparable(report: object) -> dict:
    return report.to_dict(timings=False)  # type: ignore[attr-defined]


def test_campaign_safe_has_no_failures_and_sane_ratios() -> None:
    r = run_campaign(SMALL)
    assert r.counts == {"done": 50, "deadlock": 0, "invalid": 0, "infeasible": 0, "error": 0}
    assert r.failures == ()
    assert 1.0 <= r.makespan_ratio.median <= r.makespan_ratio.p95 <= r.makespan_ratio.max
    assert 1.0 <= r.soc_ratio.mean <= r.soc_ratio.max
    assert r.timings.plan_max >= r.timings.plan_median > 0
    d = r.to_dict()
    assert d["format"] == "gridform/verify@1" and d["config"]["agents"] == [5, 10]
    json.dumps(d)


def test_campaign_same_report_with_1_and_2_workers() -> None:
    one = run_campaign(SMALL)
    two = run_campaign(replace(SMALL, workers=2, chunk_size=7))
    assert two.backend == "local 2 processes"
    assert _comparable(one) == _comparable(two)


def test_campaign_progress_bar_goes_to_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    r = run_campaign(replace(SMALL, trials=3, progress=True))
    assert sum(r.counts.values()) == 3
    assert "verify safe" in capsys.readouterr().err


@pytest.mark.dask
def test_campaign_same_report_on_dask_local_cluster() -> None:
    # make test installs the dask extra and sets GRIDFORM_REQUIRE_DASK: there the
    # distributed path must run, not skip
    if os.environ.get("GRIDFORM_REQUIRE_DASK"):
        import distributed  # noqa: F401
    pytest.importorskip("distributed", reason="needs the dask extra (make test installs it)")
    small = replace(SMALL, trials=20)
    local = run_campaign(small)
    dask = run_campaign(replace(small, dask="local", workers=2))
    assert dask.backend == "dask local"
    assert _comparable(local) == _comparable(dask)


def test_paper_failures_are_saved_and_replay(tmp_path: Path) -> None:
    cfg = CampaignConfig(trials=12, agents=(5, 8), seed=1, workers=1, policy="paper",
                         failures_dir=str(tmp_path / "fail"))  # fmt: skip
    r = run_campaign(cfg)
    assert r.counts["deadlock"] >= 1 and r.counts["invalid"] == r.counts["error"] == 0
    assert len(r.failures) == r.counts["deadlock"]
    index, outcome, path, message = r.failures[0]
    assert outcome == "deadlock" and message.startswith("deadlock at step")
    assert path == str(tmp_path / "fail" / f"verify-paper-seed1-trial{index}.json")
    inst = load_instance(path)
    assert np.array_equal(inst.start, generate_instance(1, index, agents=(5, 8)).start)
    kw = {"shape": inst.shape, "following": inst.following}
    paper = plan_transition(inst.start, inst.target, inst.obstacles, policy="paper", **kw)
    assert paper.status == "deadlock"
    safe = plan_transition(inst.start, inst.target, inst.obstacles, policy="safe", **kw)
    assert safe.status == "done" and validate(safe, inst) == []


# ------------------------------------------------------------------ command line


def test_cli_writes_report_and_returns_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    out = tmp_path / "report.json"
    argv = ["verify", "--trials", "20", "--agents", "5..10", "--obstacles", "0..0.3",
            "--seed", "4", "--workers", "1", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "done 20, deadlock 0, invalid 0, infeasible 0, error 0" in printed
    d = json.loads(out.read_text())
    assert d["counts"]["done"] == 20 and d["config"]["seed"] == 4
    assert d["config"]["obstacles"] == [0.0, 0.3] and "timings" in d
    assert not (tmp_path / "verify-failures").exists()
    ref = run_campaign(CampaignConfig(trials=20, agents=(5, 10), seed=4, workers=1,
                                      failures_dir=str(tmp_path / "verify-failures")))  # fmt: skip
    assert {k: v for k, v in d.items() if k not in ("timings", "backend")} == json.loads(
        json.dumps({k: v for k, v in ref.to_dict().items() if k not in ("timings", "backend")})
    )


def test_cli_saves_failures_next_to_out_and_returns_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sub" / "r.json"
    out.parent.mkdir()
    argv = ["verify", "--trials", "6", "--agents", "5..8", "--policy", "paper", "--seed", "1",
            "--workers", "1", "--out", str(out), "--quiet"]  # fmt: skip
    assert main(argv) == 1
    files = sorted((tmp_path / "sub" / "verify-failures").glob("*.json"))
    d = json.loads(out.read_text())
    assert len(files) == d["failures_total"] == d["counts"]["deadlock"] >= 1
    assert {f["file"] for f in d["failures"]} == {str(f) for f in files}
    assert "failing instance(s) saved under" in capsys.readouterr().out
    assert main(["transition", str(files[0]), "--policy", "paper", "--quiet"]) == 3
    assert main(["transition", str(files[0]), "--quiet"]) == 0


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--agents", "5..x"], "--agents must be a range LO..HI of integers"),
        (["--agents", "0..3"], "--agents must be >= 1, got '0..3'"),
        (["--obstacles", "0..1"], "--obstacles must lie in [0, 1), got '0..1'"),
        (["--trials", "-2"], "--trials must be an integer >= 0, got -2"),
        (["--workers", "0"], "--workers must be a positive integer or -1, got 0"),
        (["--seed", "-1"], "--seed must be an integer >= 0, got -1"),
    ],
)
def test_cli_bad_input_exits_2(
    args: list[str], match: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["verify", "--trials", "1", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gridform verify: error: ") and match in err


def test_cli_failures_dir_option(tmp_path: Path) -> None:
    fail = tmp_path / "here"
    argv = ["verify", "--trials", "12", "--agents", "5..20", "--policy", "paper", "--seed", "1",
            "--workers", "1", "--failures", str(fail), "--quiet"]  # fmt: skip
    assert main(argv) == 1
    assert any(fail.glob("verify-paper-seed1-trial*.json"))


def test_module_namespace() -> None:
    import gridform.verify as v

    assert set(v.__all__) <= set(dir(v))
