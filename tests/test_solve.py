"""Tests of the unlabeled-MAPF front end (gridform.mapf) and ``gridform solve``.

The small benchmark files used here are copies in ``tests/data/`` (empty-8-8.map and
its random-1 scen, random-32-32-20.map and the TSWAP instance
random-32-32-20_30agents_1.txt); the test that reads ``shared/benchmarks`` beside
the repository is skipped when it is not there.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from gridform.cli import main
from gridform.exceptions import FileFormatError, InvalidInputError, InvalidObstaclesError
from gridform.io import find_tswap_map, load_movingai, load_plan, load_tswap, read_mapf_vis
from gridform.mapf import solve_unlabeled
from gridform.validator import validate, validate_trajectory

DATA = Path(__file__).resolve().parent / "data"
EMPTY_MAP = DATA / "empty-8-8.map"
EMPTY_SCEN = DATA / "empty-8-8-random-1.scen"
TSWAP = DATA / "random-32-32-20_30agents_1.txt"
#: shared/ beside the repository: <repo>/../shared/benchmarks
SHARED = Path(__file__).resolve().parents[2] / "shared" / "benchmarks"


def _same_set(a: np.ndarray, b: np.ndarray) -> bool:
    return {tuple(x) for x in np.asarray(a).tolist()} == {tuple(x) for x in np.asarray(b).tolist()}


# ------------------------------------------------------------------------------ library


@pytest.mark.parametrize("following", [False, True])
def test_movingai_empty_8x8_ten_agents_valid(following: bool) -> None:
    inst = load_movingai(EMPTY_MAP, EMPTY_SCEN, 10)
    blocked, starts, goals = inst.obstacles, inst.start, inst.target
    assert blocked.shape == (8, 8) and not blocked.any()
    assert starts.shape == goals.shape == (10, 2)
    # the first scen line is "1 empty-8-8.map 8 8 1 4 4 7": x=1, y=4 -> (row 4, col 1)
    assert starts[0].tolist() == [4, 1] and goals[0].tolist() == [7, 4]
    plan = solve_unlabeled(starts, goals, blocked, following=following)
    assert plan.status == "done"
    assert plan.following is following
    assert validate(plan) == []
    assert _same_set(plan.trajectory[-1], goals)
    assert np.array_equal(plan.trajectory[0], starts)
    assert plan.metrics.makespan >= plan.metrics.lb_makespan
    assert plan.metrics.sum_of_costs >= plan.metrics.lb_sum_of_costs


@pytest.mark.parametrize("following", [False, True])
def test_tswap_random_32_32_20_thirty_agents_valid(following: bool) -> None:
    inst = load_tswap(TSWAP)  # map found next to the instance
    blocked, starts, goals = inst.obstacles, inst.start, inst.target
    assert inst.name == TSWAP.stem
    assert blocked.shape == (32, 32) and blocked.any()
    assert len(starts) == len(goals) == 30
    # first agent line "12,21,21,19": start x=12, y=21 -> (21, 12); goal (19, 21)
    assert starts[0].tolist() == [21, 12] and goals[0].tolist() == [19, 21]
    plan = solve_unlabeled(starts, goals, blocked, following=following)
    assert plan.status == "done"
    assert validate(plan) == []
    assert (
        validate_trajectory(
            plan.trajectory,
            shape=blocked.shape,
            obstacles=blocked,
            start=starts,
            target=goals,
            following=following,
        )
        == []
    )
    assert not blocked[plan.trajectory[..., 0], plan.trajectory[..., 1]].any()


@pytest.mark.parametrize("engine", ["matrix", "fast"])
def test_engines_give_the_same_solution(engine: str) -> None:
    inst = load_movingai(EMPTY_MAP, EMPTY_SCEN, 12)
    blocked, starts, goals = inst.obstacles, inst.start, inst.target
    ref = solve_unlabeled(starts, goals, blocked, engine="matrix")
    plan = solve_unlabeled(starts, goals, blocked, engine=engine)  # type: ignore[arg-type]
    assert plan.engine == engine
    assert np.array_equal(plan.trajectory, ref.trajectory)


def test_paper_policy_can_deadlock_safe_completes() -> None:
    # the first 21 agents of the scen: found by search to deadlock the paper's method
    inst = load_movingai(EMPTY_MAP, EMPTY_SCEN, 21)
    blocked, starts, goals = inst.obstacles, inst.start, inst.target
    paper = solve_unlabeled(starts, goals, blocked, policy="paper")
    assert paper.status == "deadlock" and paper.deadlock is not None
    assert validate(paper) == []  # a deadlocked plan is still collision-free
    safe = solve_unlabeled(starts, goals, blocked, policy="safe")
    assert safe.status == "done" and validate(safe) == []


def test_obstacles_must_be_a_2d_boolean_matrix() -> None:
    with pytest.raises(InvalidObstaclesError, match=r"obstacles must be a non-empty 2-D"):
        solve_unlabeled([[0, 0]], [[0, 1]], np.zeros(5, dtype=bool))
    with pytest.raises(InvalidObstaclesError, match=r"obstacles must be a boolean \(0/1\)"):
        solve_unlabeled([[0, 0]], [[0, 1]], np.full((2, 2), 3))


def test_the_old_argument_order_is_refused_with_a_hint() -> None:
    blocked = np.zeros((4, 4), dtype=bool)
    with pytest.raises(InvalidObstaclesError, match=r"takes \(start, target, obstacles\)"):
        solve_unlabeled(blocked, [[0, 0], [3, 3]], [[3, 0], [0, 3]])  # the map first: 0.1


def test_start_on_blocked_cell_is_rejected() -> None:
    blocked = np.zeros((2, 2), dtype=bool)
    blocked[0, 0] = True
    with pytest.raises(InvalidObstaclesError, match=r"start cell \(0, 0\) of agent 0"):
        solve_unlabeled([[0, 0]], [[1, 1]], blocked)


def test_movingai_scen_cell_on_a_wall(tmp_path: Path) -> None:
    (tmp_path / "m.map").write_text("type octile\nheight 1\nwidth 3\nmap\n.@.\n")
    (tmp_path / "m.scen").write_text("version 1\n0\tm.map\t3\t1\t1\t0\t2\t0\t1\n")
    with pytest.raises(FileFormatError, match=r"start \(0, 1\) of agent 0 is on a blocked cell"):
        load_movingai(tmp_path / "m.map", tmp_path / "m.scen")


def test_movingai_scen_cell_off_the_map(tmp_path: Path) -> None:
    # the scen says the map is 3 wide (so x=2 is on it), the map is 2 wide: refused
    # before any cell is looked at (issue 12: such a scen was accepted)
    (tmp_path / "m.map").write_text("type octile\nheight 1\nwidth 2\nmap\n..\n")
    (tmp_path / "m.scen").write_text("version 1\n0\tm.map\t3\t1\t0\t0\t2\t0\t1\n")
    with pytest.raises(FileFormatError, match=r"line 2: map_width x map_height 3x1 differs"):
        load_movingai(tmp_path / "m.map", tmp_path / "m.scen")


def test_movingai_missing_files(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"map_path .*nope.map.*: no such file"):
        load_movingai(tmp_path / "nope.map", EMPTY_SCEN)
    with pytest.raises(FileFormatError, match=r"scen_path .*nope.scen.*: no such file"):
        load_movingai(EMPTY_MAP, tmp_path / "nope.scen")


def test_movingai_too_many_agents() -> None:
    with pytest.raises(InvalidInputError, match=r"n=40 but .* has only 32 agents"):
        load_movingai(EMPTY_MAP, EMPTY_SCEN, 40)


def _tswap_copy(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copy(TSWAP, folder / TSWAP.name))


def test_tswap_map_lookup_order(tmp_path: Path) -> None:
    inst = _tswap_copy(tmp_path / "bench" / "tswap-instances")
    name = "random-32-32-20.map"
    # 3. ../movingai/maps relative to the instance's folder
    maps = tmp_path / "bench" / "movingai" / "maps"
    maps.mkdir(parents=True)
    shutil.copy(DATA / name, maps / name)
    assert find_tswap_map(inst, name).resolve() == (maps / name).resolve()
    # 2. map_dir wins over ../movingai/maps
    mdir = tmp_path / "mine"
    mdir.mkdir()
    shutil.copy(DATA / name, mdir / name)
    assert find_tswap_map(inst, name, mdir) == mdir / name
    # 1. next to the instance wins over both
    shutil.copy(DATA / name, inst.parent / name)
    assert find_tswap_map(inst, name, mdir) == inst.parent / name
    inst = load_tswap(inst, mdir)
    blocked, starts, _ = inst.obstacles, inst.start, inst.target
    assert blocked.shape == (32, 32) and len(starts) == 30


def test_tswap_map_not_found_lists_the_places(tmp_path: Path) -> None:
    inst = _tswap_copy(tmp_path)
    with pytest.raises(FileFormatError, match=r"map_file 'random-32-32-20.map' not found; tried"):
        load_tswap(inst, tmp_path / "elsewhere")


def test_tswap_missing_instance(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"path .*none.txt.*: no such file"):
        load_tswap(tmp_path / "none.txt")


@pytest.mark.skipif(not SHARED.is_dir(), reason="shared/benchmarks is not beside the repository")
def test_shared_tswap_instance_finds_map_in_movingai_maps() -> None:
    inst = SHARED / "tswap-instances" / TSWAP.name
    got = load_tswap(inst)  # via ../movingai/maps
    ref = load_tswap(TSWAP)
    assert np.array_equal(got.obstacles, ref.obstacles)
    assert np.array_equal(got.start, ref.start) and np.array_equal(got.target, ref.target)


# ---------------------------------------------------------------------------------- CLI


def _movingai_args(*extra: str) -> list[str]:
    return ["solve", "--map", str(EMPTY_MAP), "--scen", str(EMPTY_SCEN), "-N", "10", *extra]


def test_cli_writes_plan_and_mapf_vis(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, vis = tmp_path / "plan.json", tmp_path / "vis" / "sol.txt"
    vis.parent.mkdir()
    code = main(_movingai_args("--out", str(out), "--mapf-vis", str(vis)))
    text = capsys.readouterr().out
    assert code == 0
    assert "agents 10" in text and "makespan" in text and "lower bound" in text
    assert "sum of costs" in text and "planning time" in text
    assert text.rstrip().endswith("valid: yes")
    plan = load_plan(out)
    assert validate(plan) == []
    traj = read_mapf_vis(vis)
    assert np.array_equal(traj, plan.trajectory)
    # mapf-visualizer needs the map: copied next to the solution
    assert (vis.parent / EMPTY_MAP.name).read_bytes() == EMPTY_MAP.read_bytes()


def test_cli_spread_and_workers_options(tmp_path: Path) -> None:
    """--no-spread gives the fixed tie-breaking, --workers 2 the same plan."""
    plans = {}
    for name, extra in [("default", ()), ("fixed", ("--no-spread",)), ("two", ("--workers", "2"))]:
        out = tmp_path / f"{name}.json"
        assert main(_movingai_args("--following", "--out", str(out), *extra)) == 0
        plans[name] = load_plan(out)
        assert validate(plans[name]) == []
    inst = load_movingai(EMPTY_MAP, EMPTY_SCEN, 10)
    blocked, starts, goals = inst.obstacles, inst.start, inst.target
    fixed = solve_unlabeled(starts, goals, blocked, following=True, spread=False)
    assert np.array_equal(plans["fixed"].trajectory, fixed.trajectory)
    assert np.array_equal(plans["two"].trajectory, plans["default"].trajectory)


def test_cli_refuses_to_overwrite_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, vis = tmp_path / "plan.json", tmp_path / "sol.txt"
    out.write_text("keep me")
    assert main(_movingai_args("--out", str(out))) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "already exists" in err and "--force" in err
    assert out.read_text() == "keep me"
    vis.write_text("keep me too")
    assert main(_movingai_args("--mapf-vis", str(vis))) == 2
    assert vis.read_text() == "keep me too"
    assert main(_movingai_args("--out", str(out), "--mapf-vis", str(vis), "--force")) == 0
    assert validate(load_plan(out)) == []
    assert read_mapf_vis(vis).shape[1] == 10


def test_cli_map_copy_conflict_needs_force(tmp_path: Path) -> None:
    (tmp_path / EMPTY_MAP.name).write_text("a different file")
    vis = tmp_path / "sol.txt"
    assert main(_movingai_args("--mapf-vis", str(vis), "-q")) == 2
    assert not vis.exists()  # refused before anything was written
    assert main(_movingai_args("--mapf-vis", str(vis), "-q", "--force")) == 0
    assert (tmp_path / EMPTY_MAP.name).read_bytes() == EMPTY_MAP.read_bytes()


@pytest.mark.parametrize("following", [[], ["--following"]])
def test_cli_tswap_instance(following: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "--tswap-instance", str(TSWAP), *following]) == 0
    text = capsys.readouterr().out
    assert "agents 30" in text and f"following={bool(following)}" in text
    assert "valid: yes" in text


def test_cli_tswap_map_dir(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    inst = _tswap_copy(tmp_path / "inst")
    assert main(["solve", "--tswap-instance", str(inst), "-q"]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["solve", "--tswap-instance", str(inst), "--map-dir", str(DATA), "-q"]) == 0


def test_cli_deadlock_exit_3(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["solve", "--map", str(EMPTY_MAP), "--scen", str(EMPTY_SCEN), "-N", "21"]
    assert main([*args, "--policy", "paper"]) == 3
    text = capsys.readouterr().out
    assert "status deadlock" in text and "deadlock at step" in text and "valid: yes" in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["solve"], "give --map MAP --scen SCEN"),
        (["solve", "--map", str(EMPTY_MAP)], "give --map MAP --scen SCEN"),
        (["solve", "--map", "nope.map", "--scen", str(EMPTY_SCEN)], "no such file"),
        ([*_movingai_args()[:-2], "-N", "0"], "-N/--agents must be a positive integer"),
        ([*_movingai_args()[:-2], "-N", "99"], "has only 32 agents"),
        (
            ["solve", "--tswap-instance", str(TSWAP), "--map", str(EMPTY_MAP)],
            "cannot be combined",
        ),
        (["solve", "--tswap-instance", str(TSWAP), "-N", "3"], "-N/--agents is for --scen"),
        (_movingai_args("--map-dir", "x"), "--map-dir is for --tswap-instance"),
        (_movingai_args("--improve", "-1"), "--improve must be an integer >= 0, got -1"),
        (_movingai_args("--workers", "0"), "--workers must be a positive integer or -1, got 0"),
        (["solve", "--tswap-instance", str(EMPTY_MAP)], "expected 'key=value'"),
        (["solve", "--map", str(EMPTY_SCEN), "--scen", str(EMPTY_SCEN)], "expected a header"),
    ],
)
def test_cli_bad_input_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cli_bad_choice_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(_movingai_args("--policy", "best"))
    assert exc.value.code == 2
    assert "invalid choice: 'best'" in capsys.readouterr().err
