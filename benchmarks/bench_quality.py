"""How far from the optimum are the transitions, per method (issue 11).

Cases (all seeded):

* **shapes** — the 42 ordered pairs of the named shapes (``gridform.grid.FORMATION_NAMES``)
  for each N of ``--sizes`` on the free ``(2N+1)``-grid and with 10 % random
  obstacles (start and target cells kept free, one connected region), both
  semantics;
* **random** — random start and target sets (``_common.random_instance``, 10 %
  obstacles), N from ``--random-sizes``, three seeds, both semantics;
* **blocks** — formation-like MAPF: a compact block of N agents (the N free cells
  nearest a point) moved to the block of N free cells nearest a far point, and the
  same block turned into a line (the N free cells of the bottom rows, filled row by
  row: a line one or a few rows thick), on ``random-32-32-20`` and ``room-64-64-8``
  (from ``../shared/benchmarks``), both semantics.

Each case is planned with ``method="pipeline"``, ``"auto"`` and ``"optimal"``
(``--limit`` seconds); the optimum or the best proven lower bound is the largest
``lb_makespan`` any method proved. Cases run in ``--jobs`` processes.

Writes the sections ``quality`` of ``--write`` and the picture ``--png`` (the shape
changes; ``--groups`` runs only some groups, e.g. ``--groups blocks``, and then
writes the tables of those groups alone).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import SHARED, add_run_arguments, emit, md_table, random_instance, start_run

METHODS = ("pipeline", "auto", "optimal")
GROUPS = ("shapes", "random", "blocks")


def _shape_obstacles(s, t, side, rng, density=0.1):
    from scipy import ndimage

    for _ in range(50):
        blocked = rng.random((side, side)) < density
        blocked[s[:, 0], s[:, 1]] = False
        blocked[t[:, 0], t[:, 1]] = False
        labels, _ = ndimage.label(~blocked)
        lab = labels[s[0, 0], s[0, 1]]
        if (labels[s[:, 0], s[:, 1]] == lab).all() and (labels[t[:, 0], t[:, 1]] == lab).all():
            return blocked | (labels != lab)
    raise RuntimeError("no connected obstacle draw")


def _block(free, center, n):
    """The n free cells nearest ``center`` (BFS order, ties by cell)."""
    from gridform.graph import bfs_distance_field

    d = bfs_distance_field(free, center)
    cells = np.argwhere(np.isfinite(d))
    order = np.lexsort((cells[:, 1], cells[:, 0], d[cells[:, 0], cells[:, 1]]))
    return cells[order[:n]].astype(np.int64)


def _bottom_line(free, n):
    """The n free cells of the bottom rows, row by row from the bottom, left to right."""
    cells = np.argwhere(free)
    order = np.lexsort((cells[:, 1], -cells[:, 0]))
    return cells[order[:n]].astype(np.int64)


def cases(args) -> list[dict]:
    from gridform.grid import FORMATION_NAMES, named_formation
    from gridform.io import read_map

    out = []
    for n in args.sizes if "shapes" in args.groups else ():
        side = 2 * n + 1
        for k, (a, b) in enumerate(itertools.permutations(FORMATION_NAMES, 2)):
            s, t = named_formation(a, n), named_formation(b, n)
            for grid in ("free", "obst10"):
                blocked = np.zeros((side, side), bool)
                if grid == "obst10":
                    blocked = _shape_obstacles(s, t, side, np.random.default_rng([n, k]))
                for f in (False, True):
                    out.append(dict(group="shapes", name=f"{a}->{b}", n=n, grid=grid,
                                    following=f, s=s, t=t, blocked=blocked))  # fmt: skip
    for n in args.random_sizes if "random" in args.groups else ():
        for seed in range(3):
            blocked, s, t = random_instance(n, 0.1, np.random.default_rng([7, n, seed]))
            for f in (False, True):
                out.append(dict(group="random", name=f"seed {seed}", n=n, grid="obst10",
                                following=f, s=s, t=t, blocked=blocked))  # fmt: skip
    maps = SHARED / "movingai" / "maps"
    for mapname in args.maps if "blocks" in args.groups else ():
        path = maps / f"{mapname}.map"
        if not path.exists():
            print(f"skipping blocks on {mapname}: {path} not found", file=sys.stderr)
            continue
        blocked = read_map(path)
        from scipy import ndimage

        labels, _ = ndimage.label(~blocked)
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        blocked = labels != int(sizes.argmax())
        R, C = blocked.shape
        for n in args.block_sizes:
            free = ~blocked
            # a block near the top-left moved to the bottom-right
            cells = np.argwhere(free)
            a = cells[np.argmin(cells.sum(axis=1))]
            b = cells[np.argmax(cells.sum(axis=1))]
            s = _block(free, a, n)
            for kind, t in (("block", _block(free, b, n)), ("line", _bottom_line(free, n))):
                if len(s) < n or len(t) < n or {tuple(c) for c in s} & {tuple(c) for c in t}:
                    continue
                name = mapname if kind == "block" else f"{mapname}, block -> line"
                for f in (False, True):
                    out.append(dict(group="blocks", name=name, n=n, grid=f"{R}x{C}",
                                    following=f, s=s, t=t, blocked=blocked))  # fmt: skip
    return out


def run_case(job) -> dict:
    from gridform import plan_transition
    from gridform.validator import validate

    case, limit, methods = job
    row = {k: v for k, v in case.items() if k not in ("s", "t", "blocked")}
    lb = 0
    for method in methods:
        t0 = time.perf_counter()
        kw = {"time_limit": limit} if method == "optimal" else {}
        plan = plan_transition(
            case["s"], case["t"], case["blocked"], following=case["following"],
            method=method, **kw,
        )  # fmt: skip
        wall = time.perf_counter() - t0
        assert validate(plan) == [], (case["name"], method)
        m = plan.metrics
        row[method] = dict(makespan=m.makespan, soc=m.sum_of_costs, time=wall,
                           optimal=m.optimal, soc_optimal=m.soc_optimal, lb=m.lb_makespan,
                           t_exact=m.t_exact)  # fmt: skip
        lb = max(lb, m.lb_makespan)
    row["bound"] = lb
    row["proven"] = any(row[m]["optimal"] for m in methods)
    return row


def _ratio(row, method):
    return row[method]["makespan"] / row["bound"] if row["bound"] else 1.0


def summarise(rows) -> str:
    parts = []
    shapes = [r for r in rows if r["group"] == "shapes"]
    if shapes:
        head = ["N", "grid", "following", "pairs", "pipeline mean / max", "auto mean / max",
                "auto at optimum", "auto max s", "optimal mean / max", "optimal proven",
                "optimal max s", "SoC proven (optimal)"]  # fmt: skip
        body = []
        keys = sorted({(r["n"], r["grid"], r["following"]) for r in shapes})
        for n, grid, f in keys:
            rs = [r for r in shapes if (r["n"], r["grid"], r["following"]) == (n, grid, f)]
            body.append(_line([n, grid, f], rs))
        parts += ["Shape changes: makespan / (proven optimum or best lower bound).", "",
                  md_table(head, body), ""]  # fmt: skip
    for group, title in (("random", "Random transitions"), ("blocks", "Formation-like MAPF")):
        rs = [r for r in rows if r["group"] == group]
        if not rs:
            continue
        ms = [m for m in METHODS if m in rs[0]]
        head = ["case", "N", "grid", "following", *ms, "bound", "proven",
                *(f"{m} s" for m in ms)]  # fmt: skip
        body = [
            [r["name"], r["n"], r["grid"], r["following"]]
            + [r[m]["makespan"] for m in ms]
            + [r["bound"], "yes" if r["proven"] else "no"]
            + [f"{r[m]['time']:.2f}" for m in ms]
            for r in rs
        ]
        parts += [f"{title}: makespans.", "", md_table(head, body), ""]
    return "\n".join(parts)


def _line(key, rs) -> list:
    def mm(method):
        x = [_ratio(r, method) for r in rs]
        return f"{np.mean(x):.3f} / {max(x):.2f}"

    at_opt = sum(r["auto"]["optimal"] for r in rs)
    proven = sum(r["optimal"]["optimal"] for r in rs)
    soc = sum(r["optimal"]["soc_optimal"] for r in rs)
    return [
        *key, len(rs), mm("pipeline"), mm("auto"), f"{at_opt}/{len(rs)}",
        f"{max(r['auto']['time'] for r in rs):.2f}", mm("optimal"), f"{proven}/{len(rs)}",
        f"{max(r['optimal']['time'] for r in rs):.1f}", f"{soc}/{len(rs)}",
    ]  # fmt: skip


def proof_table(rows) -> str:
    """At which N and grid the optimal method proves the makespan within 1 / 10 / 60 s."""
    head = ["N", "grid side", "obstacles", "cases", "proven <= 1 s", "<= 10 s", "<= 60 s"]
    body = []
    shapes = [r for r in rows if r["group"] == "shapes"]
    for n, grid in sorted({(r["n"], r["grid"]) for r in shapes}):
        rs = [r for r in shapes if (r["n"], r["grid"]) == (n, grid)]
        ok = [r["optimal"]["optimal"] for r in rs]
        ts = [r["optimal"]["time"] for r in rs]
        cnt = [sum(o and t <= lim for o, t in zip(ok, ts)) for lim in (1, 10, 60)]
        body.append([n, 2 * n + 1, grid, len(rs), *(f"{c}/{len(rs)}" for c in cnt)])
    return md_table(head, body)


def picture(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shapes = [r for r in rows if r["group"] == "shapes"]
    ns = sorted({r["n"] for r in shapes})
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, f in zip(axes, (False, True)):
        for j, (method, colour) in enumerate((("pipeline", "tab:red"), ("auto", "tab:blue"))):
            data = [[_ratio(r, method) for r in shapes if r["n"] == n and r["following"] == f]
                    for n in ns]  # fmt: skip
            pos = np.arange(len(ns)) + (j - 0.5) * 0.35
            bp = ax.boxplot(data, positions=pos, widths=0.3, patch_artist=True)
            for patch in bp["boxes"]:
                patch.set_facecolor(colour)
                patch.set_alpha(0.5)
            ax.plot([], [], color=colour, lw=6, alpha=0.5, label=method)
        ax.set_xticks(np.arange(len(ns)), [str(n) for n in ns])
        ax.set_xlabel("N (agents)")
        ax.set_title("following=True" if f else "paper's rule (following=False)")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.legend(loc="upper left")
    axes[0].set_ylabel("makespan / proven optimum (or bound)")
    fig.suptitle("42 shape changes x {free, 10 % obstacles} per N")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[5, 8, 12, 20, 30])
    p.add_argument("--random-sizes", type=int, nargs="*", default=[5, 10, 20, 30, 50])
    p.add_argument("--block-sizes", type=int, nargs="*", default=[64, 144, 256, 400])
    p.add_argument("--groups", nargs="+", choices=GROUPS, default=list(GROUPS),
                   help="the case groups to run (default: all)")  # fmt: skip
    p.add_argument("--maps", nargs="+", default=["random-32-32-20", "room-64-64-8"],
                   help="the MovingAI maps of the blocks (from ../shared)")  # fmt: skip
    p.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    p.add_argument("--limit", type=float, default=60.0, help="time limit of method='optimal'")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--png", default="docs/quality_ratios.png")
    add_run_arguments(p)
    args = p.parse_args()
    if "shapes" in args.groups and set(args.methods) != set(METHODS):
        p.error("the shape changes need all three --methods (their table compares them)")
    header = start_run(args.warm_up)
    t0 = time.perf_counter()
    jobs = [(c, args.limit, tuple(args.methods)) for c in cases(args)]
    with Pool(args.jobs) as pool:
        rows = []
        for k, row in enumerate(pool.imap(run_case, jobs)):
            rows.append(row)
            print(f"{k + 1}/{len(jobs)} {row['group']} {row['name']} N={row['n']} "
                  f"{row['grid']} f={row['following']}: "
                  + " ".join(f"{m} {row[m]['makespan']} ({row[m]['time']:.2f}s)"
                             for m in args.methods)
                  + f" bound {row['bound']}", file=sys.stderr, flush=True)  # fmt: skip
    total = time.perf_counter() - t0
    if args.png and any(r["group"] == "shapes" for r in rows):
        picture(rows, Path(args.png))
    # a run of some groups only has a section of its own (the full run's stays)
    section, title = "quality", "### Exact transitions (`bench_quality.py`)"
    other = args.maps != p.get_default("maps") or set(args.methods) != set(METHODS)
    if set(args.groups) != set(GROUPS) or other:
        what = " and ".join(args.groups) + (" on other maps" if other else "")
        section = "quality_" + "_".join(args.groups) + ("_other" if other else "")
        title = f"### Exact transitions, {what} (`bench_quality.py`)"
    lines = [title, "", *header.lines(total), "", summarise(rows)]
    if any(r["group"] == "shapes" for r in rows):
        lines += ["Where `method='optimal'` proves the makespan (time per case, "
                  f"{args.jobs} cases at a time):", "", proof_table(rows), "",
                  f"![ratios]({Path(args.png).name})" if args.png else ""]  # fmt: skip
    emit("\n".join(lines), args.write, section)


if __name__ == "__main__":
    main()
