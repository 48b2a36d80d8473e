"""``gridform verify``: a random verification campaign (:func:`gridform.verify.run_campaign`).

Design. The options map one to one onto :class:`gridform.verify.CampaignConfig`;
ranges are parsed by :func:`gridform.verify.parse_range` (``5..50``, ``0..0.3``;
a bad one is an :class:`~gridform.exceptions.InvalidInputError` naming the
option, which :func:`gridform.cli.main` turns into exit 2). The summary goes to
stdout, the tqdm progress bar to stderr (only on a terminal and without
``--quiet``), the report to ``--out`` as JSON (``NaN`` written as ``null``; an existing file is
kept unless ``--force``, and the folder is checked before the campaign), and
each failing instance to ``--failures DIR`` (default ``verify-failures/`` next
to ``--out``, else in the current directory) as a ``gridform/instance@1`` file
that ``gridform transition FILE.json`` replays. Exit 0 when no trial failed,
1 otherwise; with ``--time-limit`` the report covers the trials finished by then
(exit 4 when none did). ``--workers -1`` means every core, as for ``transition``
and ``solve``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from .._checks import as_int, as_optional_int, as_time_limit, as_workers
from ..exceptions import InvalidInputError
from ..io.outputs import check_output_folder, check_outputs, write_text_atomic
from ._exit import EXIT_INVALID, EXIT_OK
from ._options import add_memory_option

__all__ = ["register"]


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``verify`` subcommand to ``subparsers``."""
    p = subparsers.add_parser(
        "verify",
        help="plan and validate many random transitions (a verification campaign)",
        description=(
            "Generate random transition instances reproducibly (trial i from "
            "numpy.random.default_rng([SEED, i])), plan each with the chosen policy, "
            "check each plan with the independent validator, and report counts, "
            "makespan ratios to the lower bounds and timings. Failing instances are "
            "saved as gridform/instance@1 files. Exit 0 no failure, 1 failures, 2 bad input."
        ),
    )
    p.add_argument("--trials", type=int, default=1000, metavar="T", help="number of trials")
    p.add_argument(
        "--agents", default="5..50", metavar="LO..HI", help="range of agent counts (5..50)"
    )
    p.add_argument(
        "--obstacles", default="0..0.3", metavar="LO..HI", help="obstacle density range (0..0.3)"
    )
    p.add_argument("--policy", choices=("safe", "paper"), default="safe")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="campaign seed")
    p.add_argument(
        "--workers", type=int, default=None, metavar="K",
        help="local processes (default and -1: all cores; 1 = in this process); Dask "
        "LocalCluster size",
    )  # fmt: skip
    p.add_argument(
        "--dask", default=None, metavar="ADDRESS|local",
        help="run on Dask: 'local' starts a loopback LocalCluster, tcp://host:port joins one "
        "(needs gridform[dask])",
    )  # fmt: skip
    p.add_argument("--out", default=None, metavar="FILE", help="write the report as JSON")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument(
        "--failures", default=None, metavar="DIR",
        help="where failing instances go (default: verify-failures/ next to --out, or in cwd)",
    )  # fmt: skip
    p.add_argument(
        "--following", action="store_true", help="standard MAPF semantics (following allowed)"
    )
    p.add_argument("--chunk-size", type=int, default=None, metavar="C", help="trials per task")
    p.add_argument(
        "--time-limit", dest="time_limit", type=float, default=None, metavar="S",
        help="seconds for the whole campaign: no trial starts after it and the report "
        "covers the trials that finished (exit 4 if none did)",
    )  # fmt: skip
    add_memory_option(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def _nan_to_none(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_nan_to_none(v) for v in obj]
    return obj


def run(args: argparse.Namespace) -> int:
    """Run ``gridform verify``; return the exit code."""
    # imported here: building the parser for another command need not load the campaign code
    from ..verify import CampaignConfig, parse_range, run_campaign

    agents = parse_range(args.agents, name="--agents", kind=int)
    obstacles = parse_range(args.obstacles, name="--obstacles", kind=float)
    as_int(args.trials, "--trials", minimum=0)
    if agents[0] < 1:
        raise InvalidInputError(f"--agents must be >= 1, got {args.agents!r}")
    if obstacles[0] < 0 or obstacles[1] >= 1:
        raise InvalidInputError(f"--obstacles must lie in [0, 1), got {args.obstacles!r}")
    workers = None if args.workers is None else as_workers(args.workers, "--workers")
    as_optional_int(args.chunk_size, "--chunk-size", minimum=1)
    as_int(args.seed, "--seed", minimum=0)
    as_time_limit(args.time_limit, "--time-limit")
    out = Path(args.out) if args.out else None
    if args.failures is not None:
        failures = Path(args.failures)
    else:
        failures = (out.parent if out is not None else Path.cwd()) / "verify-failures"
    # before the campaign: a missing folder must not cost the whole run
    check_outputs([("--out", out, ())], force=args.force)
    check_output_folder(failures, (), option="--failures")
    config = CampaignConfig(
        trials=args.trials,
        agents=agents,
        obstacles=obstacles,
        policy=args.policy,
        seed=args.seed,
        workers=workers,
        dask=args.dask,
        failures_dir=str(failures),
        chunk_size=args.chunk_size,
        following=args.following,
        progress=not args.quiet and sys.stderr.isatty(),
        time_limit=args.time_limit,
    )
    report = run_campaign(config)
    print(report.summary())
    if out is not None:
        text = json.dumps(_nan_to_none(report.to_dict()), indent=2, allow_nan=False)
        write_text_atomic(out, text + "\n", overwrite=args.force)
        print(f"report written to {out}")
    if report.failures:
        print(f"{report.n_failures} failing instance(s) saved under {failures}/")
        return EXIT_INVALID
    return EXIT_OK
