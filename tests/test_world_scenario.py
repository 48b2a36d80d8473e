"""Scenario files (TOML / YAML) and the built-in scenarios; one clear error per bad field."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from gridform.exceptions import FileFormatError, InvalidInputError
from gridform.grid import named_formation
from gridform.world import (
    BUILTIN_SCENARIOS,
    builtin_scenario,
    load_scenario,
    scenario_from_dict,
)

GOOD = """
name = "tiny"
agents = 5
start = [10, 5]
goal = [2, 5]
moves_per_step = 4
policy = "paper"
seed = 3

[world]
ascii = '''
{rows}
'''

[formation]
name = "v"

[[moving_obstacles]]
name = "cart"
path = [[5, 0], [5, 1], [6, 2]]
footprint = [[0, 0], [0, 1]]
after = "vanish"

[[moving_obstacles]]
start = [0, 0]
velocity = [1, 1]
steps = 3
""".replace("{rows}", "\n".join(["..........."] * 13))


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_good_toml(tmp_path):
    sc = load_scenario(_write(tmp_path, GOOD))
    assert sc.name == "tiny" and sc.n_agents == 5 and sc.grid_shape == (11, 11)
    assert sc.world.shape == (13, 11) and not sc.world.any()
    assert sc.start == (10, 5) and sc.goal == (2, 5)
    assert sc.moves_per_step == 4 and sc.policy == "paper" and sc.seed == 3
    assert (sc.desired == named_formation("v", 5)).all()
    cart, other = sc.moving_obstacles
    assert cart.name == "cart" and cart.cells_at(2).tolist() == [[6, 2], [6, 3]]
    assert cart.cells_at(3).shape == (0, 2)
    assert other.anchor_at(10) == (3, 3)


def test_yaml_gives_the_same_scenario(tmp_path):
    pytest.importorskip("yaml")
    text = textwrap.dedent(
        """
        agents: 1
        start: [1, 1]
        goal: [1, 3]
        world: {ascii: "....\\n....\\n...."}
        formation: {offsets: [[0, 0]], grid: [3, 3]}
        moving_obstacles:
          - {name: b, start: [0, 3], velocity: [0, -1]}
        """
    )
    sc = load_scenario(_write(tmp_path, text, "s.yaml"))
    assert sc.name == "s" and sc.desired.tolist() == [[1, 1]] and sc.grid_shape == (3, 3)
    assert sc.moving_obstacles[0].anchor_at(2) == (0, 1)


def test_map_path_relative_to_the_file(tmp_path):
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "w.map").write_text(
        "type octile\nheight 3\nwidth 4\nmap\n....\n.@..\n....\n"
    )
    text = 'agents = 1\nstart = [0, 0]\ngoal = [2, 3]\n[world]\nmap = "maps/w.map"\n'
    text += "[formation]\noffsets = [[0, 0]]\ngrid = [3, 3]\n"
    sc = load_scenario(_write(tmp_path, text))
    assert sc.world.shape == (3, 4) and sc.world[1, 1]


def test_random_obstacles_are_seeded():
    base = {
        "agents": 1, "start": [0, 0], "goal": [0, 5], "seed": 4,
        "world": {"ascii": "\n".join(["......"] * 6)}, "formation": {"name": "v"},
        "random_obstacles": {"count": 3, "velocity": [1, 0], "rows": [0, 1], "cols": [0, 5]},
    }  # fmt: skip
    a = scenario_from_dict(base).moving_obstacles
    b = scenario_from_dict(base).moving_obstacles
    assert len(a) == 3 and [o.anchor_at(0) for o in a] == [o.anchor_at(0) for o in b]


def test_builtins_load():
    for name in BUILTIN_SCENARIOS:
        sc = builtin_scenario(name)
        assert sc.name == name and not sc.world[sc.start] and not sc.world[sc.goal]
    assert builtin_scenario("pillars").n_agents == 20
    assert builtin_scenario("crossing").n_agents == 50
    assert builtin_scenario("diagonal").moving_obstacles[0].velocity == (0, 1)
    with pytest.raises(InvalidInputError, match="unknown built-in scenario 'nope'"):
        builtin_scenario("nope")


def _base():
    return {
        "agents": 1,
        "start": [1, 1],
        "goal": [1, 3],
        "world": {"ascii": "....\n....\n...."},
        "formation": {"name": "v"},
    }


def _with(**changes):
    d = _base()
    for key, value in changes.items():
        if value is None:
            d.pop(key)
        else:
            d[key] = value
    return d


BAD = [
    (_with(start=None), r"missing required key 'start'"),
    (_with(goal=[1]), r"goal must be a \[row, col\] pair of integers, got \[1\]"),
    (_with(goal=[1, 9]), r"goal \(1, 9\) is off the 3x4 world"),
    (_with(start=[1, 1], world={"ascii": "....\n.#..\n...."}), r"start \(1, 1\) is a blocked cell"),
    (_with(agents=0), r"agents must be an integer >= 1, got 0"),
    (_with(agents="5"), r"agents must be an integer >= 1, got '5'"),
    (_with(speed=3), r"unknown key 'speed' at the top level"),
    (_with(policy="fast"), r"policy must be 'safe' or 'paper', got 'fast'"),
    (_with(moves_per_step=0), r"moves_per_step must be an integer >= 1, got 0"),
    (_with(world={"ascii": "..", "map": "x.map"}), r"world needs exactly one of 'map' or 'ascii'"),
    (_with(world={"ascii": "..x"}), r"world: world.ascii row 0 col 2 has unknown character 'x'"),
    (_with(world={"map": "missing.map"}), r"world.map file .*missing.map.* does not exist"),
    (_with(world={"ascii": "..", "colour": 1}), r"unknown key 'colour' in world"),
    (_with(formation={"name": "star"}), r"formation.name must be one of v, line"),
    (_with(formation={"offsets": [[0, 0], [0, 1]]}), r"agents is 1 but formation.offsets has 2"),
    (_with(formation={"offsets": [[0, 0]], "grid": [0, 3]}), r"formation.grid must be positive"),
    (_with(agents=None), r"formation.name needs the key 'agents'"),
    (
        _with(moving_obstacles=[{"name": "cart", "path": [[0, 0], [0, 2]]}]),
        r"moving obstacle 'cart' jumps from \(0, 0\) at step 0 to \(0, 2\) at step 1",
    ),
    (
        _with(moving_obstacles=[{"start": [0, 0], "velocity": [0, 2]}]),
        r"moving_obstacles\[0\]: velocity of moving obstacle 'obstacle 0' is \(0, 2\)",
    ),
    (
        _with(moving_obstacles=[{"start": [0, 0]}]),
        r"moving_obstacles\[0\] needs 'path', or 'start'",
    ),
    (
        _with(moving_obstacles=[{"path": [[0, 0]], "speed": 1}]),
        r"unknown key 'speed' in moving_obstacles\[0\]",
    ),
    (_with(moving_obstacles={"path": [[0, 0]]}), r"moving_obstacles must be a list of tables"),
    (_with(random_obstacles={"count": 1}), r"random_obstacles needs the key 'velocity'"),
    # the checks of gridform._checks, named by file and key
    (_with(name=""), r"scenario <dict>: name must be a non-empty string, got ''"),
    (_with(description=3), r"description must be a string, got 3"),
    (_with(agents=10**30), r"agents must be an integer within \+-2\*\*62, got 1000"),
    (_with(seed=-1), r"seed must be an integer >= 0, got -1"),
    (_with(start=[1, True]), r"start must be a \[row, col\] pair of integers, got \[1, True\]"),
    (_with(method="best"), r"method must be 'auto', 'pipeline' or 'optimal', got 'best'"),
    (_with(time_limit=0), r"time_limit must be a number of seconds > 0, got 0"),
    (_with(time_limit="1"), r"time_limit must be a number of seconds > 0, got '1'"),
    (_with(world={"ascii": 3}), r"world.ascii must be a string, got 3"),
    (_with(world={"ascii": "..", "water_blocked": "no"}), r"water_blocked must be True or False"),
    (_with(formation={"offsets": [[0, 0], [0]]}), r"formation.offsets: item 1 must be a \[row"),
    (_with(formation={"offsets": [[0, 0]], "grid": [2.5, 3]}), r"formation.grid must be a \["),
    (
        _with(moving_obstacles=[{"name": 7, "path": [[0, 0]]}]),
        r"moving_obstacles\[0\].name must be a string, got 7",
    ),
]


@pytest.mark.parametrize("data, message", BAD, ids=[m[:30] for _, m in BAD])
def test_bad_field_gives_one_clear_error(data, message):
    with pytest.raises(FileFormatError, match=message):
        scenario_from_dict(data)


def test_bad_files(tmp_path):
    with pytest.raises(FileFormatError, match=r"scenario s.toml is not valid TOML"):
        load_scenario(_write(tmp_path, "agents = = 3"))
    pytest.importorskip("yaml")
    with pytest.raises(FileFormatError, match=r"scenario s.yaml is not valid YAML"):
        load_scenario(_write(tmp_path, "agents: [1, 2\n", "s.yaml"))
    with pytest.raises(FileFormatError, match=r"scenario l.yaml must be a table of keys"):
        load_scenario(_write(tmp_path, "- 1\n- 2\n", "l.yaml"))
    with pytest.raises(FileFormatError, match=r"scenario s.toml: start must be"):
        load_scenario(_write(tmp_path, GOOD.replace("start = [10, 5]", 'start = "top"')))


def test_dict_scenario_desired_cells():
    sc = scenario_from_dict(_with(formation={"offsets": [[0, 0]], "grid": [3, 5]}))
    assert sc.desired.tolist() == [[1, 2]] and sc.grid_shape == (3, 5)
    sc = scenario_from_dict(_with(formation={"cells": [[0, 4]], "grid": [3, 5]}))
    assert sc.desired.tolist() == [[0, 4]]
    with pytest.raises(FileFormatError, match=r"formation.cells cell \(3, 0\) of agent 0 is off"):
        scenario_from_dict(_with(formation={"cells": [[3, 0]], "grid": [3, 5]}))
    with pytest.raises(FileFormatError, match="needs exactly one of 'name', 'offsets' or 'cells'"):
        scenario_from_dict(_with(formation={"cells": [[0, 0]], "name": "v"}))
    assert isinstance(sc.world, np.ndarray)


@pytest.mark.parametrize(
    ("table", "new"),
    [
        ({"formation": {"shape": "v"}}, "name"),
        ({"random_obstacles": {"shape": [[0, 0]]}}, "footprint"),
    ],
)
def test_a_key_renamed_in_0_2_gets_a_hint(table, new):
    with pytest.raises(FileFormatError, match=rf"unknown key 'shape' .*it is called '{new}'"):
        scenario_from_dict(_with(**table))
