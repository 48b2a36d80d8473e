"""One code path for the BFS and one for the dense assignment (issue 24, item 3).

Design. Three measurements, each of the library routine against gridform's own:

* *BFS*: the assignment's searches run on ``gridform._numpy_bfs.level_fields`` at every
  size. For TSWAP instances it searches every target to the full radius, in the
  chunks of 64 targets ``TargetSearches`` uses, once with ``level_fields`` and once
  with :func:`scipy.sparse.csgraph.dijkstra` (``unweighted=True``), checks that the
  distances are equal, and reports the CPU seconds (``time.process_time``) of each.
* *Assignment*: dense ``n x n`` matrices with the tie-breaking weights of
  ``assign_targets`` (L1 costs of random cells on a 256 x 256 grid, seeded): the
  seconds of scipy's ``linear_sum_assignment`` (the one path) and OR-Tools'
  ``SimpleLinearSumAssignment``, and whether OR-Tools gives scipy's assignment.
  (The numpy copy ``gridform._lsap`` this table also timed is gone: 7.6 s at n = 1000.)
* *Imports*: ``python -X importtime`` of ``scipy.optimize``, ``scipy.sparse.csgraph``
  and OR-Tools' assignment after ``numpy`` and ``gridform``, in fresh processes, the
  fastest of ``--repeat`` (cumulative microseconds of the module's own line).

``--compare-src DIR`` also runs ``gridform solve --following`` on each instance with
this ``src`` and with ``DIR`` (another checkout's ``src``, e.g. the commit before
this change, whose searches above a size ran on csgraph), ``--repeat`` times each,
alternating, and reports the median CPU seconds (user + system) of each.

``--corpus-ortools`` also runs ``benchmarks/plan_corpus.py --check`` with every dense
assignment on OR-Tools (a ``sitecustomize`` in a temporary folder replaces
``gridform.assignment._linear_sum_assignment`` as the module is imported) and prints
how many of the corpus's plans change. That takes several minutes.

Usage::

    python benchmarks/bench_one_path.py [--instances brc202d_1000agents_1,...]
        [--sizes 200,500,1000] [--repeat 5] [--compare-src OTHER/src] [--corpus-ortools]
        [--write docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import REPO, SHARED, add_run_arguments, emit, md_table, start_run

SECTION = "bench_one_path"
INSTANCES = "brc202d_1000agents_1,brc202d_1000agents_2,den520d_1000agents_1,den520d_1000agents_2"

#: a sitecustomize that puts every dense assignment of gridform on OR-Tools
ORTOOLS_PATCH = textwrap.dedent(
    """
    import importlib.abc, importlib.machinery, sys
    import numpy as np

    def _ortools_lsa(cost):
        from ortools.graph.python import linear_sum_assignment as ort
        n = cost.shape[0]
        rows, cols = np.nonzero(np.isfinite(cost))
        solver = ort.SimpleLinearSumAssignment()
        solver.add_arcs_with_cost(rows, cols, cost[rows, cols].astype(np.int64))
        if solver.solve() != solver.OPTIMAL:
            raise ValueError("cost matrix is infeasible")
        return np.arange(n), np.array([solver.right_mate(i) for i in range(n)])

    class _Patch(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name != "gridform.assignment":
                return None
            spec = importlib.machinery.PathFinder.find_spec(name, path)
            run = spec.loader.exec_module
            def exec_module(module):
                run(module)
                module._linear_sum_assignment = _ortools_lsa
            spec.loader.exec_module = exec_module
            return spec

    sys.meta_path.insert(0, _Patch())
    """
)


def bfs_rows(names: list[str]) -> list[list[object]]:
    """CPU seconds of the full searches of every target: numpy BFS and csgraph."""
    from scipy.sparse.csgraph import dijkstra

    from gridform._numpy_bfs import level_fields
    from gridform.graph import free_graph
    from gridform.io import read_map, read_tswap_instance

    rows = []
    for name in names:
        inst = read_tswap_instance(SHARED / "tswap-instances" / f"{name}.txt")
        g = free_graph(~read_map(SHARED / "movingai" / "maps" / inst.map_file))
        nodes = g.node[tuple(inst.goals.T)]
        t_np = t_cs = 0.0
        for lo in range(0, len(nodes), 64):
            chunk = nodes[lo : lo + 64]
            c0 = time.process_time()
            mine = level_fields(g.nbr, chunk, np.inf, np.uint16)
            c1 = time.process_time()
            theirs = dijkstra(g.csr, unweighted=True, indices=chunk)
            c2 = time.process_time()
            t_np, t_cs = t_np + c1 - c0, t_cs + c2 - c1
            got = np.where(mine == np.iinfo(np.uint16).max, np.inf, mine.astype(np.float64))
            assert np.array_equal(got, theirs), name
        pairs = len(nodes) * len(g.cells)
        rows.append([name, f"{pairs / 1e6:.1f} M", round(t_np, 2), round(t_cs, 2),
                     f"{t_np / t_cs:.2f}"])  # fmt: skip
    return rows


def tie_weighted(n: int, seed: int) -> np.ndarray:
    """The weights ``assign_targets`` solves: L1 first, then moves, then squared distance."""
    rng = np.random.default_rng(seed)
    s, t = rng.integers(0, 256, (n, 2)), rng.integers(0, 256, (n, 2))
    cost = np.abs(s[:, None, :] - t[None, :, :]).sum(-1).astype(np.float64)
    sq = ((s[:, None, :] - t[None, :, :]) ** 2).sum(-1).astype(np.float64)
    moved = (cost > 0) * (n * sq.max() + 1.0) + sq
    return cost * (n * moved.max() + 1.0) + moved


#: ``python -c ORTOOLS_LSA N``: OR-Tools' assignment of ``tie_weighted(N, N)`` in its own
#: process (its cost scaling can overflow on these weights and crash the process);
#: prints the seconds and whether it equals scipy's assignment
ORTOOLS_LSA = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    from scipy.optimize import linear_sum_assignment
    from ortools.graph.python import linear_sum_assignment as ort
    from bench_one_path import tie_weighted
    n = int(sys.argv[1])
    w = tie_weighted(n, seed=n)
    want = linear_sum_assignment(w)[1]
    t0 = time.perf_counter()
    solver = ort.SimpleLinearSumAssignment()
    r, c = np.nonzero(np.isfinite(w))
    solver.add_arcs_with_cost(r, c, w[r, c].astype(np.int64))
    status = solver.solve()
    got = np.array([solver.right_mate(i) for i in range(n)])
    ok = status == solver.OPTIMAL and np.array_equal(got, want)
    print(round(time.perf_counter() - t0, 4), "yes" if ok else "no")
    """
)


