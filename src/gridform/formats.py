"""The ``"format"`` strings of gridform's files, each defined here and nowhere else.

Every gridform JSON file is an object whose ``"format"`` key names what it is and
its version (``docs/formats.md``). Each name carries its version, so a name never
changes meaning when a new version is written: :data:`PLAN_V2` is what
:func:`gridform.io.save_plan` writes, :data:`PLAN_V1` the older layout (still read,
and the layout of :func:`gridform.io.plan_to_dict`). This module imports nothing,
so the independent validator (:mod:`gridform.validator`) reads the same strings
without depending on the planner.

Examples
--------
>>> PLAN_V2, PLAN_V2 in PLAN_FORMATS, EXECUTION_V1
('gridform/plan@2', True, 'gridform/execution@1')
"""

from __future__ import annotations

__all__ = [
    "EXECUTION_V1",
    "INSTANCE_V1",
    "PLAN_FORMATS",
    "PLAN_V1",
    "PLAN_V2",
    "RUN_V1",
    "TRAJECTORIES_V1",
    "VERIFY_V1",
]

#: a formation-transition problem (``gridform.io.save_instance``)
INSTANCE_V1 = "gridform/instance@1"
#: the first plan layout: obstacles as cells, nested paths and trajectory
#: (``gridform.io.plan_to_dict``; files before issue 14)
PLAN_V1 = "gridform/plan@1"
#: the plan files ``gridform.io.save_plan`` writes: the map as text rows, flat arrays
PLAN_V2 = "gridform/plan@2"
#: every plan version the readers take, oldest first
PLAN_FORMATS = (PLAN_V1, PLAN_V2)
#: a world run (``gridform.world.simulate``)
RUN_V1 = "gridform/run@1"
#: a plan or run executed in continuous time (``gridform.execution``)
EXECUTION_V1 = "gridform/execution@1"
#: metric trajectories (``gridform export --json``)
TRAJECTORIES_V1 = "gridform/trajectories@1"
#: a verification campaign's report (``gridform verify``)
VERIFY_V1 = "gridform/verify@1"
