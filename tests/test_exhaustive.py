"""Exhaustive small-grid check: ``safe`` completes every feasible transition.

What is covered (start cells and target cells are sets; ``sym`` = one
representative per class under the 8 symmetries of the square; the planner is
not equivariant under them, so ``sym`` classes cover 1/8-ish of the placements):

============  ======  =========  =====  =======  ===========
grid          agents  obstacles  sym    cases    infeasible
============  ======  =========  =====  =======  ===========
3x3           2       0          no      1,296   0
3x3           2       1          yes       908   0
3x3           2       2          yes     2,040   96
3x3           3       0          yes       934   0
4x4           2       0          yes     1,860   0
============  ======  =========  =====  =======  ===========

Each case is planned with ``policy="safe"`` and checked by the independent
validator against the instance; a case passes when the plan is ``done`` with no
violation, or when the planner raises ``InfeasibleTransitionError`` *and* the
component count (per 4-connected component of free cells, #starts == #targets)
says the instance is infeasible. The larger classes (every obstacle pattern of
up to 2 cells on 4x4, 3 agents with obstacles, 4 agents) are in
``benchmarks/exhaustive_sample.py``.
"""

from __future__ import annotations

import itertools
from collections import deque

import numpy as np
import pytest

from gridform.verify import enumerate_instances, exhaustive_check, feasible
from gridform.verify.instances import _canonical, _symmetries

#: (shape, agents, obstacle cells, symmetry reduction, number of cases, infeasible cases)
CASES = [
    ((3, 3), 2, 0, False, 1296, 0),
    ((3, 3), 2, 1, True, 908, 0),
    ((3, 3), 2, 2, True, 2040, 96),
    ((3, 3), 3, 0, True, 934, 0),
    ((4, 4), 2, 0, True, 1860, 0),
]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("shape", "agents", "k", "sym", "cases", "infeasible"),
    CASES,
    ids=[f"{s[0]}x{s[1]}-n{n}-o{k}{'-sym' if y else ''}" for s, n, k, y, _, _ in CASES],
)
def test_safe_completes_every_small_instance(
    shape: tuple[int, int], agents: int, k: int, sym: bool, cases: int, infeasible: int
) -> None:
    r = exhaustive_check(shape, agents, k, policy="safe", symmetry=sym)
    assert r.failures == ()
    assert r.ok
    assert r.cases == cases
    assert r.counts["infeasible"] == r.infeasible_expected == infeasible
    assert r.counts["done"] == cases - infeasible


def _bfs_feasible(O: np.ndarray, start: np.ndarray, target: np.ndarray) -> bool:
    """A second, hand-written component count (4-neighbour BFS)."""
    rows, cols = O.shape
    comp = -np.ones(O.shape, dtype=int)
    label = 0
    for r0, c0 in itertools.product(range(rows), range(cols)):
        if O[r0, c0] or comp[r0, c0] >= 0:
            continue
        comp[r0, c0] = label
        todo = deque([(r0, c0)])
        while todo:
            r, c = todo.popleft()
            for q in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= q[0] < rows and 0 <= q[1] < cols and not O[q] and comp[q] < 0:
                    comp[q] = label
                    todo.append(q)
        label += 1
    s = sorted(comp[r, c] for r, c in start)
    t = sorted(comp[r, c] for r, c in target)
    return s == t


def test_feasible_agrees_with_a_hand_bfs() -> None:
    rng = np.random.default_rng(0)
    seen = {True: 0, False: 0}
    for _ in range(400):
        O = rng.random((4, 4)) < 0.35
        free = np.argwhere(~O)
        if len(free) < 2:
            continue
        n = int(rng.integers(1, min(4, len(free)) + 1))
        s = free[rng.choice(len(free), n, replace=False)]
        t = free[rng.choice(len(free), n, replace=False)]
        want = _bfs_feasible(O, s, t)
        assert feasible(s, t, O) == want
        seen[want] += 1
    assert min(seen.values()) > 20  # both answers were exercised


def test_symmetry_reduction_keeps_one_per_class() -> None:
    maps = _symmetries(3, 3)
    full = {
        (tuple(map(tuple, np.argwhere(O).tolist())), tuple(map(tuple, s.tolist())),
         tuple(map(tuple, t.tolist())))
        for O, s, t in enumerate_instances((3, 3), 2, 1)
    }  # fmt: skip
    reps = [
        (tuple(map(tuple, np.argwhere(O).tolist())), tuple(map(tuple, s.tolist())),
         tuple(map(tuple, t.tolist())))
        for O, s, t in enumerate_instances((3, 3), 2, 1, symmetry=True)
    ]  # fmt: skip
    assert len(full) == 9 * 28 * 28
    assert len(set(reps)) == len(reps)
    orbits = {tuple(tuple(sorted(map(f, part))) for part in rep) for rep in reps for f in maps}
    assert orbits == full  # every case is the image of exactly one representative
    assert len({_canonical(c, maps) for c in full}) == len(reps)


def test_enumeration_counts() -> None:
    assert sum(1 for _ in enumerate_instances((3, 3), 2, 0)) == 36 * 36
    assert sum(1 for _ in enumerate_instances((3, 3), 2, [0, 1])) == 36 * 36 + 9 * 28 * 28
    assert (
        sum(1 for _ in enumerate_instances((2, 3), 1, 0, symmetry=True)) == 10
    )  # Burnside: (36 + 4) / 4