def _ortools_lsa(n: int) -> list[object]:
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(REPO / "benchmarks"), str(REPO / "src")])
    )
    proc = subprocess.run([sys.executable, "-c", ORTOOLS_LSA, str(n)], env=env,
                          capture_output=True, text=True, check=False)  # fmt: skip
    if proc.returncode != 0:
        return [f"crashed (exit {proc.returncode})", "-"]
    seconds, same = proc.stdout.split()
    return [float(seconds), same]


def lsa_rows(sizes: list[int]) -> list[list[object]]:
    """Seconds of each dense assignment, and whether OR-Tools gives scipy's answer."""
    from scipy.optimize import linear_sum_assignment

    rows = []
    for n in sizes:
        w = tie_weighted(n, seed=n)
        t0 = time.perf_counter()
        linear_sum_assignment(w)
        rows.append([n, round(time.perf_counter() - t0, 4), *_ortools_lsa(n)])
    return rows


def import_rows(repeat: int) -> list[list[object]]:
    """Fastest cumulative ``-X importtime`` of each module after numpy and gridform."""
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    rows = []
    for module in ("scipy.optimize", "scipy.sparse.csgraph",
                   "ortools.graph.python.linear_sum_assignment"):  # fmt: skip
        best = np.inf
        for _ in range(repeat):
            code = f"import numpy, gridform; import {module}"
            proc = subprocess.run([sys.executable, "-X", "importtime", "-c", code], env=env,
                                  capture_output=True, text=True, check=True)  # fmt: skip
            line = [x for x in proc.stderr.splitlines() if x.rstrip().endswith(f" {module}")]
            best = min(best, int(line[-1].split("|")[1]) / 1e6)
        rows.append([module, round(best, 3)])
    return rows


