"""``gridform export RUN_OR_EXEC.json``: metric trajectories as CSV / JSON / MCAP.

An execution file (``gridform/execution@1``) is exported as it is; a plan or a
run is first executed without delays. The robots' motions are laid on a world
frame (``--cell-size``, ``--origin``, ``--heading``; REP-103) and timed within
``--max-speed`` / ``--max-accel`` (:func:`gridform.execution.metric.metric_trajectories`).
``--mcap`` needs the optional extra ``gridform[mcap]``. Exit 0, 2 bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from .._decode import check_input_file
from ..exceptions import InvalidInputError
from ..execution import execute
from ..execution.mcap import write_mcap
from ..execution.metric import WorldFrame, metric_trajectories
from ..formats import EXECUTION_V1
from ..io import as_execution, as_plan_or_run, load_json
from ..io.outputs import check_outputs
from ._exit import EXIT_OK

__all__ = ["register"]


def register(sub: Any) -> None:
    p = sub.add_parser(
        "export",
        help="export a run or execution as metric trajectories (CSV, JSON, MCAP)",
        description=(
            "Export the robots' motions of an execution (gridform/execution@1), or of a plan "
            "or run executed without delays, as world-frame trajectories (t, x, y, yaw; "
            "REP-103: x forward, y left, yaw counter-clockwise) within speed and "
            "acceleration limits: --csv, --json, and --mcap (ROS 2 messages; needs "
            "gridform[mcap])."
        ),
    )
    p.add_argument("file", metavar="RUN_OR_EXEC.json")
    p.add_argument("--mcap", help="write an MCAP file (geometry_msgs/PoseStamped, nav_msgs/Path)")
    p.add_argument("--csv", help="write robot,t,x,y,yaw rows")
    p.add_argument("--json", help="write gridform/trajectories@1 JSON")
    p.add_argument("--cell-size", type=float, default=1.0, help="metres per cell (default 1)")
    p.add_argument(
        "--origin",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("X", "Y"),
        help="world x, y of cell (0, 0) in metres (default 0 0)",
    )
    p.add_argument(
        "--heading",
        type=float,
        default=0.0,
        help="yaw of the grid's column axis, degrees counter-clockwise (default 0)",
    )
    p.add_argument("--max-speed", type=float, default=0.5, help="m/s (default 0.5)")
    p.add_argument("--max-accel", type=float, default=0.5, help="m/s^2 (default 0.5)")
    p.add_argument("--dt", type=float, default=0.1, help="sampling period, s (default 0.1)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def _samples(path: str) -> list[np.ndarray]:
    """The robots' samples of an execution file (checked as ``gridform validate`` checks
    it: :func:`~gridform.io.as_execution`), or of a plan or run file executed
    without delays."""
    p = check_input_file(path)
    doc = load_json(p)
    if isinstance(doc, dict) and doc.get("format") == EXECUTION_V1:
        robots = as_execution(doc, name=str(p))["robots"]
        return [np.asarray(r["samples"], dtype=np.float64).reshape(-1, 3) for r in robots]
    ex = execute(as_plan_or_run(doc, name=str(p)), separation=False)
    return [ex.samples(i) for i in range(ex.n_robots)]


def run(args: argparse.Namespace) -> int:
    outs = [(args.mcap, "--mcap"), (args.csv, "--csv"), (args.json, "--json")]
    if not any(p for p, _ in outs):
        raise InvalidInputError("give at least one of --mcap, --csv, --json")
    suffixes = {"--mcap": (".mcap",), "--csv": (".csv",), "--json": (".json",)}
    check_outputs(
        [(opt, path, suffixes[opt]) for path, opt in outs], inputs=[args.file], force=args.force
    )
    frame = WorldFrame(args.cell_size, tuple(args.origin), math.radians(args.heading))
    traj = metric_trajectories(
        _samples(args.file), frame, max_speed=args.max_speed, max_accel=args.max_accel, dt=args.dt
    )
    if args.csv:
        traj.write_csv(args.csv, overwrite=args.force)
    if args.json:
        traj.write_json(args.json, overwrite=args.force)
    if args.mcap:
        write_mcap(traj, args.mcap, overwrite=args.force)
    if not args.quiet:
        end = max(float(r[-1, 0]) for r in traj.robots)
        print(
            f"robots {len(traj.robots)}  duration {end:.2f} s  "
            f"(time scale {traj.time_scale:.3f} s per move time)"
        )
        for path, _ in outs:
            if path:
                print(f"wrote {path}", file=sys.stderr)
    return EXIT_OK
