"""The simulation loop: frames, holds, forced moves, metrics, the paper's scenarios."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gridform.exceptions import InvalidInputError
from gridform.grid import named_formation
from gridform.validator import validate_run
from gridform.world import (
    MovingObstacle,
    builtin_scenario,
    load_scenario,
    run_scenario,
    save_run,
    simulate,
)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _cells(a):
    return {tuple(map(int, c)) for c in np.asarray(a).reshape(-1, 2)}


def _restored(run):
    last = run.frames[-1]
    want = _cells(np.asarray(run.desired_offsets) + np.array(run.goal))
    return last.center == run.goal and _cells(last.agents) == want


def _never_swept(run):
    """At every obstacle move l -> l+1, no agent's cell *before* the shift is taken."""
    for a, b in zip(run.frames[:-1], run.frames[1:]):
        if b.step != a.step:
            if _cells(a.agents) & _cells(b.moving_obstacles):
                return False
    return True


def _no_corner_cutting(run):
    """At every diagonal group shift, both corner cells of every agent are free."""
    world = run.world
    for a, b in zip(run.frames[:-1], run.frames[1:]):
        d = np.subtract(b.center, a.center)
        if d[0] and d[1]:
            moving = _cells(b.moving_obstacles)
            for r, c in a.agents:
                for cell in ((r + d[0], c), (r, c + d[1])):
                    if world[cell] or cell in moving:
                        return False
    return True


def test_diagonal_shift_never_cuts_a_corner():
    # the center goes diagonally up-right; the agent at offset (0, +1) would cut
    # the corner (5, 4) when the center moves (5, 2) -> (4, 3): it evades first
    world = np.zeros((8, 8), dtype=bool)
    world[5, 4] = True
    route = [(6 - k, 1 + k) for k in range(6)]
    run = simulate(world, [[1, 2]], (6, 1), (1, 6), grid_shape=(3, 3), route=route)
    assert run.status == "goal" and validate_run(run.to_dict()) == []
    assert _no_corner_cutting(run)
    assert run.metrics.max_off_desired == 1 and _restored(run)


def test_open_straight_route_steps_equal_route_length():
    world = np.zeros((20, 11), dtype=bool)
    run = simulate(world, named_formation("v", 5), (15, 5), (5, 5))
    m = run.metrics
    assert run.status == "goal"
    assert m.route_length == 10 and m.steps_to_goal == 10 and m.steps == 10
    assert m.agent_moves == 0 and m.holds == 0 and m.shifts == 10
    assert len(run.frames) == 11  # the start and one group shift per step
    assert [f.center for f in run.frames] == [(15 - k, 5) for k in range(11)]
    assert m.min_separation == pytest.approx(np.sqrt(2))  # V neighbours are diagonal
    assert all(r.off_desired == 0 and r.deviation == 0 for r in m.per_step)
    assert validate_run(run.to_dict()) == []


def test_one_pillar_by_hand():
    # One agent at offset (0, +1) of a 3x3 grid, the center goes up column 2 from
    # row 7 to row 1, a pillar at (4, 3) is on the agent's desired column. After
    # step l the center is at row 6 - l and the pillar at grid row l - 1 of
    # column 2, which is the agent's desired cell (1, 2) for l = 2 (O(l+1)) and
    # l = 3 (O(l)); so the agent is off its cell after steps 2 and 3 only, one
    # move to step aside (to the center cell) and one move back.
    world = np.zeros((9, 5), dtype=bool)
    world[4, 3] = True
    route = [(r, 2) for r in range(7, 0, -1)]
    run = simulate(world, [[1, 2]], (7, 2), (1, 2), grid_shape=(3, 3), route=route)
    m = run.metrics
    assert run.status == "goal" and m.steps_to_goal == 6
    assert [r.off_desired for r in m.per_step] == [0, 0, 1, 1, 0, 0]
    assert m.agent_moves == 2 and m.max_off_desired == 1
    assert (4, 3) not in {tuple(f.agents[0]) for f in run.frames}
    assert validate_run(run.to_dict()) == []
    assert _restored(run)


def test_frame_layout_within_a_step():
    run = run_scenario(builtin_scenario("diagonal"))
    for a, b in zip(run.frames[:-1], run.frames[1:]):
        assert b.t == a.t + 1
        if b.step == a.step:  # agent moves: center and moving obstacles fixed
            assert b.center == a.center
            assert _cells(b.moving_obstacles) == _cells(a.moving_obstacles)
            assert (np.abs(b.agents - a.agents).sum(axis=1) <= 1).all()
        else:  # group shift: everyone by the center's offset
            assert b.step == a.step + 1
            d = np.subtract(b.center, a.center)
            assert (b.agents - a.agents == d).all()


def test_paper_corridor():
    sc = builtin_scenario("corridor")
    run = run_scenario(sc)
    m = run.metrics
    assert run.status == "goal"
    assert validate_run(run.to_dict()) == []
    # straight route down column 8: 26 -> 3
    assert m.route_length == 23 and (run.route[:, 1] == 8).all()
    assert m.steps_to_goal == m.route_length + m.holds
    # in the one-cell corridor only the apex (on the center column) is on its cell
    assert m.max_off_desired == 4
    assert _restored(run) and m.final_off_desired == 0 and m.final_deviation == 0
    assert m.min_separation >= 1.0
    assert m.per_step[0].off_desired == 0 and m.per_step[-1].off_desired == 0


