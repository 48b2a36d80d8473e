"""Files: gridform's JSON instances/plans/runs and other tools' formats.

Every reader returns ``(row, col)`` cells; the ``(x, y)`` = ``(col, row)`` pairs of
the Moving AI, TSWAP and mapf-visualizer formats are converted here and nowhere
else. See ``docs/formats.md`` for the formats field by field.

=================================  =============================================
:func:`load_instance` / save       ``gridform/instance@1`` JSON
:func:`load_plan` / save           ``gridform/plan@2`` JSON (reads ``@1``), a :class:`PlanRecord`
:func:`load_run`                   ``gridform/run@1`` JSON, a :class:`RunFile`
:func:`read_map` / ``write_map``   Moving AI ``.map``
:func:`read_scen`                  Moving AI ``.scen``
:func:`read_tswap_instance`        TSWAP instance ``.txt``
:func:`load_movingai`              ``.map`` + ``.scen`` as an :class:`Instance`
:func:`load_tswap`                 TSWAP instance + its map as an :class:`Instance`
:func:`write_mapf_vis`             mapf-visualizer solution text
:mod:`gridform.io.outputs`         atomic writes, up-front output checks
=================================  =============================================

Examples
--------
>>> from gridform.io import format_mapf_vis
>>> format_mapf_vis([[[1, 2]]])
'0:(2,1),\\n'
"""

from __future__ import annotations

from ..formats import INSTANCE_V1, PLAN_FORMATS, PLAN_V1, PLAN_V2, RUN_V1
from .jsonfmt import (
    Instance,
    instance_from_dict,
    instance_to_dict,
    load_instance,
    load_json,
    plan_from_compact,
    plan_to_compact,
    plan_to_dict,
    save_instance,
    save_plan,
)
from .mapfvis import format_mapf_vis, read_mapf_vis, write_mapf_vis
from .movingai import load_movingai, read_map, read_scen, write_map
from .plan import Deadlock, PlanRecord, TransitionMetrics, Wait
from .records import (
    RunFile,
    as_execution,
    as_plan,
    as_plan_or_run,
    as_run,
    load_plan,
    load_run,
    plan_from_dict,
)
from .tswap import TswapInstance, find_tswap_map, load_tswap, read_tswap_instance

__all__ = [
    "INSTANCE_V1",
    "PLAN_FORMATS",
    "PLAN_V1",
    "PLAN_V2",
    "RUN_V1",
    "Deadlock",
    "Instance",
    "PlanRecord",
    "RunFile",
    "TransitionMetrics",
    "TswapInstance",
    "Wait",
    "as_execution",
    "as_plan",
    "as_plan_or_run",
    "as_run",
    "find_tswap_map",
    "format_mapf_vis",
    "instance_from_dict",
    "instance_to_dict",
    "load_instance",
    "load_json",
    "load_movingai",
    "load_plan",
    "load_run",
    "load_tswap",
    "plan_from_compact",
    "plan_from_dict",
    "plan_to_compact",
    "plan_to_dict",
    "read_map",
    "read_mapf_vis",
    "read_scen",
    "read_tswap_instance",
    "save_instance",
    "save_plan",
    "write_map",
    "write_mapf_vis",
]
