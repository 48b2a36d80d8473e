"""File formats: gridform JSON, Moving AI .map/.scen, TSWAP, mapf-visualizer."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from gridform.exceptions import FileFormatError, InvalidInputError
from gridform.io import (
    Instance,
    format_mapf_vis,
    instance_from_dict,
    instance_to_dict,
    load_instance,
    load_plan,
    load_run,
    plan_to_dict,
    read_map,
    read_mapf_vis,
    read_scen,
    read_tswap_instance,
    save_instance,
    save_plan,
    write_map,
    write_mapf_vis,
)
from gridform.validator import validate

DATA = Path(__file__).parent / "data"
#: shared/ beside the repository: <repo>/../shared/benchmarks
BENCH = Path(__file__).resolve().parents[2] / "shared" / "benchmarks"
MAPS = BENCH / "movingai" / "maps"
SCEN = BENCH / "movingai" / "scen"
TSWAP = BENCH / "tswap-instances"
needs_bench = pytest.mark.skipif(
    not BENCH.exists(), reason="shared/benchmarks is not beside the repository"
)


def write(tmp_path: Path, name: str, content: Any) -> Path:
    p = tmp_path / name
    p.write_text(content if isinstance(content, str) else json.dumps(content))
    return p


# ------------------------------------------------------------------------ instance


def instance_doc() -> dict[str, Any]:
    return json.loads((DATA / "instance-ok.json").read_text())


def test_load_instance_fixture():
    inst = load_instance(DATA / "instance-ok.json")
    assert inst.shape == (3, 4)
    assert inst.start.tolist() == [[1, 0], [1, 1], [1, 2]]
    assert inst.target.dtype == np.int64 and inst.target.shape == (3, 2)
    assert inst.obstacles.dtype == np.bool_ and np.argwhere(inst.obstacles).tolist() == [[0, 0]]
    assert inst.name == "tiny line to column" and inst.following is False


def test_instance_round_trip(tmp_path):
    inst = Instance((4, 5), [[0, 0], [3, 4]], [[1, 1], [2, 2]], [[0, 4]], following=True, name="x")
    p = tmp_path / "i.json"
    save_instance(inst, p)
    back = load_instance(p)
    assert back.shape == inst.shape and back.name == "x" and back.following is True
    np.testing.assert_array_equal(back.start, inst.start)
    np.testing.assert_array_equal(back.target, inst.target)
    np.testing.assert_array_equal(back.obstacles, inst.obstacles)
    assert instance_to_dict(back) == instance_to_dict(inst)
    assert instance_to_dict(instance_from_dict(instance_to_dict(inst))) == instance_to_dict(inst)


def test_save_never_overwrites_unless_asked(tmp_path):
    inst = load_instance(DATA / "instance-ok.json")
    p = tmp_path / "i.json"
    save_instance(inst, p)
    with pytest.raises(InvalidInputError, match=r"i\.json already exists; pass overwrite=True"):
        save_instance(inst, p)
    save_instance(inst, p, overwrite=True)
    assert load_instance(p).shape == (3, 4)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d.pop("start"), r"missing field 'start'"),
        (lambda d: d.pop("format"), r"missing field 'format'"),
        (lambda d: d.update(format="gridform/plan@1"), r"field 'format': expected 'gridform/ins"),
        (lambda d: d.update(grid={"rows": 0, "cols": 4}), r"field 'grid': rows and cols must be"),
        (lambda d: d.update(grid=[3, 4]), r"field 'grid': expected an object"),
        (lambda d: d["start"].append([5, 0]), r"field 'target': has 3 cells, 'start' has 4"),
        (lambda d: d["start"].__setitem__(2, [3, 0]), r"field 'start': cell 2 \[3, 0\] is off"),
        (lambda d: d["target"].__setitem__(0, [0, -1]), r"field 'target': cell 0 \[0, -1\] is off"),
        (lambda d: d["obstacles"].append([9, 9]), r"field 'obstacles': cell 1 \[9, 9\] is off"),
        (lambda d: d["obstacles"].append([1, 1]), r"field 'start': cell 1 \[1, 1\] is on an obs"),
        (lambda d: d["obstacles"].append([2, 3]), r"field 'target': cell 2 \[2, 3\] is on an obs"),
        (lambda d: d["start"].__setitem__(2, [1, 0]), r"field 'start': cells 0 and 2 are both"),
        (lambda d: d["target"].__setitem__(1, [0, 3]), r"field 'target': cells 0 and 1 are both"),
        (lambda d: d["start"].__setitem__(0, [1]), r"field 'start': item 0 must be a \[row, col\]"),
        (lambda d: d["start"].__setitem__(0, [1.5, 0]), r"item 0 must be a \[row, col\] pair"),
        (lambda d: d.update(start={}), r"field 'start': expected a list of \[row, col\] cells"),
        (lambda d: d.update(start=[], target=[]), r"field 'start': has no cells"),
        (lambda d: d.update(following="no"), r"field 'following': expected true or false"),
        (lambda d: d.update(name=3), r"field 'name': expected a string"),
        (lambda d: d["start"].__setitem__(1, [1, True]), r"field 'start': item 1 must be a \["),
        (lambda d: d["target"].__setitem__(2, [2, 10**30]), r"field 'target': item 2 must be"),
        (lambda d: d["obstacles"].append("x"), r"field 'obstacles': item 1 must be .*, got 'x'"),
        # the first cell that repeats an earlier one, and that one's first index
        (
            lambda d: d.update(
                target=[[2, 3], [0, 3], [2, 3], [0, 3]], start=[*d["start"], [2, 0]]
            ),
            r"field 'target': cells 0 and 2 are both \[2, 3\]",
        ),
    ],
)
def test_malformed_instance(tmp_path, change, match):
    d = instance_doc()
    change(d)
    p = write(tmp_path, "bad.json", d)
    with pytest.raises(FileFormatError, match=r"bad\.json: .*" + match):
        load_instance(p)


def test_bad_json_names_file_line_and_column(tmp_path):
    p = write(tmp_path, "broken.json", '{\n  "format": "gridform/instance@1",\n  "grid": }\n')
    with pytest.raises(FileFormatError, match=r"broken\.json: not valid JSON: .* line 3 column"):
        load_instance(p)


def test_not_a_json_object(tmp_path):
    p = write(tmp_path, "list.json", "[1, 2]")
    with pytest.raises(FileFormatError, match=r"list\.json: expected a JSON object, got list"):
        load_instance(p)


def test_not_utf8(tmp_path):
    p = tmp_path / "bin.json"
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(FileFormatError, match=r"bin\.json: not a UTF-8 text file"):
        load_instance(p)


def test_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_instance(tmp_path / "nope.json")


# ---------------------------------------------------------------------------- plan


@dataclass(frozen=True)
class FakeMetrics:
    makespan: int
    sum_of_costs: int
    timings: dict[str, float]


@dataclass(frozen=True)
class FakeDeadlock:
    step: int
    waiting: tuple[int, ...]


def fake_plan(status: str = "done") -> SimpleNamespace:
    d = json.loads((DATA / "plan-ok.json").read_text())
    obstacles = np.zeros((2, 3), bool)
    obstacles[0, 2] = True
    return SimpleNamespace(
        shape=(2, 3),
        obstacles=obstacles,
        start=np.array(d["start"]),
        target=np.array(d["target"]),
        assigned=np.array(d["targets"]),
        paths=tuple(np.array(p) for p in d["paths"]),
        model=None,
        trajectory=np.array(d["trajectory"]),
        status=status,
        deadlock=FakeDeadlock(np.int64(2), (np.int64(0),)) if status == "deadlock" else None,
        metrics=FakeMetrics(np.int64(3), 5, {"t_assign": np.float64(0.25)}),
        policy="safe",
        following=False,
        engine="fast",
    )


def test_plan_round_trip_and_validates(tmp_path):
    plan = fake_plan()
    p = tmp_path / "plan.json"
    save_plan(plan, p)
    loaded = load_plan(p)
    assert loaded.shape == (2, 3) and loaded.obstacles[0, 2] and loaded.status == plan.status
    assert np.array_equal(loaded.trajectory, plan.trajectory)
    d = loaded.to_dict()
    assert d["format"] == "gridform/plan@1"
    assert d["grid"] == {"rows": 2, "cols": 3} and d["obstacles"] == [[0, 2]]
    assert d["metrics"] == {"makespan": 3, "sum_of_costs": 5, "timings": {"t_assign": 0.25}}
    assert d["deadlock"] is None and d["policy"] == "safe" and d["engine"] == "fast"
    assert d == plan_to_dict(plan)
    assert validate(d) == [] and validate(plan) == [] and validate(loaded) == []
    # the file is gridform/plan@2; its trajectory is written one step per line
    text = p.read_text()
    assert '"format": "gridform/plan@2"' in text
    assert "\n    0,0,0,1,\n" in text


def test_plan_with_deadlock_dataclass(tmp_path):
    d = plan_to_dict(fake_plan("deadlock"))
    assert d["status"] == "deadlock" and d["deadlock"] == {"step": 2, "waiting": [0]}
    save_plan(d, tmp_path / "p.json")  # a plan dict is accepted too
    assert load_plan(tmp_path / "p.json").deadlock == {"step": 2, "waiting": [0]}


def test_save_plan_refuses_to_overwrite(tmp_path):
    p = tmp_path / "p.json"
    save_plan(fake_plan(), p)
    with pytest.raises(InvalidInputError, match=r"p\.json already exists; pass overwrite=True"):
        save_plan(fake_plan(), p)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d.pop("trajectory"), r"missing field 'trajectory'"),
        (lambda d: d.pop("metrics"), r"missing field 'metrics'"),
        (lambda d: d.update(format="gridform/instance@1"), r"field 'format': expected 'gridform/p"),
        (lambda d: d.update(status="ok"), r"field 'status': expected 'done' or 'deadlock'"),
        (lambda d: d.update(following=1), r"field 'following': expected true or false"),
        (lambda d: d.update(metrics=[]), r"field 'metrics': expected an object"),
        (lambda d: d.update(deadlock=3), r"field 'deadlock': expected an object or null"),
        (lambda d: d.update(trajectory=[]), r"field 'trajectory': expected a non-empty list"),
        (
            lambda d: d["trajectory"][2].pop(),
            r"field 'trajectory\[2\]': has 1 cells, 'start' has 2",
        ),
        (lambda d: d["targets"].pop(), r"field 'targets': has 1 cells, 'start' has 2"),
        (lambda d: d["paths"].pop(), r"field 'paths': expected a list of 2 paths, got 1"),
        (lambda d: d["paths"][1].append(7), r"field 'paths\[1\]': item 3 must be"),
        (lambda d: d.update(engine=5), r"field 'engine': expected a string"),
    ],
)
def test_malformed_plan(tmp_path, change, match):
    d = json.loads((DATA / "plan-ok.json").read_text())
    change(d)
    p = write(tmp_path, "bad-plan.json", d)
    with pytest.raises(FileFormatError, match=r"bad-plan\.json: " + match):
        load_plan(p)
    with pytest.raises(FileFormatError, match=r"plan: " + match):
        plan_to_dict(d)


def test_load_plan_keeps_kinematic_errors_for_the_validator(tmp_path):
    d = json.loads((DATA / "plan-ok.json").read_text())
    d["trajectory"][1] = [[1, 1], [1, 1]]  # a jump and a vertex conflict: still loads
    kinds = {v.kind for v in validate(load_plan(write(tmp_path, "p.json", d)))}
    assert {"jump", "vertex"} <= kinds


def test_load_run(tmp_path):
    run = load_run(DATA / "run-ok.json")
    assert run.moves_per_step == 2 and run.agents.ndim == 3
    assert run.to_dict()["frames"] == json.loads((DATA / "run-ok.json").read_text())["frames"]
    p = write(tmp_path, "r.json", {"format": "gridform/plan@1"})
    with pytest.raises(
        FileFormatError, match=r"r\.json: field 'format': expected 'gridform/run@1'"
    ):
        load_run(p)


# ---------------------------------------------------------------- Moving AI .map


def test_read_tiny_map_characters():
    grid = read_map(DATA / "tiny-3x5.map")
    assert grid.shape == (3, 5) and grid.dtype == np.bool_
    # .G@..  /  T..W.  /  ..S.O
    assert grid.astype(int).tolist() == [[0, 0, 1, 0, 0], [1, 0, 0, 1, 0], [0, 0, 0, 0, 1]]
    assert not read_map(DATA / "tiny-3x5.map", w_blocked=False)[1, 3]
    assert read_map(DATA / "tiny-3x5.map", passable=".GSW", blocked="@OT").sum() == 3


@needs_bench
def test_read_benchmark_maps():
    grid = read_map(MAPS / "random-32-32-20.map")
    assert grid.shape == (32, 32) and int((~grid).sum()) == 819
    rows = (MAPS / "random-32-32-20.map").read_text().splitlines()[4:]
    assert grid[0, 10] == (rows[0][10] in "@T") and grid[0, 10]


@needs_bench
def test_non_square_map_pins_row_col():
    grid = read_map(MAPS / "den312d.map")
    assert grid.shape == (81, 65)  # height 81 rows, width 65 columns
    assert int((~grid).sum()) == 2445
    rows = (MAPS / "den312d.map").read_text().splitlines()[4:]
    assert all(grid[r, c] == (rows[r][c] != ".") for r in range(0, 81, 7) for c in range(65))


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("type octile\nwidth 2\nmap\n..\n", r"header has no 'height' line"),
        ("type octile\nheight x\nwidth 2\nmap\n..\n", r"header 'height' must be a positive int"),
        ("type octile\nheight 2\nwidth 2\n..\n..\n", r"line 4: expected a header line"),
        ("type octile\nheight 2\nwidth 2\n", r"no 'map' line"),
        ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", r"height 3, the map has 2 rows"),
        ("type octile\nheight 1\nwidth 2\nmap\n..\n..\n", r"line 6: more map rows than height"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n...\n", r"line 6: row 1 has 3 characters"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.x\n", r"line 6 column 2: unknown map char"),
        ("type octile\nheight 0\nwidth 2\nmap\n", r"header 'height' must be positive"),
    ],
)
def test_malformed_map(tmp_path, text, match):
    p = write(tmp_path, "bad.map", text)
    with pytest.raises(FileFormatError, match=r"bad\.map: .*" + match):
        read_map(p)


def test_read_map_rejects_a_character_both_passable_and_blocked():
    with pytest.raises(InvalidInputError, match=r"characters 'T' are both in passable"):
        read_map(DATA / "tiny-3x5.map", passable=".T")


def test_write_map_round_trip(tmp_path):
    grid = read_map(DATA / "tiny-3x5.map")
    p = tmp_path / "out.map"
    write_map(grid, p)
    np.testing.assert_array_equal(read_map(p), grid)
    with pytest.raises(InvalidInputError, match=r"out\.map already exists"):
        write_map(grid, p)
    with pytest.raises(InvalidInputError, match=r"blocked must be a non-empty 2-D matrix"):
        write_map([1, 0], tmp_path / "x.map")
    with pytest.raises(InvalidInputError, match=r"blocked must be a boolean \(0/1\) matrix"):
        write_map([[2, 0]], tmp_path / "x.map")


# --------------------------------------------------------------- Moving AI .scen


def test_read_tiny_scen_converts_x_y_to_row_col():
    starts, goals, name = read_scen(DATA / "tiny-3x5.scen")
    assert name == "tiny-3x5.map"
    assert starts.tolist() == [[0, 0], [2, 1]] and goals.tolist() == [[1, 4], [2, 3]]
    grid = read_map(DATA / "tiny-3x5.map")
    assert not grid[starts[:, 0], starts[:, 1]].any()
    assert not grid[goals[:, 0], goals[:, 1]].any()
    s1, g1, _ = read_scen(DATA / "tiny-3x5.scen", n=1)
    assert s1.tolist() == [[0, 0]] and g1.tolist() == [[1, 4]]


@needs_bench
def test_non_square_scen_pins_row_col():
    # first line: 16 den312d.map 65 81 61 40 8 14 ... -> start x=61, y=40
    starts, goals, name = read_scen(SCEN / "den312d-random-1.scen", n=200)
    assert name == "den312d.map" and starts.shape == (200, 2)
    assert starts[0].tolist() == [40, 61] and goals[0].tolist() == [14, 8]
    grid = read_map(MAPS / name)
    assert not grid[starts[:, 0], starts[:, 1]].any()
    assert not grid[goals[:, 0], goals[:, 1]].any()
    assert starts[:, 0].max() < 81 and starts[:, 1].max() < 65


@needs_bench
def test_read_whole_scen():
    starts, goals, _ = read_scen(SCEN / "random-32-32-20-random-1.scen")
    assert starts.shape == goals.shape == (409, 2)
    assert starts[0].tolist() == [16, 5] and goals[0].tolist() == [24, 31]
    assert len({tuple(s) for s in starts.tolist()}) == 409


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0\tm.map\t5\t3\t0\t0\t1\t1\t1\n", r"first line must be 'version 1'"),
        ("", r"first line must be 'version 1'"),
        ("version 1\n0\tm.map\t5\t3\t0\t0\t1\t1\n", r"line 2: expected 9 tab-separated fields"),
        ("version 1\n0\tm.map\t5\t3\ta\t0\t1\t1\t1\n", r"line 2: map_width, map_height and"),
        (
            "version 1\n0\tm.map\t5\t3\t5\t0\t1\t1\t1\n",
            r"line 2: start \(x=5, y=0\) is outside the 5x3",
        ),
        (
            "version 1\n0\tm.map\t5\t3\t0\t0\t1\t3\t1\n",
            r"line 2: goal \(x=1, y=3\) is outside the 5x3",
        ),
        (
            "version 1\n0\tm.map\t5\t3\t0\t0\t1\t1\t1\n0\tn.map\t5\t3\t1\t0\t2\t1\t1\n",
            r"line 3: map_file 'n.map' differs from 'm.map'",
        ),
    ],
)
def test_malformed_scen(tmp_path, text, match):
    p = write(tmp_path, "bad.scen", text)
    with pytest.raises(FileFormatError, match=r"bad\.scen: " + match):
        read_scen(p)


@pytest.mark.parametrize(
    ("n", "match"),
    [
        (3, r"n=3 but .*tiny-3x5\.scen has only 2 agents"),
        (0, r"n must be an integer >= 1 or None, got 0"),
    ],
)
def test_read_scen_bad_n(n, match):
    with pytest.raises(InvalidInputError, match=match):
        read_scen(DATA / "tiny-3x5.scen", n=n)


# -------------------------------------------------------------------------- TSWAP


def test_read_tiny_tswap_instance():
    inst = read_tswap_instance(DATA / "tiny-3x5_tswap.txt")
    assert inst.map_file == "tiny-3x5.map"
    assert inst.header == {"map_file": "tiny-3x5.map", "agents": "2", "seed": "0"}
    starts, goals, _ = read_scen(DATA / "tiny-3x5.scen")
    np.testing.assert_array_equal(inst.starts, starts)
    np.testing.assert_array_equal(inst.goals, goals)


@needs_bench
def test_read_benchmark_tswap_instance():
    inst = read_tswap_instance(TSWAP / "random-32-32-20_30agents_1.txt")
    assert inst.map_file == "random-32-32-20.map" and inst.header["max_timestep"] == "2000"
    assert inst.starts.shape == inst.goals.shape == (30, 2)
    assert inst.starts[0].tolist() == [21, 12] and inst.goals[0].tolist() == [19, 21]
    grid = read_map(MAPS / inst.map_file)
    assert not grid[inst.starts[:, 0], inst.starts[:, 1]].any()
    assert not grid[inst.goals[:, 0], inst.goals[:, 1]].any()


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("agents=1\n0,0,1,1\n", r"no 'map_file=' header line"),
        ("map_file=m.map\nagents=2\n0,0,1,1\n", r"header says agents=2, the file has 1"),
        ("map_file=m.map\n0,0,1\n", r"line 2: expected 'key=value' or 'sx,sy,gx,gy'"),
        ("map_file=m.map\n0,0,1,-1\n", r"line 2: expected 'key=value' or 'sx,sy,gx,gy'"),
        ("map_file=m.map\n", r"no agent lines"),
        ("map_file=m.map\nagents=two\n0,0,1,1\n", r"header 'agents' must be an integer"),
    ],
)
def test_malformed_tswap_instance(tmp_path, text, match):
    p = write(tmp_path, "bad.txt", text)
    with pytest.raises(FileFormatError, match=r"bad\.txt: " + match):
        read_tswap_instance(p)


# ------------------------------------------------------------------ mapf-visualizer


def test_mapf_vis_writes_x_as_column_on_a_non_square_grid(tmp_path):
    # 2 rows x 3 cols: agent 0 walks along row 1 from col 0 to col 2
    traj = np.array([[[1, 0], [0, 2]], [[1, 1], [0, 2]], [[1, 2], [0, 1]]])
    text = format_mapf_vis(traj)
    assert text == "0:(0,1),(2,0),\n1:(1,1),(2,0),\n2:(2,1),(1,0),\n"
    p = tmp_path / "sol.txt"
    write_mapf_vis(traj, p)
    assert p.read_text() == text
    np.testing.assert_array_equal(read_mapf_vis(p), traj)
    with pytest.raises(InvalidInputError, match=r"sol\.txt already exists"):
        write_mapf_vis(traj, p)
    write_mapf_vis(traj, p, overwrite=True)
    buf = io.StringIO()
    write_mapf_vis(traj, buf)
    assert buf.getvalue() == text


def test_read_mapf_vis_skips_solver_headers():
    text = "agents=1\nmap_file=m.map\nsolution=\n0:(1,2),\n1:(1,3),\n"
    assert read_mapf_vis(io.StringIO(text)).tolist() == [[[2, 1]], [[3, 1]]]


@pytest.mark.parametrize(
    ("traj", "match"),
    [
        ([[0, 0]], r"trajectory must have shape \(T\+1, N, 2\), got an array of shape \(1, 2\)"),
        (np.zeros((0, 1, 2)), r"trajectory must have shape"),
        ([[[0.5, 0]]], r"trajectory must hold integer cells, got 0\.5"),
        ([[[True, False]]], r"trajectory must hold integer cells, got booleans"),
    ],
)
def test_format_mapf_vis_bad_trajectory(traj, match):
    with pytest.raises(InvalidInputError, match=match):
        format_mapf_vis(traj)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0:(1,2),\n2:(1,3),\n", r"line 2: step 2 where step 1 was expected"),
        ("0:(1,2),\n1:(1,3),(0,0),\n", r"line 2: 2 agents, step 0 has 1"),
        ("0:(1,2\n", r"line 1: expected 't:\(x,y\),\(x,y\),...'"),
        ("\n", r"no step lines"),
    ],
)
def test_read_mapf_vis_malformed(text, match):
    buf = io.StringIO(text)
    with pytest.raises(FileFormatError, match=r"<stream>: " + match):
        read_mapf_vis(buf)


def test_instance_obstacles_on_a_two_column_grid_are_cells():
    inst = Instance((3, 2), [[0, 0]], [[2, 1]], [[0, 1], [1, 0], [1, 1]])
    assert np.argwhere(inst.obstacles).tolist() == [[0, 1], [1, 0], [1, 1]]
    matrix = np.zeros((3, 2), bool)
    matrix[2, 0] = True
    assert np.argwhere(Instance((3, 2), [[0, 0]], [[2, 1]], matrix).obstacles).tolist() == [[2, 0]]


def test_map_reader_and_writer_arguments_are_checked(tmp_path):
    with pytest.raises(InvalidInputError, match="passable must be a string, got None"):
        read_map(DATA / "tiny-3x5.map", passable=None)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="w_blocked must be True or False, got 'yes'"):
        read_map(DATA / "tiny-3x5.map", w_blocked="yes")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="blocked must be a numeric array, got"):
        write_map([["@", "."]], tmp_path / "m.map")
    with pytest.raises(InvalidInputError, match="blocked must hold real numbers, got complex"):
        write_map([[1j, 0]], tmp_path / "m.map")