def _solve_cpu(src: Path, name: str) -> float:
    """CPU seconds (user + system) of one ``gridform solve --following`` with ``src``."""
    inst = SHARED / "tswap-instances" / f"{name}.txt"
    env = dict(os.environ, PYTHONPATH=str(src))
    cmd = [sys.executable, "-m", "gridform", "solve", "--tswap-instance", str(inst)]
    cmd += ["--map-dir", str(SHARED / "movingai" / "maps"), "--following", "--quiet"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as tmp:
        cmd += ["--out", str(Path(tmp) / "plan.json")]
        subprocess.run(cmd, env=env, capture_output=True, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def solve_rows(names: list[str], other: Path, repeat: int) -> list[list[object]]:
    """Median CPU seconds of ``gridform solve --following``: this src against ``other``."""
    rows = []
    for name in names:
        mine, theirs = [], []
        for _ in range(repeat):  # alternating, so both see the same load
            mine.append(_solve_cpu(REPO / "src", name))
            theirs.append(_solve_cpu(other, name))
        a, b = statistics.median(mine), statistics.median(theirs)
        rows.append([name, round(a, 2), round(b, 2), f"{a / b:.2f}"])
    return rows


def corpus_with_ortools() -> str:
    """``plan_corpus.py --check`` with every dense assignment on OR-Tools: its last line."""
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "sitecustomize.py").write_text(ORTOOLS_PATCH)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([tmp, str(REPO / "src")]))
        corpus = REPO / "benchmarks" / "plan_corpus.py"
        proc = subprocess.run([sys.executable, str(corpus), "--check",
                               str(REPO / "benchmarks" / "plan_corpus.json")],
                              env=env, capture_output=True, text=True, check=False)  # fmt: skip
    return proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr[-300:]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--instances", default=INSTANCES)
    p.add_argument("--sizes", default="200,500,1000")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--compare-src", type=Path)
    p.add_argument("--corpus-ortools", action="store_true")
    add_run_arguments(p)
    args = p.parse_args(argv)
    head, t0 = start_run(args.warm_up), time.perf_counter()
    bfs = bfs_rows(args.instances.split(","))
    lsa = lsa_rows([int(v) for v in args.sizes.split(",")])
    md = [
        "Full searches of every target (chunks of 64), CPU seconds; equal distances checked:",
        "",
        md_table(["instance", "pairs", "numpy BFS s", "csgraph dijkstra s", "ratio"], bfs),
        "",
        "Dense assignments with the tie-breaking weights of `assign_targets`, wall seconds:",
        "",
        md_table(["n", "scipy s", "OR-Tools s", "OR = scipy"], lsa),
        "",
        f"Import after numpy and gridform, fastest of {args.repeat}:",
        "",
        md_table(["module", "s"], import_rows(args.repeat)),
    ]
    if args.compare_src is not None:
        rows = solve_rows(args.instances.split(","), args.compare_src, args.repeat)
        head_row = ["instance", "this src CPU s", f"{args.compare_src} CPU s", "ratio"]
        md += ["", "`gridform solve --following`, median CPU seconds:", ""]
        md.append(md_table(head_row, rows))
    if args.corpus_ortools:
        md += ["", f"The corpus, every dense assignment on OR-Tools: {corpus_with_ortools()}"]
    title = "## One BFS, two assignments (`benchmarks/bench_one_path.py`)"
    lines = [title, "", *head.lines(time.perf_counter() - t0), "", *md]
    emit("\n".join(lines) + "\n", args.write, SECTION)
    return 0


if __name__ == "__main__":
    sys.exit(main())