def test_paper_diagonal():
    run = run_scenario(builtin_scenario("diagonal"))
    m = run.metrics
    assert run.status == "goal"
    assert validate_run(run.to_dict()) == []
    assert m.max_off_desired >= 1  # someone had to evade the block
    assert _restored(run) and m.final_off_desired == 0
    assert _never_swept(run)
    assert m.forced_moves == 0


def test_hold_when_the_budget_is_too_small():
    sc = builtin_scenario("corridor")
    run = simulate(
        sc.world, sc.desired, sc.start, sc.goal, grid_shape=sc.grid_shape, moves_per_step=1
    )
    m = run.metrics
    events = [r.event for r in m.per_step]
    assert run.status == "goal"
    assert m.holds > 0 and m.forced_moves == 0  # static walls never force
    assert m.steps == m.shifts + m.holds + events.count("wait")
    assert all(r.moves <= 1 * 5 and r.makespan <= 1 for r in m.per_step)
    assert validate_run(run.to_dict()) == []
    assert _restored(run)


def test_stuck_when_the_formation_cannot_fit():
    # a 1x3 grid with agents at both ends can never enter a one-cell corridor
    world = np.ones((6, 3), dtype=bool)
    world[:, 1] = False
    world[0, :] = world[5, :] = False
    run = simulate(world, [[0, 0], [0, 2]], (5, 1), (0, 1), grid_shape=(1, 3), max_holds=3)
    assert run.status == "stuck"
    assert run.metrics.holds == 3 and run.metrics.planner_failures >= 1
    assert run.metrics.per_step[-1].note
    assert validate_run(run.to_dict()) == []


def test_forced_move_recorded():
    # A two-cell obstacle moves onto the agent's cell and the cell below; the (fake)
    # planner needs two moves to get out, the budget is one: the truncated plan
    # would end under the obstacle, so the whole plan is made (forced).
    ob = MovingObstacle.from_path([(1, 0), (1, 1)], footprint=[(0, 0), (1, 0)], name="door")

    def planner(pos, O_now, O_next):
        if tuple(pos[0]) == (1, 1):
            return np.array([[[1, 1]], [[2, 1]], [[2, 2]]])
        return pos[None]

    world = np.zeros((3, 8), dtype=bool)
    run = simulate(
        world, [[1, 1]], (1, 1), (1, 6), grid_shape=(3, 3), moving_obstacles=[ob],
        moves_per_step=1, planner=planner, route=[(1, c) for c in range(1, 7)],
    )  # fmt: skip
    first = run.metrics.per_step[0]
    assert first.event == "forced" and first.to_dict()["forced"] == 1
    assert run.metrics.forced_moves == 1
    assert validate_run(run.to_dict()) == []
    assert _never_swept(run)


def test_save_run_round_trip(tmp_path):
    run = simulate(np.zeros((5, 5), dtype=bool), [[1, 1]], (1, 1), (3, 3), grid_shape=(3, 3))
    data = json.loads(save_run(run, tmp_path / "run.json").read_text())
    assert data["format"] == "gridform/run@1"
    assert data["world"] == {"rows": 5, "cols": 5, "blocked": []}
    assert data["desired"] == [[0, 0]] and data["goal"] == [3, 3]
    assert set(data["metrics"]["per_step"][0]) >= {
        "step", "off_desired", "deviation", "moves", "holds", "forced",
        "planning_time",
    }  # fmt: skip
    assert validate_run(data) == []


def test_simulate_input_errors():
    w = np.zeros((5, 5), dtype=bool)
    w[0, 0] = True
    with pytest.raises(InvalidInputError, match=r"agent 0 of the desired formation .* \(0, 0\)"):
        simulate(w, [[0, 0]], (1, 1), (3, 3), grid_shape=(3, 3))
    with pytest.raises(InvalidInputError, match="moves_per_step must be a positive integer"):
        simulate(w, [[1, 1]], (1, 1), (3, 3), grid_shape=(3, 3), moves_per_step=0)
    with pytest.raises(InvalidInputError, match="policy must be 'safe' or 'paper'"):
        simulate(w, [[1, 1]], (1, 1), (3, 3), grid_shape=(3, 3), policy="fast")
    with pytest.raises(InvalidInputError, match=r"route cell 2 \(3, 3\) is no 8-neighbour"):
        simulate(w, [[1, 1]], (1, 1), (3, 3), grid_shape=(3, 3), route=[(1, 1), (1, 2), (3, 3)])


@pytest.mark.parametrize("name", ["pillars", "crossing"])
def test_large_builtins(name):
    sc = builtin_scenario(name)
    run = run_scenario(sc)
    assert run.status == "goal"
    assert validate_run(run.to_dict()) == []
    assert _restored(run)
    assert _never_swept(run) and _no_corner_cutting(run)
    assert run.metrics.steps_to_goal >= run.metrics.route_length


@pytest.mark.parametrize(
    "path", sorted(p.name for p in EXAMPLES.glob("*") if p.suffix in (".toml", ".yaml"))
)
def test_examples_run(path):
    run = run_scenario(load_scenario(EXAMPLES / path))
    assert run.status == "goal"
    assert validate_run(run.to_dict()) == []
