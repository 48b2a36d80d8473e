"""Exhaustive small-grid classes and a random sample, under ``paper`` and ``safe``.

Usage::

    python benchmarks/exhaustive_sample.py [--workers K] [--full] [--sample M]
        [--sample-agents A] [--seed S] [--policies paper,safe] [--class RxC:N:K[:sym]]

Part 1 enumerates whole classes (every obstacle pattern with k cells, every set of
start cells, every set of target cells; ``sym`` = one representative per class of
the 8 symmetries of the square, see :func:`gridform.verify.enumerate_instances`)
and plans each case under both policies; the default set is the one of
``tests/test_exhaustive.py`` plus the classes too slow for the test suite;
``--full`` adds the 4x4 classes with obstacles and 3 agents. Part 2 samples ``M``
random instances of ``A`` agents (default 4): grid 3x3 or 4x4, 0, 1 or 2 obstacle
cells, start and target sets uniform among the free cells (instance ``i`` from
``numpy.random.default_rng([S, i])``); with ``A = 3`` it samples every placement,
not one per symmetry class, so it covers the orientations that ``sym`` leaves out.
Each case counts as done / deadlock / invalid / infeasible / error; ``infeasible``
must match the component count (``mismatch`` otherwise). Prints one table; exit 1
if ``safe`` failed anywhere.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from gridform.verify import OUTCOMES, enumerate_instances, exhaustive_check

#: (shape, agents, obstacle cells, symmetry reduction)
DEFAULT = [
    ((3, 3), 2, 0, False),
    ((3, 3), 2, 1, False),
    ((3, 3), 2, 2, True),
    ((3, 3), 3, 0, False),
    ((3, 3), 3, 1, True),
    ((3, 3), 3, 2, True),
    ((4, 4), 2, 0, False),
]
FULL = [
    ((4, 4), 2, 1, True),
    ((4, 4), 2, 2, True),
    ((4, 4), 3, 0, True),
]


def _class_part(spec: tuple[Any, ...], policy: str, part: int, parts: int) -> dict[str, Any]:
    shape, n, k, sym = spec
    cases = itertools.islice(enumerate_instances(shape, n, k, symmetry=sym), part, None, parts)
    r = exhaustive_check(shape, n, policy=policy, instances=cases)  # type: ignore[arg-type]
    return {
        "cases": r.cases,
        **r.counts,
        "expected": r.infeasible_expected,
        "mismatch": r.mismatches,
    }


def _sample_case(
    seed: int, i: int, n: int = 4
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, int]]:
    rng = np.random.default_rng([seed, i])
    side = int(rng.integers(3, 5))
    k = int(rng.integers(0, 3))
    cells = side * side
    O = np.zeros(cells, dtype=bool)
    O[rng.choice(cells, k, replace=False)] = True
    free = np.flatnonzero(~O)
    s = np.sort(rng.choice(free, n, replace=False))
    t = np.sort(rng.choice(free, n, replace=False))
    sh = (side, side)
    to_cells = lambda a: np.stack(np.unravel_index(a, sh), axis=1).astype(np.int64)  # noqa: E731
    return O.reshape(sh), to_cells(s), to_cells(t), sh


def _sample_part(seed: int, indices: range, policy: str, n: int = 4) -> dict[str, Any]:
    out = {"cases": 0, **{o: 0 for o in OUTCOMES}, "expected": 0, "mismatch": 0}
    for shape in ((3, 3), (4, 4)):
        cases = []
        for i in indices:
            O, s, t, sh = _sample_case(seed, i, n)
            if sh == shape:
                cases.append((O, s, t))
        r = exhaustive_check(shape, n, policy=policy, instances=cases)  # type: ignore[arg-type]
        out["cases"] += r.cases
        for o in OUTCOMES:
            out[o] += r.counts[o]
        out["expected"] += r.infeasible_expected
        out["mismatch"] += r.mismatches
    return out


def _add(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    return {key: a.get(key, 0) + b[key] for key in b}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--full", action="store_true", help="add the larger 4x4 classes")
    ap.add_argument("--sample", type=int, default=2000, help="sample size (0: none)")
    ap.add_argument("--sample-agents", type=int, default=4, help="agents per sampled case")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--policies", default="paper,safe")
    ap.add_argument(
        "--class",
        dest="classes",
        action="append",
        default=[],
        metavar="RxC:N:K[:sym]",
        help="run only this class (repeatable), e.g. 4x4:3:1:sym",
    )
    args = ap.parse_args(argv)
    policies = args.policies.split(",")
    specs = DEFAULT + (FULL if args.full else [])
    if args.classes:
        specs = []
        for text in args.classes:
            try:
                grid, n, k, *rest = text.split(":")
                r, c = (int(v) for v in grid.split("x"))
                specs.append(((r, c), int(n), int(k), rest == ["sym"]))
            except ValueError:
                ap.error(f"--class must look like 4x4:3:1:sym, got {text!r}")
    W = args.workers
    header = (f"{'class':<22}{'policy':<7}{'cases':>8}{'done':>8}{'deadlk':>8}{'invalid':>8}"
              f"{'infeas':>8}{'(bfs)':>7}{'error':>6}{'mism':>5}{'sec':>7}")  # fmt: skip
    print(header)
    print("-" * len(header))
    bad = False
    jobs: list[tuple[str, str, list[Any]]] = []
    with ProcessPoolExecutor(max_workers=W) as pool:
        for spec in specs:
            (r, c), n, k, sym = spec
            name = f"{r}x{c} n={n} obst={k}{' sym' if sym else ''}"
            for pol in policies:
                futs = [pool.submit(_class_part, spec, pol, w, W) for w in range(W)]
                jobs.append((name, pol, futs))
        if args.sample:
            chunks = [range(a, min(a + 100, args.sample)) for a in range(0, args.sample, 100)]
            for pol in policies:
                futs = [
                    pool.submit(_sample_part, args.seed, ch, pol, args.sample_agents)
                    for ch in chunks
                ]
                jobs.append((f"{args.sample_agents} agents sample s={args.seed}", pol, futs))
        t0 = time.perf_counter()
        for name, pol, futs in jobs:
            tot: dict[str, Any] = {}
            for f in futs:
                tot = _add(tot, f.result())
            dt = time.perf_counter() - t0
            print(f"{name:<22}{pol:<7}{tot['cases']:>8}{tot['done']:>8}{tot['deadlock']:>8}"
                  f"{tot['invalid']:>8}{tot['infeasible']:>8}{tot['expected']:>7}"
                  f"{tot['error']:>6}{tot['mismatch']:>5}{dt:>7.1f}", flush=True)  # fmt: skip
            fails = tot["invalid"] + tot["error"] + tot["mismatch"]
            if pol == "safe":
                fails += tot["deadlock"]
            bad = bad or fails > 0
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
