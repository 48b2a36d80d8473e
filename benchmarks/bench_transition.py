"""Formation-transition timings (issue 2) and the large-case targets (issue 6).

Design. For N = 5 .. 200 agents on the paper's (2N+1) x (2N+1) grid, random start
and target formations (independent uniform draws of N cells; with 10 % obstacles the
agents live on the largest connected free region) are planned by
:func:`gridform.transition.plan_transition` with ``engine="matrix"`` and
``engine="fast"`` on the same instance; the table gives the phase timings of
``plan.metrics`` (assignment, paths incl. balancing, matrix model build, engine),
the wall time, makespan and sum of costs with their lower bounds, and whether the two
engines produced the same trajectory.

The target cases of the issue (N = 100 with the matrix engine; N = 500, 1000 on a free
grid and N = 200 with 10 % obstacles with the fast engine) run each in a fresh
process (``--worker``) so that the peak RSS (``VmHWM``; ``getrusage``'s
``ru_maxrss`` would carry the parent's peak over ``fork``/``exec``) is the case's
own. ``--profile`` runs cProfile on the target cases and prints the top functions by
own time.

Usage::

    python benchmarks/bench_transition.py [--quick] [--seed S] [--profile]
                                          [--write docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import (
    add_run_arguments,
    emit,
    md_table,
    peak_rss_mb,
    random_instance,
    run_worker,
    start_run,
    worker_output,
)

from gridform.transition import plan_transition

SECTION = "bench_transition"
SIZES = (5, 10, 20, 50, 100, 200)
QUICK_SIZES = (5, 10, 20, 50)
DENSITIES = (0.0, 0.1)
#: (N, obstacle density, engine, aim in seconds)
TARGETS = (
    (100, 0.0, "matrix", 2.0),
    (100, 0.1, "matrix", 2.0),
    (500, 0.0, "fast", None),
    (1000, 0.0, "fast", 2.0),
    (200, 0.1, "fast", 2.0),
)
QUICK_TARGETS = ((100, 0.0, "matrix", 2.0),)


def _instance(n: int, density: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # one generator per (n, density): the instance does not depend on what ran before
    rng = np.random.default_rng([seed, n, int(round(density * 100))])
    return random_instance(n, density, rng)


def _plan(n: int, density: float, engine: str, seed: int) -> tuple[Any, float]:
    blocked, start, target = _instance(n, density, seed)
    t0 = time.perf_counter()
    plan = plan_transition(
        start,
        target,
        blocked if density > 0 else None,
        shape=blocked.shape,
        engine=engine,  # type: ignore[arg-type]
    )
    return plan, time.perf_counter() - t0


def _summary(plan: Any, wall: float) -> dict[str, Any]:
    m = plan.metrics
    return {
        "status": plan.status,
        "engine": plan.engine,
        "t_assign": m.t_assign,
        "t_paths": m.t_paths,
        "t_model": m.t_model,
        "t_engine": m.t_engine,
        "wall": wall,
        "makespan": m.makespan,
        "lb_makespan": m.lb_makespan,
        "sum_of_costs": m.sum_of_costs,
        "lb_sum_of_costs": m.lb_sum_of_costs,
        "repairs": m.repairs,
        "completion_rounds": m.completion_rounds,
        "n_rules": None if plan.model is None else int(plan.model.n_rules),
    }


def _worker(payload: dict[str, Any]) -> None:
    base = peak_rss_mb()
    plan, wall = _plan(payload["n"], payload["density"], payload["engine"], payload["seed"])
    worker_output({**_summary(plan, wall), "baseline_rss_mb": round(base, 1)})


def _ms(x: float) -> str:
    return f"{x:.3f}"


def main_table(sizes: tuple[int, ...], seed: int) -> tuple[str, list[dict[str, Any]]]:
    rows = []
    records = []
    for n in sizes:
        for density in DENSITIES:
            trajs = {}
            for engine in ("matrix", "fast"):
                plan, wall = _plan(n, density, engine, seed)
                s = _summary(plan, wall)
                trajs[engine] = plan.trajectory
                records.append({"n": n, "density": density, **s})
                rows.append(
                    [
                        n,
                        f"{2 * n + 1}x{2 * n + 1}",
                        f"{density:.0%}",
                        engine,
                        plan.status,
                        _ms(s["t_assign"]),
                        _ms(s["t_paths"]),
                        _ms(s["t_model"]),
                        _ms(s["t_engine"]),
                        _ms(wall),
                        s["makespan"],
                        s["lb_makespan"],
                        s["sum_of_costs"],
                        s["lb_sum_of_costs"],
                        s["repairs"],
                    ]
                )
                print(json.dumps(records[-1]), file=sys.stderr, flush=True)
            same = trajs["matrix"].shape == trajs["fast"].shape and bool(
                np.array_equal(trajs["matrix"], trajs["fast"])
            )
            rows[-1].append("yes" if same else "no")
            rows[-2].append("yes" if same else "no")
    headers = [
        "N",
        "grid",
        "obst.",
        "engine",
        "status",
        "t_assign s",
        "t_paths s",
        "t_model s",
        "t_engine s",
        "wall s",
        "makespan",
        "LB mk",
        "SoC",
        "LB SoC",
        "repairs",
        "same traj.",
    ]
    return md_table(headers, rows), records


def target_table(targets: Any, seed: int, timeout: float) -> tuple[str, list[dict[str, Any]]]:
    rows = []
    records = []
    for n, density, engine, aim in targets:
        payload = {"n": n, "density": density, "engine": engine, "seed": seed}
        r = run_worker(__file__, payload, timeout)
        records.append({**payload, "aim": aim, **r})
        print(json.dumps(records[-1]), file=sys.stderr, flush=True)
        if "error" in r:
            rows.append([n, f"{density:.0%}", engine, r["error"], "", "", "", "", "", "", ""])
            continue
        verdict = "-"
        if aim is not None:
            verdict = (
                f"met ({r['wall']:.2f} < {aim:g} s)"
                if r["wall"] < aim
                else f"missed by {r['wall'] / aim:.1f}x ({r['wall']:.2f} s vs {aim:g} s)"
            )
        rows.append(
            [
                n,
                f"{density:.0%}",
                engine,
                r["status"],
                _ms(r["t_assign"]),
                _ms(r["t_paths"]),
                _ms(r["t_model"] + r["t_engine"]),
                _ms(r["wall"]),
                f"{r['makespan']} / {r['lb_makespan']}",
                f"{r['peak_rss_mb']:.0f} (imports {r['baseline_rss_mb']:.0f})",
                verdict,
            ]
        )
    headers = [
        "N",
        "obst.",
        "engine",
        "status",
        "t_assign s",
        "t_paths s",
        "t_model+engine s",
        "wall s",
        "makespan / LB",
        "peak RSS MiB",
        "aim",
    ]
    return md_table(headers, rows), records


def profile_targets(targets: Any, seed: int, top: int = 12) -> str:
    out = []
    for n, density, engine, _ in targets:
        prof = cProfile.Profile()
        prof.enable()
        _, wall = _plan(n, density, engine, seed)
        prof.disable()
        buf = io.StringIO()
        stats = pstats.Stats(prof, stream=buf)
        out.append(
            f"N={n}, obstacles {density:.0%}, engine {engine}: wall {wall:.2f} s "
            f"(profiled), top {top} by own time"
        )
        entries = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]  # type: ignore[attr-defined]
        for (filename, line, func), (_, ncalls, tottime, cumtime, _) in entries:
            short = filename.split("/src/")[-1].split("site-packages/")[-1]
            out.append(
                f"  {tottime:7.3f} s own {cumtime:7.3f} s cum {ncalls:7d} calls  "
                f"{short}:{line}({func})"
            )
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="N up to 50 and one target case")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--profile", action="store_true", help="cProfile the target cases")
    p.add_argument("--timeout", type=float, default=300.0, help="per target case, seconds")
    add_run_arguments(p)
    args = p.parse_args(argv)
    if args.worker:
        _worker(json.loads(args.worker))
        return 0
    run = start_run(args.warm_up)
    t0 = time.perf_counter()
    sizes = QUICK_SIZES if args.quick else SIZES
    targets = QUICK_TARGETS if args.quick else TARGETS
    table, _ = main_table(sizes, args.seed)
    ttable, _ = target_table(targets, args.seed, args.timeout)
    prof = profile_targets(targets, args.seed) if args.profile else ""
    total = time.perf_counter() - t0
    text = [
        "## Formation transitions (`benchmarks/bench_transition.py`)",
        "",
        *run.lines(total),
        "",
        "Random start and target formations (N cells drawn uniformly, independently) on "
        "the (2N+1)x(2N+1) grid, with no obstacles (L1 distances) and with 10 % random "
        "obstacles (BFS distances, agents on the largest free region); policy `safe`, "
        "`following=False`. Times in seconds from `plan.metrics`: `t_paths` includes "
        "balancing; `wall` is the whole `plan_transition` call (also the lower bounds "
        "and metrics). *same traj.*: the matrix and fast engines gave the identical "
        "trajectory.",
        "",
        table,
        "",
        "### Large cases (issue 6 targets), each in a fresh process",
        "",
        "Peak RSS is the worker process's high-water mark (`VmHWM` of /proc/self/status; "
        "`getrusage` would report the parent's peak after fork/exec); in brackets the "
        "peak after the imports, before planning.",
        "",
        ttable,
    ]
    if prof:
        text += [
            "",
            "### Where the time goes (cProfile, top functions by own time)",
            "",
            "```",
            prof.rstrip(),
            "```",
        ]
    md = "\n".join(text) + "\n"
    emit(md, args.write, SECTION)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
