"""Decentralized execution benchmark (issue 27): one controller per robot, faulty network.

Design. Block shifts (a block of robots moved 10 columns right: 10 = 2 x 5,
100 = 10 x 10 and 1000 = 20 x 50 robots), planned by
:func:`gridform.plan_transition` under the paper's rule (``following=False``) and
``following=True``, executed by
:func:`gridform.execution.execute_decentralized` with stalls (p = 0.1,
exponential, mean 1 move time) over networks with message loss 0, 10 % and 30 %
(lossy networks also delay every message by 0.05 + U[0, 0.1] move times, which
reorders them, and duplicate 5 %), with 0, 1 or 3 robots failing at random times
in the first half of the plan (seeded). Reported per row, over the seeds:
messages per move (all kinds: arrivals, pings, leases, heartbeats, barrier);
executed makespan / plan makespan (mean and worst); completion rate (status
``done``); re-plans; the least minimum separation (must be >= 1.000: the script
stops otherwise); every execution of <= 200 robots is also checked by
``gridform.validator.validate_execution``. 1000 robots: one seed, no failures
(the pure-Python event loop takes a minute a run).

Usage::

    .venv/bin/python benchmarks/bench_decentralized.py [--seeds K] [--quick]
        [--write docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import add_run_arguments, md_table, replace_section, start_run

from gridform import plan_transition
from gridform.execution import NetworkModel, delay_model, execute_decentralized
from gridform.validator import validate_execution

BLOCKS = {10: (2, 5), 100: (10, 10), 1000: (20, 50)}
LOSSES = (0.0, 0.1, 0.3)
FAILURES = (0, 1, 3)


def _plan(n: int, following: bool) -> Any:
    rows, cols = BLOCKS[n]
    start = np.array([(r, c) for r in range(rows) for c in range(cols)])
    shape = (rows + 4, cols + 14)
    a, b = start + np.array([2, 2]), start + np.array([2, 12])
    return plan_transition(a, b, shape=shape, following=following)


def _network(loss: float) -> NetworkModel:
    if loss == 0:
        return NetworkModel()
    return NetworkModel(loss=loss, delay=0.05, jitter=0.1, dup=0.05)


def _row(n: int, plan: Any, loss: float, fails: int, seeds: int) -> list[Any]:
    runs = []
    t0 = time.perf_counter()
    for seed in range(seeds):
        g = np.random.default_rng([seed, fails, n])
        who = g.choice(n, size=fails, replace=False)
        when = g.uniform(0.5, max(plan.metrics.makespan / 2, 1.0), size=fails)
        fail = {int(r): float(t) for r, t in zip(who, when)}
        dx = execute_decentralized(
            plan, delay_model(0.1), network=_network(loss), rng=seed, fail=fail
        )
        sep = dx.execution.metrics.min_separation
        if sep is not None and sep < 1 - 1e-9:
            raise SystemExit(f"n={n} loss={loss} fails={fails} seed={seed}: separation {sep}")
        if n <= 200:
            bad = validate_execution(dx.to_dict())
            if bad:
                raise SystemExit(f"n={n} loss={loss} fails={fails} seed={seed}: {bad[0]}")
        runs.append(dx)
    mean = statistics.fmean
    ratio = [d.execution.metrics.makespan / plan.metrics.makespan for d in runs]
    seps = [d.execution.metrics.min_separation for d in runs]
    known = [s for s in seps if s is not None]
    return [
        n,
        "following" if plan.following else "paper's rule",
        plan.metrics.makespan,
        f"{100 * loss:.0f} %",
        fails,
        len(runs),
        f"{mean(d.messages['sent'] / max(d.execution.precedence.n_moves, 1) for d in runs):.1f}",
        f"{mean(ratio):.2f}",
        f"{max(ratio):.2f}",
        f"{sum(d.status == 'done' for d in runs)}/{len(runs)}",
        f"{mean(d.replans for d in runs):.1f}",
        f"{min(known):.3f}" if known else "n/a",
        f"{(time.perf_counter() - t0) / len(runs):.1f}",
    ]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=3, help="seeds per row (default 3)")
    p.add_argument("--quick", action="store_true", help="10 and 100 robots only")
    add_run_arguments(p)
    args = p.parse_args(argv)
    run = start_run(args.warm_up)
    t0 = time.perf_counter()
    rows = []
    for n in (10, 100) if args.quick else (10, 100, 1000):
        for following in (False, True):
            plan = _plan(n, following)
            for loss in LOSSES if n < 1000 else (0.0, 0.3):
                for fails in FAILURES if n < 1000 else (0,):
                    seeds = args.seeds if n < 1000 else 1
                    rows.append(_row(n, plan, loss, fails, seeds))
                    print(" | ".join(map(str, rows[-1])), file=sys.stderr, flush=True)
    headers = [
        "robots",
        "semantics",
        "plan T",
        "loss",
        "failures",
        "runs",
        "messages/move",
        "makespan / T",
        "worst",
        "done",
        "re-plans",
        "min sep.",
        "s/run",
    ]
    text = "\n".join(
        [
            "## Decentralized execution (`benchmarks/bench_decentralized.py`)",
            "",
            *run.lines(time.perf_counter() - t0),
            "",
            "Block shifts (10 columns right) executed by "
            "`gridform.execution.execute_decentralized`, stalls p = 0.1; lossy networks "
            "also delay messages by 0.05 + U[0, 0.1] (reordering) and duplicate 5 %. "
            "*messages/move*: every message sent (arrivals, pings, leases, heartbeats, "
            "barrier) per move of the plan, mean over the runs; *makespan / T*: executed "
            "makespan over the plan's, mean and worst; *done*: runs that reached the "
            "formation (failed robots' cells included); *min sep.*: least over the runs "
            "(exact, continuous time); *s/run*: wall time of one run (one thread).",
            "",
            md_table(headers, rows),
        ]
    )
    print(text)
    if args.write:
        replace_section(args.write, "bench_decentralized", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
