"""3-D targets of issue 25: small shape changes at the proven optimum, 10,000 drones in 64^3.

Usage::

    python benchmarks/bench_3d.py small            # N <= 20 shape changes, method="auto"
    python benchmarks/bench_3d.py named            # every pair of the named 3-D formations
    python benchmarks/bench_3d.py large [--agents 10000] [--side 64] [--voxels 0.1]
        [--method auto|pipeline] [--timeout S] [--seeds 0 1 2] [--following]

``small``: shape changes of 8 to 20 drones (``SHAPES``: a slab on the floor, layer
0, to a vertical wall; a wall to a column; a slab to a cube-like block; a column to
a slab) on an open ``(N+1) x (2N+1) x (2N+1)`` grid (the column needs ``N`` layers);
each planned with the default ``method="auto"`` and validated. ``named``: every
ordered pair of the seven 3-D shapes of :data:`gridform.volume.VOLUME_NAMES`
(``cube`` ... ``ring``) for N = 8, 12, 16, 20 on the default grid ``(2N+1)^3``,
``method="auto"``, the paper's rule; one row per N (how many end at their proven
bound, the median and slowest time), each plan validated. ``large``: ``N``
drones from a block filling the lowest layers (C order) to a block filling the
highest ones, in a ``side^3`` volume, free or with a fraction ``--voxels`` of the
other cells blocked (uniform, ``--seeds``, default 0; cells of the two blocks kept
free; without voxels each seed is a repeat of the same run),
``--method`` (default ``auto``), the paper's rule or ``--following``; each run in a fresh
process, whose peak resident memory (``ru_maxrss``) is reported.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

from gridform import plan_transition
from gridform.validator import validate


def slab(n: int, layer: int, side: int) -> np.ndarray:
    """``n`` cells of a near-square slab on ``layer``, centred in a ``side`` x ``side`` layer."""
    w = int(np.ceil(np.sqrt(n)))
    o = (side - w) // 2
    return np.array([[layer, o + k // w, o + k % w] for k in range(n)])


def wall(n: int, side: int) -> np.ndarray:
    """A vertical wall: rows = layers, along the middle row."""
    w = int(np.ceil(np.sqrt(n)))
    o = (side - w) // 2
    return np.array([[k // w, side // 2, o + k % w] for k in range(n)])


def column(n: int, side: int) -> np.ndarray:
    return np.array([[k, side // 2, side // 2] for k in range(n)])


def block(n: int, side: int) -> np.ndarray:
    w = int(np.ceil(n ** (1 / 3)))
    o = (side - w) // 2
    return np.array([[k // (w * w), o + (k // w) % w, o + k % w] for k in range(n)])


SHAPES = {
    "slab->wall": (slab, wall),
    "wall->column": (wall, column),
    "slab->block": (slab, block),
    "column->slab": (column, slab),
}


def small() -> None:
    print("| N | change | grid | makespan | lower bound | optimal | time |")
    print("|---|---|---|---|---|---|---|")
    for n in (8, 12, 16, 20):
        side = 2 * n + 1
        shape = (n + 1, side, side)  # the column needs n layers
        for name, (a, b) in SHAPES.items():
            s = a(n, 0, side) if a is slab else a(n, side)
            t = b(n, 0, side) if b is slab else b(n, side)
            t0 = time.perf_counter()
            plan = plan_transition(s, t, shape=shape)
            dt = time.perf_counter() - t0
            assert validate(plan) == [] and plan.done
            m = plan.metrics
            grid = "x".join(map(str, shape))
            print(f"| {n} | {name} | {grid} | {m.makespan} | {m.lb_makespan} | {m.optimal} | "
                  f"{dt:.2f} s |", flush=True)  # fmt: skip


def named() -> None:
    from gridform.volume import VOLUME_NAMES, named_formation_3d

    shapes = [v for v in VOLUME_NAMES if not v.startswith("flat-")]
    print("| N | changes | at the proven optimum | median time | slowest (change) |")
    print("|---|---:|---:|---:|---|")
    for n in (8, 12, 16, 20):
        times, optimal = [], 0
        for a in shapes:
            for b in shapes:
                if a == b:
                    continue
                t0 = time.perf_counter()
                side = (2 * n + 1,) * 3
                s, t = named_formation_3d(a, n, side), named_formation_3d(b, n, side)
                plan = plan_transition(s, t, shape=side)
                times.append((time.perf_counter() - t0, f"{a}->{b}"))
                assert validate(plan) == [] and plan.done
                optimal += bool(plan.metrics.optimal)
        worst = max(times)
        med = float(np.median([t for t, _ in times]))
        print(f"| {n} | {len(times)} | {optimal} | {med:.2f} s | {worst[0]:.2f} s "
              f"({worst[1]}) |", flush=True)  # fmt: skip


def large_one(
    n: int, side: int, voxels: float, method: str = "auto", seed: int = 0, following: bool = False
) -> dict:
    shape = (side, side, side)
    cells = np.argwhere(np.ones(shape, dtype=bool))
    s, t = cells[:n], cells[-n:]
    O = np.zeros(shape, dtype=bool)
    if voxels:
        rng = np.random.default_rng(seed)
        O = rng.random(shape) < voxels
        O[tuple(s.T)] = O[tuple(t.T)] = False
    t0 = time.perf_counter()
    plan = plan_transition(s, t, O, shape=shape, method=method, following=following)
    dt = time.perf_counter() - t0
    ok = plan.done and validate(plan) == []
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB -> GiB
    m = plan.metrics
    return {"n": n, "side": side, "voxels": voxels, "time": dt, "rss_gib": rss, "valid": ok,
            "makespan": m.makespan, "lb": m.lb_makespan, "method": m.method, "seed": seed,
            "t_assign": m.t_assign, "t_paths": m.t_paths, "following": following}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["small", "named", "large", "one"])
    ap.add_argument("--agents", type=int, default=10000)
    ap.add_argument("--side", type=int, default=64)
    ap.add_argument("--voxels", type=float, default=None)
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--method", default="auto", choices=["auto", "pipeline", "optimal"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--following", action="store_true", help="standard MAPF semantics")
    args = ap.parse_args()
    if args.what == "small":
        small()
    elif args.what == "named":
        named()
    elif args.what == "one":
        seed = args.seeds[0]
        row = large_one(
            args.agents, args.side, args.voxels or 0.0, args.method, seed, args.following
        )
        print(json.dumps(row))
    else:
        large(args)


def large(args: argparse.Namespace) -> None:
    rule = "following" if args.following else "rule"
    head = "| drones | volume | voxels | seed | method | time | peak RSS | makespan | LB | valid |"
    print(f"{head} semantics |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    runs = [(v, k) for v in ((0.0, 0.1) if args.voxels is None else (args.voxels,))
            for k in args.seeds]  # fmt: skip
    for vox, seed in runs:
        cmd = [sys.executable, __file__, "one", "--agents", str(args.agents), "--side",
               str(args.side), "--voxels", str(vox), "--method", args.method,
               "--seeds", str(seed)] + (["--following"] if args.following else [])  # fmt: skip
        row = f"| {args.agents} | {args.side}^3 | {vox:.0%} | {seed} | {args.method} |"
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f"{row} > {args.timeout:.0f} s (stopped) |||||", flush=True)
            continue
        if out.returncode != 0:
            print(f"{row} failed: {out.stderr.strip().splitlines()[-1]} |||||", flush=True)
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"{row} {r['time']:.1f} s | {r['rss_gib']:.2f} GiB | {r['makespan']} | {r['lb']} | "
              f"{r['valid']} | {rule} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
