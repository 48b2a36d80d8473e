"""The memory estimate of ``gridform.limits`` beside the measured peak (issue 12).

Design. Each case runs ``plan_transition(..., method="pipeline")`` in a fresh
Python process (this script called with ``--case``) and reports the growth of
its peak resident set (``ru_maxrss`` after the plan minus before, so the imports
are not counted) next to :func:`gridform.limits.transition_memory` for the same
sizes, as ``plan_transition`` computes it. The ratio estimate / measured should
stay above 1 (the estimate refuses only jobs that would not fit) and within a
small factor (it does not refuse jobs that would).

Cases: open grids (L1, the paper's (2N+1)-grid, V to line) and random maps with
10 % obstacles (BFS), agents placed at random.

Usage::

    python benchmarks/bench_memory.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

CASES = [
    ("open", 200, 0),
    ("open", 800, 0),
    ("open", 1600, 0),
    ("map", 100, 500),
    ("map", 1000, 500),
    ("map", 100, 1000),
]
QUICK = CASES[:2] + CASES[3:4]


def _case(kind: str, n: int, side: int) -> dict:
    import numpy as np

    from gridform.grid import named_formation
    from gridform.limits import transition_memory
    from gridform.transition import plan_transition

    if kind == "open":
        s, t, O = named_formation("v", n), named_formation("line", n), None
        shape = (2 * n + 1, 2 * n + 1)
    else:
        rng = np.random.default_rng(0)
        O = rng.random((side, side)) < 0.1
        free = np.argwhere(~O)
        idx = rng.choice(len(free), 2 * n, replace=False)
        s, t, shape = free[idx[:n]], free[idx[n:]], (side, side)
    both = np.concatenate([s, t])
    span = int((both.max(axis=0) - both.min(axis=0)).sum()) + 2
    estimate = transition_memory(shape, n, bfs=O is not None, span=span)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    plan_transition(s, t, O, shape=shape, method="pipeline")
    seconds = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    return {"estimate": estimate, "measured": (peak - before) * 1024, "seconds": seconds}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="three small cases only")
    p.add_argument("--case", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.case:
        kind, n, side = json.loads(args.case)
        print(json.dumps(_case(kind, n, side)))
        return
    print("| case | agents | grid | estimate MiB | measured MiB | ratio | plan s |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for kind, n, side in QUICK if args.quick else CASES:
        cmd = [sys.executable, __file__, "--case", json.dumps([kind, n, side])]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=600)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        grid = f"{2 * n + 1}x{2 * n + 1}" if kind == "open" else f"{side}x{side}"
        est, got = r["estimate"] / 2**20, r["measured"] / 2**20
        print(
            f"| {kind} | {n} | {grid} | {est:.0f} | {got:.0f} | {est / max(got, 1e-9):.1f} "
            f"| {r['seconds']:.2f} |"
        )


if __name__ == "__main__":
    main()
