"""The visit-count bound's static flow: OR-Tools' push-relabel against scipy's Dinic.

Design. ``gridform.optimal.bounds.static_flow`` solves one max flow on the grid's
static graph (each free cell split into in -> out of capacity ``L(v)``; module doc
of ``gridform/optimal/bounds.py``) per makespan tried. Until issue 26 it ran on
:func:`scipy.sparse.csgraph.maximum_flow` (``method="dinic"``); it runs on OR-Tools'
``SimpleMaxFlow`` now. This script builds the same network for a seeded random
instance (``large_instances.layout_on_map``) at a makespan ``T`` and times both
solvers on it through ``static_flow`` itself, one after the other in one process:
the value alone (OR-Tools, what every makespan test runs) and the flow on the edges
by scipy's Dinic (what ``route_mask`` reads, the edges included), checking that the
values agree (a max flow's value is unique; the flows themselves may differ, which
is why the routes are read from one solver only).

Run (not part of ``make test``)::

    python benchmarks/bench_static_flow.py --map random-1024-1024-20 -N 100000 -T 16
    python benchmarks/bench_static_flow.py --map Paris_1_256 -N 10000 -T 34
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from large_instances import layout_on_map, load_large_map


def main() -> None:
    from gridform.graph import free_graph
    from gridform.optimal.bounds import holds, static_flow
    from gridform.optimal.network import cell_distances

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", default="Paris_1_256")
    p.add_argument("-N", "--agents", type=int, default=10_000)
    p.add_argument("-T", "--makespan", type=int, required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--layout", default="random")
    p.add_argument("--rule", action="store_true", help="the paper's rule's capacities")
    args = p.parse_args()
    blocked = load_large_map(args.map)
    start, target = layout_on_map(blocked, args.agents, args.seed, args.layout)
    g = free_graph(~blocked)
    s = g.node[tuple(start.T)].astype(np.int64)
    tg = g.node[tuple(target.T)].astype(np.int64)
    span = cell_distances(g, s) + cell_distances(g, tg)
    following = not args.rule
    hold = holds(g, s, tg) if args.rule else np.ones(len(g.cells))
    t0 = time.perf_counter()
    ours, _ = static_flow(g, s, tg, span, args.makespan, following, edges=False, hold=hold)
    t1 = time.perf_counter()
    theirs, _ = static_flow(g, s, tg, span, args.makespan, following, hold=hold)
    t2 = time.perf_counter()
    assert ours == theirs, (ours, theirs)
    print("| map | N | seed | T | semantics | cells | flow | OR-Tools s | scipy Dinic s |")
    print("|---|---:|---:|---:|---|---:|---:|---:|---:|")
    print(f"| {args.map} | {args.agents} | {args.seed} | {args.makespan} | "
          f"{'rule' if args.rule else 'following'} | {len(g.cells)} | {ours} | "
          f"{t1 - t0:.1f} | {t2 - t1:.1f} |")  # fmt: skip


if __name__ == "__main__":
    main()
