"""Unlabeled-MAPF benchmark (issue 6): TSWAP instances and formation-like instances.

Design. Two families of instances:

* the TSWAP instances in ``shared/benchmarks/tswap-instances`` (random-32-32-20,
  random-64-64-20, den520d, lak303d, brc202d; 30 to 2000 agents), grouped by
  (map, agents); ``--instances K`` of each group (default 1), ``--groups`` filters;
  planned by :func:`gridform.mapf.solve_unlabeled` (BFS distances on the map);
* generated formation-like instances on an open grid -- a block to a block (opposite
  corners), a line to a square (``box``), a V to a wedge -- at 16, 64, 144 and 400
  agents, planned by :func:`gridform.transition.plan_transition` with L1 distances
  (equal to BFS distances on an open grid; the paper's setting).

* large generated instances (issue 14): random starts and goals on the largest
  free component of Paris_1_256, den520d and a generated warehouse
  (``benchmarks/large_instances.py``, seeded), ``--large-n`` agents (default
  1000, 2000, 5000 and 10,000), ``--large`` to run them; the min-sum bound there
  is the planner's own (the exact one needs the N x N matrix).

Each run also writes its plan (``save_plan``, ``gridform/plan@2``, the first write of
its process; *write s*, and in brackets the largest share of the planning time over
the group's instances, of the wall time and of the CPU time: a write of a millisecond
on a shared machine is mostly the other jobs' noise in wall time) and,
for the TSWAP and large instances, runs ``gridform solve --tswap-instance FILE
--out PLAN`` as a new process: *end-to-end s* is that process's wall time, from
its start to the plan written (import, reading, planning, validating, writing),
with its own peak RSS. ``--plot PNG`` draws time and memory against N (log-log)
for the large instances.

Each instance is planned with ``following=False`` (the paper's rule) and ``True``
(standard MAPF), policy ``safe``, each run in a fresh process (``--worker``) under a
time limit (``--time-limit``, default 30 s, the TSWAP paper's limit). A run *succeeds*
when it finishes within the limit, ``status == "done"`` and the trajectory passes
:func:`gridform.validator.validate_trajectory` (moves, collisions and obstacles
under the run's semantics, and the final cells are exactly the goal set). The full
:func:`gridform.validator.validate` (which also checks the plan's ``targets`` and
``paths`` bookkeeping) is reported separately. When a group times out, the larger
groups of the same map and semantics are skipped.

For ``following=True`` the minimum makespan (:func:`gridform.baselines.optimal_makespan`,
max flow on the time-expanded network) is computed when ``free cells x lower bound``
is at most ``--opt-size`` (default 200,000), in its own process and time limit.

Usage::

    python benchmarks/bench_mapf.py [--instances K] [--groups G1,G2] [--time-limit S]
                                    [--no-generated] [--large] [--large-n 5000,10000]
                                    [--plot docs/scaling.png] [--write docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import (
    SHARED,
    add_run_arguments,
    emit,
    md_table,
    run_worker,
    start_run,
    worker_output,
)

SECTION = "bench_mapf"
TSWAP_DIR = SHARED / "tswap-instances"
GENERATED = ("block-block", "line-square", "v-wedge")
GENERATED_N = (16, 64, 144, 400)
#: re-plans tried by the planner (``improve`` of :func:`gridform.transition.plan_transition`)
IMPROVE = 3
_NAME = re.compile(r"^(?P<map>.+)_(?P<n>\d+)agents_(?P<i>\d+)\.txt$")


# --------------------------------------------------------------------------- instances


def generated_instance(kind: str, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(blocked, starts, goals)`` of a formation-like instance on an open grid."""
    from gridform.grid import named_formation

    if kind == "block-block":
        side = math.ceil(math.sqrt(n))
        size = 2 * side + 4
        blk = np.array([(r, c) for r in range(side) for c in range(side)][:n], dtype=np.int64)
        starts = blk + 1
        goals = blk + side + 3
        return np.zeros((size, size), dtype=bool), starts, goals
    first, second = {"line-square": ("line", "box"), "v-wedge": ("v", "wedge")}[kind]
    shape = (n // 2 + 4, n + 4)
    return (
        np.zeros(shape, dtype=bool),
        named_formation(first, n, shape),
        named_formation(second, n, shape),
    )


def _load(spec: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if spec["family"] == "large":
        from large_instances import load_large_map, random_on_map

        blocked = load_large_map(spec["map"])
        return (blocked, *random_on_map(blocked, spec["n"], spec["seed"]))
    if spec["family"] == "tswap":
        from gridform.io import load_tswap

        inst = load_tswap(spec["path"])
        return inst.obstacles, inst.start, inst.target
    return generated_instance(spec["kind"], spec["n"])


# ------------------------------------------------------------------------------ workers


def _worker(payload: dict[str, Any]) -> None:
    from gridform.validator import validate, validate_trajectory

    blocked, starts, goals = _load(payload["spec"])
    following = bool(payload["following"])
    workers = int(payload.get("workers", 1))
    if payload["task"] == "opt":
        from gridform.baselines import optimal_makespan

        t0 = time.perf_counter()
        opt = optimal_makespan(starts, goals, blocked, following=following)
        worker_output({"opt": int(opt.makespan), "wall": time.perf_counter() - t0})
        return
    # the planner imports scipy on first use: import it before the clock starts (the
    # end-to-end column has the imports)
    import scipy.optimize
    import scipy.sparse.csgraph  # noqa: F401

    t0, c0 = time.perf_counter(), time.process_time()
    if payload["spec"]["family"] in ("tswap", "large"):
        from gridform.mapf import solve_unlabeled

        plan = solve_unlabeled(
            starts, goals, blocked, following=following, improve=IMPROVE, workers=workers
        )
    else:
        from gridform.transition import plan_transition

        plan = plan_transition(
            starts, goals, shape=blocked.shape, following=following, improve=IMPROVE,
            workers=workers,
        )  # fmt: skip
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    write_s, write_cpu, plan_bytes = _time_write(plan)
    # the exact min-sum bound, outside the timed part: on large maps the plan's own
    # bound comes from bounded searches and may be lower than this
    lb_soc = int(plan.metrics.lb_sum_of_costs)
    if payload["spec"]["family"] == "tswap":  # (large: N x N is what we avoid)
        from scipy.optimize import linear_sum_assignment

        from gridform.graph import bfs_cost_matrix

        full = bfs_cost_matrix(~blocked, starts, goals)
        r, c = linear_sum_assignment(full)
        lb_soc = int(full[r, c].sum())
    traj_bad = validate_trajectory(
        plan.trajectory,
        shape=blocked.shape,
        obstacles=blocked,
        start=starts,
        target=goals,
        following=following,
    )
    plan_bad = validate(plan)
    m = plan.metrics
    worker_output(
        {
            "status": plan.status,
            "wall": wall,
            "makespan": m.makespan,
            "sum_of_costs": m.sum_of_costs,
            "lb_makespan": m.lb_makespan,
            "lb_sum_of_costs": lb_soc,
            "plan_lb_sum_of_costs": m.lb_sum_of_costs,
            "repairs": m.repairs,
            "replans": m.replans,
            "completion_rounds": m.completion_rounds,
            "t_assign": m.t_assign,
            "t_paths": m.t_paths,
            "t_model": m.t_model,
            "t_engine": m.t_engine,
            "traj_violations": len(traj_bad),
            "plan_violations": len(plan_bad),
            "plan_violation_kinds": sorted({v.kind for v in plan_bad}),
            "free_cells": int((~blocked).sum()),
            "grid": list(blocked.shape),
            "write_s": write_s,
            "cpu": cpu,
            "write_cpu": write_cpu,
            "plan_bytes": plan_bytes,
            **_end_to_end(payload["spec"], following, workers),
        }
    )


def _time_write(plan: Any) -> tuple[float, float, int]:
    """Seconds to write the plan file (``save_plan``), wall and CPU, and its size in bytes."""
    import tempfile

    from gridform.io import save_plan

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "plan.json"
        t0, c0 = time.perf_counter(), time.process_time()
        save_plan(plan, path)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return wall, cpu, path.stat().st_size


def _end_to_end(spec: dict[str, Any], following: bool, workers: int) -> dict[str, Any]:
    """``gridform solve --tswap-instance FILE --out PLAN`` in a new process: wall time
    from its start to its exit (the plan written) and its peak RSS."""
    import subprocess
    import tempfile

    if spec["family"] not in ("tswap", "large"):
        return {}
    with tempfile.TemporaryDirectory() as tmp:
        if spec["family"] == "large":
            from large_instances import write_instance

            inst = write_instance(spec["map"], spec["n"], spec["seed"], Path(tmp))
        else:
            inst = Path(spec["path"])
        # the ``gridform`` command's main, then this process's own peak RSS (VmHWM;
        # getrusage of a child would count the parent's pages at fork)
        code = (
            "import sys; from gridform.cli import main; rc = main(sys.argv[1:]); "
            "print([l for l in open('/proc/self/status') if l.startswith('VmHWM')][0], "
            "file=sys.stderr); sys.exit(rc)"
        )
        cmd = [sys.executable, "-c", code, "solve", "--tswap-instance", str(inst)]
        cmd += ["--out", str(Path(tmp) / "plan.json"), "--quiet", "--workers", str(workers)]
        cmd += ["--following"] if following else []
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True)
        e2e = time.perf_counter() - t0
    if done.returncode != 0:
        return {"e2e_error": (done.stderr or done.stdout).strip()[-200:]}
    hwm = [ln for ln in done.stderr.splitlines() if ln.startswith("VmHWM")]
    rss = int(hwm[-1].split()[1]) / 1024.0 if hwm else None
    return {"e2e_s": e2e, "e2e_rss_mb": rss}


# ------------------------------------------------------------------------------- driver


def tswap_groups(k: int, filters: list[str]) -> list[tuple[str, int, list[dict[str, Any]]]]:
    groups: dict[tuple[str, int], list[tuple[int, Path]]] = {}
    for path in sorted(TSWAP_DIR.glob("*.txt")):
        m = _NAME.match(path.name)
        if m is None:
            continue
        key = (m["map"], int(m["n"]))
        groups.setdefault(key, []).append((int(m["i"]), path))
    out = []
    for (name, n), files in sorted(groups.items()):
        label = f"{name}_{n}agents"
        if filters and not any(f in label for f in filters):
            continue
        files.sort()
        specs = [{"family": "tswap", "path": str(p), "n": n} for _, p in files[:k]]
        out.append((name, n, specs))
    return out


def generated_groups(filters: list[str]) -> list[tuple[str, int, list[dict[str, Any]]]]:
    out = []
    for kind in GENERATED:
        for n in GENERATED_N:
            if filters and not any(f in f"{kind}_{n}agents" for f in filters):
                continue
            out.append((kind, n, [{"family": "generated", "kind": kind, "n": n}]))
    return out


def large_groups(
    ns: list[int], filters: list[str], seed: int = 0
) -> list[tuple[str, int, list[dict[str, Any]]]]:
    from large_instances import LARGE_MAPS

    out = []
    for name in LARGE_MAPS:
        for n in ns:
            if filters and not any(f in f"{name}_{n}agents" for f in filters):
                continue
            out.append((name, n, [{"family": "large", "map": name, "n": n, "seed": seed}]))
    return out


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def run_group(
    name: str,
    n: int,
    specs: list[dict[str, Any]],
    following: bool,
    args: argparse.Namespace,
) -> dict[str, Any]:
    runs = []
    for spec in specs:
        job = {"task": "plan", "spec": spec, "following": following, "workers": args.threads}
        r = run_worker(__file__, job, args.time_limit)
        if "error" not in r and following:
            if r["free_cells"] * max(r["lb_makespan"], 1) <= args.opt_size:
                o = run_worker(
                    __file__, {"task": "opt", "spec": spec, "following": True}, args.opt_time
                )
                r["opt"] = o.get("opt")
                r["opt_wall"] = o.get("wall")
                r["opt_error"] = o.get("error")
        runs.append(r)
        print(json.dumps({"group": name, "n": n, "following": following, **r}),
              file=sys.stderr, flush=True)  # fmt: skip
    ok = [
        r for r in runs if "error" not in r and r["status"] == "done" and r["traj_violations"] == 0
    ]
    done = [r for r in runs if "error" not in r]
    opt_ratios = [r["makespan"] / r["opt"] for r in ok if r.get("opt")]
    return {
        "group": name,
        "n": n,
        "following": following,
        "runs": len(runs),
        "solved": len(ok),
        "timeouts": sum(r.get("error") == "timeout" for r in runs),
        "errors": [r["error"] for r in runs if "error" in r and r["error"] != "timeout"],
        "grid": done[0]["grid"] if done else None,
        "wall": _median([r["wall"] for r in done]),
        "makespan": _median([r["makespan"] for r in ok]),
        "mk_lb": _median([r["makespan"] / max(r["lb_makespan"], 1) for r in ok]),
        "mk_opt": _median(opt_ratios),
        "mk_opt_max": max(opt_ratios, default=None),
        "n_opt": len(opt_ratios),
        "opt": _median([r["opt"] for r in ok if r.get("opt")]),
        "soc": _median([r["sum_of_costs"] for r in ok]),
        "soc_lb": _median([r["sum_of_costs"] / max(r["lb_sum_of_costs"], 1) for r in ok]),
        "repairs": _median([r["repairs"] for r in done]),
        "replans": _median([r["replans"] for r in done]),
        "plan_valid": sum(r["plan_violations"] == 0 for r in done),
        "rss": max((r["peak_rss_mb"] for r in done), default=None),
        "write": _median([r["write_s"] for r in done]),
        "write_share": max((r["write_s"] / max(r["wall"], 1e-9) for r in done), default=None),
        "write_cpu_share": max(
            (r["write_cpu"] / max(r["cpu"], 1e-9) for r in done if "cpu" in r), default=None
        ),
        "e2e": _median([r["e2e_s"] for r in done if "e2e_s" in r]),
        "e2e_rss": max((r["e2e_rss_mb"] or 0 for r in done if "e2e_rss_mb" in r), default=None),
        "e2e_errors": [r["e2e_error"] for r in done if "e2e_error" in r],
    }


def _not_run(name: str, n: int, following: bool, runs: int, budget: bool) -> dict[str, Any]:
    return {
        "group": name, "n": n, "following": following, "runs": runs, "solved": 0,
        "skipped": "not run (budget)" if budget else "skipped", "timeouts": 0,
        "errors": [], "grid": None, "wall": None, "makespan": None, "mk_lb": None,
        "mk_opt": None, "opt": None, "soc": None, "soc_lb": None, "repairs": None,
        "replans": None, "plan_valid": 0, "rss": None, "write": None, "write_share": None,
        "write_cpu_share": None,
        "e2e": None, "e2e_rss": None, "e2e_errors": [],
    }  # fmt: skip


def _row(g: dict[str, Any]) -> list[Any]:
    grid = f"{g['grid'][0]}x{g['grid'][1]}" if g["grid"] else "-"
    solved = f"{g['solved']}/{g['runs']}"
    if g.get("skipped"):
        solved = g["skipped"]
    elif g["timeouts"]:
        solved += f" ({g['timeouts']} timeout)"
    if g["errors"]:
        solved += f" (error: {g['errors'][0][:60]})"
    mk_opt = "-" if g["mk_opt"] is None else f"{g['mk_opt']:.2f} (opt {g['opt']:.0f})"
    if g.get("n_opt", 0) > 1:
        mk_opt += f", max {g['mk_opt_max']:.2f}"
    return [
        g["group"],
        g["n"],
        grid,
        "yes" if g["following"] else "no",
        solved,
        _fmt(g["wall"]),
        _fmt(g["makespan"], 0),
        _fmt(g["mk_lb"]),
        mk_opt,
        _fmt(g["soc"], 0),
        _fmt(g["soc_lb"]),
        _fmt(g["repairs"], 0),
        _fmt(g["replans"], 0),
        f"{g['plan_valid']}/{g['runs']}" if not g.get("skipped") else "-",
        _fmt(g["rss"], 0),
        _fmt(g["write"], 3) + _shares(g),
        ("error: " + g["e2e_errors"][0][:40]) if g["e2e_errors"] else _fmt(g["e2e"]),
        _fmt(g["e2e_rss"], 0),
    ]


def _shares(g: dict[str, Any]) -> str:
    """`` (wall%; CPU%)``: the largest write shares of the group, or nothing."""
    if g["write_share"] is None:
        return ""
    cpu = "" if g.get("write_cpu_share") is None else f"; {g['write_cpu_share']:.0%}"
    return f" ({g['write_share']:.0%}{cpu})"


HEADERS = [
    "group",
    "N",
    "grid",
    "following",
    "solved",
    "median s",
    "makespan",
    "mk/LB",
    "mk/opt",
    "SoC",
    "SoC/LB",
    "repairs",
    "re-plans",
    "plan valid",
    "peak RSS MiB",
    "write s (max share: wall; CPU)",
    "end-to-end s",
    "e2e RSS MiB",
]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--instances", type=int, default=1, metavar="K", help="per TSWAP group")
    p.add_argument("--groups", default="", help="comma-separated substrings of group names")
    p.add_argument("--time-limit", type=float, default=30.0, help="per run, seconds")
    p.add_argument("--opt-size", type=int, default=200_000, help="free cells x LB limit")
    p.add_argument("--opt-time", type=float, default=60.0, help="per optimum, seconds")
    p.add_argument(
        "--budget", type=float, default=None, help="stop starting groups after S seconds"
    )
    p.add_argument("--no-generated", action="store_true", help="TSWAP instances only")
    p.add_argument("--no-tswap", action="store_true", help="generated instances only")
    p.add_argument("--large", action="store_true", help="also the large random instances")
    p.add_argument(
        "--large-n", default="1000,2000,5000,10000", help="agents of the large instances"
    )
    p.add_argument("--plot", type=Path, default=None, help="PNG of time and memory against N")
    p.add_argument("--section", default=SECTION, help="the section of --write DOC to replace")
    p.add_argument(
        "--threads", type=int, default=1, metavar="W", help="the planner's workers (default 1)"
    )
    add_run_arguments(p)
    args = p.parse_args(argv)
    if args.worker:
        _worker(json.loads(args.worker))
        return 0
    run = start_run(args.warm_up)
    t0 = time.perf_counter()
    filters = [f for f in args.groups.split(",") if f]
    families = []
    if not args.no_generated:
        families.append(("Generated formation-like instances", generated_groups(filters)))
    if not args.no_tswap:
        if not TSWAP_DIR.is_dir():
            print(f"no TSWAP instances at {TSWAP_DIR}", file=sys.stderr)
            return 2
        families.append(("TSWAP instances", tswap_groups(args.instances, filters)))
    if args.large:
        ns = [int(v) for v in args.large_n.split(",") if v]
        title = "Large random instances (Paris_1_256, den520d, warehouse-large)"
        families.append((title, large_groups(ns, filters)))
    sections = []
    for title, groups in families:
        results = []
        failed: set[tuple[str, bool]] = set()
        for name, n, specs in groups:
            for following in (False, True):
                over = args.budget is not None and time.perf_counter() - t0 > args.budget
                if over or (name, following) in failed:
                    results.append(_not_run(name, n, following, len(specs), over))
                    continue
                g = run_group(name, n, specs, following, args)
                if g["timeouts"]:
                    failed.add((name, following))
                results.append(g)
        results.sort(key=lambda g: (g["group"], g["n"], g["following"]))
        sections.append((title, md_table(HEADERS, [_row(g) for g in results])))
        if title.startswith("Large") and args.plot is not None:
            plot_scaling(results, args.plot)
    total = time.perf_counter() - t0
    text = [
        "## Unlabeled MAPF (`benchmarks/bench_mapf.py`)",
        "",
        *run.lines(total),
        "",
        f"Policy `safe`, engine `auto`, `improve={IMPROVE}` (up to {IMPROVE} re-plans from "
        "intermediate states, kept when the makespan gets shorter; their time is "
        f"included), `workers={args.threads}` (threads for the "
        "searches and assignments); each run in its own process with a "
        f"{args.time_limit:g} s limit (the time includes no process start-up). *solved*: "
        "finished in time, `status == done` and the trajectory valid "
        "(`validate_trajectory`: moves, collisions, obstacles, the final cells are the goal "
        "set). *plan valid*: the full `validate(plan)` is clean (it also checks the "
        "plan's `targets`/`paths` bookkeeping). Medians over the group's instances; "
        "makespan, SoC and their ratios over the solved runs. *mk/LB*: makespan over the "
        "bottleneck-assignment lower bound; *SoC/LB*: sum of costs over the min-sum "
        "assignment cost (for the TSWAP instances computed after the timed part from the "
        "full BFS cost matrix; the plan's own bound comes from bounded searches); "
        "*re-plans*: how many re-plans were kept; *mk/opt*: the median (and, over several "
        "instances, the largest) ratio of the makespan to the optimum of "
        "`gridform.baselines.optimal_makespan` (standard MAPF, so only for "
        f"`following = yes`, and only where free cells x LB <= {args.opt_size:,}). "
        "*skipped*: a smaller group of the same map and semantics timed out; *not run "
        "(budget)*: the `--budget` was used up. Peak RSS: the largest "
        "peak RSS (`VmHWM`) of the group's plan processes.",
    ]
    for title, table in sections:
        text += ["", f"### {title}", "", table]
    md = "\n".join(text) + "\n"
    emit(md, args.write, args.section)
    return 0


def plot_scaling(results: list[dict[str, Any]], path: Path) -> None:
    """Log-log PNG: planning and end-to-end time, and peak RSS, against N per map."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(10, 4))
    for following in (True, False):
        for name in sorted({g["group"] for g in results}):
            rows = sorted(
                (g for g in results if g["group"] == name and g["following"] == following
                 and g["wall"] is not None),
                key=lambda g: g["n"],
            )  # fmt: skip
            if not rows:
                continue
            n = [g["n"] for g in rows]
            style = "-o" if following else "--x"
            label = f"{name}, following={'yes' if following else 'no'}"
            ax_t.plot(n, [g["wall"] for g in rows], style, label=label)
            ax_m.plot(n, [g["rss"] for g in rows], style, label=label)
    # before issue 14 (dense N x N matrices), Paris_1_256, following=True: the figures
    # quoted in the issue, measured on the benchmark machine with the code of then
    before_n, before_s, before_mib = [2000, 5000, 10000], [3.4, 21.0, 180.0], [512, 2150, 8700]
    ax_t.plot(before_n, before_s, "k:s", label="Paris_1_256, before (dense; issue 14)")
    ax_m.plot(before_n, before_mib, "k:s", label="Paris_1_256, before (dense; issue 14)")
    ax_t.set(xscale="log", yscale="log", xlabel="agents N", ylabel="planning time, s")
    ax_m.set(xscale="log", yscale="log", xlabel="agents N", ylabel="peak RSS, MiB")
    for ax in (ax_t, ax_m):
        ax.grid(True, which="both", alpha=0.3)
    ax_t.legend(fontsize=7)
    fig.suptitle("gridform solve_unlabeled on large random instances (benchmarks/bench_mapf.py)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
