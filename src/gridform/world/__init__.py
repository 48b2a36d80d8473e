"""The group in the world: maps, moving obstacles, navigation, simulation runs.

The paper (Sec. II) splits formation control in two levels: driving the center
of the formation grid through the world towards a goal, and keeping the agents in
formation on the grid around it. This package is the first level and the loop
that joins both:

* :mod:`~gridform.world.maps` -- :func:`load_world` (MovingAI ``.map``, ASCII,
  PNG, numpy) to a boolean matrix, ``True`` = blocked;
* :mod:`~gridform.world.moving` -- :class:`MovingObstacle` (scripted paths or a
  velocity, single cells or shapes, at most one 8-neighbour per step);
* :mod:`~gridform.world.navigation` -- :func:`plan_route`, 8-connected A* that
  prefers wide passages;
* :mod:`~gridform.world.simulation` -- :func:`simulate`, the loop of controller
  steps and group shifts, giving a :class:`Run` (``gridform/run@1``);
* :mod:`~gridform.world.scenario` -- scenario files (:func:`load_scenario`);
* :mod:`~gridform.world.builtin` -- :func:`builtin_scenario`: ``corridor`` and
  ``diagonal`` (the paper's Figs. 1 and 2), ``pillars`` and ``crossing``.

Examples
--------
>>> from gridform.world import builtin_scenario, run_scenario
>>> run = run_scenario(builtin_scenario("corridor"))
>>> run.status, run.metrics.final_off_desired
('goal', 0)
"""

from __future__ import annotations

from .builtin import BUILTIN_SCENARIOS, builtin_scenario, builtin_scenario_path
from .maps import load_world, parse_world_ascii, world_to_ascii
from .moving import MovingObstacle, moving_cells, moving_occupancy
from .navigation import plan_route, route_cost_field, wall_distance
from .scenario import Scenario, load_scenario, run_scenario, scenario_from_dict
from .simulation import Frame, Run, RunMetrics, StepRecord, save_run, simulate

__all__ = [
    "BUILTIN_SCENARIOS",
    "Frame",
    "MovingObstacle",
    "Run",
    "RunMetrics",
    "Scenario",
    "StepRecord",
    "builtin_scenario",
    "builtin_scenario_path",
    "load_scenario",
    "load_world",
    "moving_cells",
    "moving_occupancy",
    "parse_world_ascii",
    "plan_route",
    "route_cost_field",
    "run_scenario",
    "save_run",
    "scenario_from_dict",
    "simulate",
    "wall_distance",
    "world_to_ascii",
]
