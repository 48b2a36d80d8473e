"""The matrix model, Algorithm 1 and both engines, against hand-computed examples."""

from __future__ import annotations

import numpy as np
import pytest

from gridform.des import (
    build_model,
    control_matrices,
    lbfs_distances,
    rule_distance_matrix,
    run_fast_engine,
    run_matrix_engine,
)
from gridform.des.algebra import not_, or_, or_and
from gridform.exceptions import InvalidInputError


def dense(m):
    return m.toarray().astype(int).tolist()


# --------------------------------------------------------------- two agents
# P0 = (0,0) -> (0,1) -> (0,2); P1 = (1,1) -> (0,1). Cell (0,1) is shared.
TWO = [np.array([[0, 0], [0, 1], [0, 2]]), np.array([[1, 1], [0, 1]])]


def test_two_agent_matrices_by_hand():
    m = build_model(TWO)
    # jobs: v0_0 (0,0), v0_1 (0,1), v0_2 (0,2), v1_0 (1,1), v1_1 (0,1)
    # rules: x0 enter (0,1) [agent 0], x1 enter (0,2) [agent 0], x2 enter (0,1) [agent 1]
    # resources: r0 (0,0), r1 (0,1), r2 (0,2), r3 (1,1)
    assert m.resource_cells.tolist() == [[0, 0], [0, 1], [0, 2], [1, 1]]
    assert dense(m.Fv) == [[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 0, 1, 0]]
    assert dense(m.Fr) == [[0, 1, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0]]
    assert dense(m.Sv) == [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1]]
    assert dense(m.Sr) == [[1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1]]
    assert m.Dx.tolist() == [[0, -1, -1], [1, 0, -1], [-1, -1, 0]]
    # shared r1: x0 has 1 rule left on its path, x2 none -> x0 first
    assert dense(m.Fd) == [[1, 0], [0, 0], [0, 1]]
    assert dense(m.Sd) == [[0, 0, 1], [1, 0, 0]]
    assert m.ud0.astype(int).tolist() == [1, 0]
    assert dense(m.F) == [r1 + r2 for r1, r2 in zip(dense(m.Fv), dense(m.Fr))]
    assert dense(m.S) == dense(m.Sv) + dense(m.Sr)
    # m(0): v0_0 and v1_0 in progress; r1, r2 idle (r0, r3 occupied)
    assert m.initial_state().tolist() == [1, 0, 0, 1, 0, 0, 1, 1, 0]


def test_two_agent_engine_by_hand():
    m = build_model(TWO)
    r = run_matrix_engine(m)
    assert r.status == "done"
    assert r.trajectory[:, 0].tolist() == [[0, 0], [0, 1], [0, 2], [0, 2]]
    # agent 1 waits for the token, then for (0,1) to be released at k=2
    assert r.trajectory[:, 1].tolist() == [[1, 1], [1, 1], [1, 1], [0, 1]]


# ------------------------------------------------------------- three agents
# P0 = (1,0)->(1,1)->(1,2); P1 = (0,1)->(1,1)->(2,1); P2 = (2,0)->(2,1)->(2,2)
THREE = [
    np.array([[1, 0], [1, 1], [1, 2]]),
    np.array([[0, 1], [1, 1], [2, 1]]),
    np.array([[2, 0], [2, 1], [2, 2]]),
]


def test_three_agent_matrices_by_hand():
    m = build_model(THREE)
    # resources r0 (0,1) r1 (1,0) r2 (1,1) r3 (1,2) r4 (2,0) r5 (2,1) r6 (2,2)
    assert m.resource_cells.tolist() == [[0, 1], [1, 0], [1, 1], [1, 2], [2, 0], [2, 1], [2, 2]]
    fv = np.zeros((6, 9), int)
    for x, j in [(0, 0), (1, 1), (2, 3), (3, 4), (4, 6), (5, 7)]:
        fv[x, j] = 1
    fr = np.zeros((6, 7), int)
    for x, r in [(0, 2), (1, 3), (2, 2), (3, 5), (4, 5), (5, 6)]:
        fr[x, r] = 1
    sv = np.zeros((9, 6), int)
    for j, x in [(1, 0), (2, 1), (4, 2), (5, 3), (7, 4), (8, 5)]:
        sv[j, x] = 1
    sr = np.zeros((7, 6), int)
    for r, x in [(1, 0), (2, 1), (0, 2), (2, 3), (4, 4), (5, 5)]:
        sr[r, x] = 1
    assert dense(m.Fv) == fv.tolist()
    assert dense(m.Fr) == fr.tolist()
    assert dense(m.Sv) == sv.tolist()
    assert dense(m.Sr) == sr.tolist()
    # shared r2: x0 (d=1), x2 (d=1): tie, rule order -> c0=x0, c1=x2
    # shared r5: x3 (d=0), x4 (d=1): x4 first -> c2=x4, c3=x3
    fd = np.zeros((6, 4), int)
    for x, c in [(0, 0), (2, 1), (4, 2), (3, 3)]:
        fd[x, c] = 1
    sd = np.zeros((4, 6), int)
    for c, x in [(1, 0), (0, 2), (3, 4), (2, 3)]:
        sd[c, x] = 1
    assert dense(m.Fd) == fd.tolist()
    assert dense(m.Sd) == sd.tolist()
    assert m.ud0.astype(int).tolist() == [1, 0, 1, 0]


def test_three_agent_engine_by_hand():
    r = run_matrix_engine(build_model(THREE))
    assert r.status == "done"
    assert r.trajectory[:, 0].tolist() == [[1, 0], [1, 1], [1, 2], [1, 2], [1, 2]]
    assert r.trajectory[:, 1].tolist() == [[0, 1], [0, 1], [0, 1], [1, 1], [2, 1]]
    assert r.trajectory[:, 2].tolist() == [[2, 0], [2, 1], [2, 2], [2, 2], [2, 2]]


def test_lbfs_distances_are_column_maxima_of_Dx():
    rng = np.random.default_rng(3)
    for _ in range(20):
        lengths = rng.integers(1, 7, size=rng.integers(1, 6))
        Dx = rule_distance_matrix(lengths)
        if Dx.size == 0:
            continue
        assert lbfs_distances(lengths).tolist() == Dx.max(axis=0).tolist()


@pytest.mark.parametrize(
    ("kwargs", "msg"),
    [
        (
            {"dispatching": "fifo"},
            "dispatching must be 'lbfs', 'lbfs-arrival' or 'plan', got 'fifo'",
        ),
        (
            {"dispatching": "plan"},
            "rule_time must be given with dispatching='plan' and only then, "
            "got dispatching='plan' and rule_time None",
        ),
        ({"rule_time": np.array([0, 1, 2])}, "got dispatching='lbfs' and rule_time an array"),
        (
            {"dispatching": "plan", "rule_time": np.array([0, 1])},
            r"rule_time must hold one step per rule \(3\), got 2",
        ),
        (
            {"dispatching": "plan", "rule_time": np.array([0.0, 1.0, 2.0])},
            r"rule_time must be a 1-D array of integers, got array\(\[0\., 1\., 2\.\]\)",
        ),
        (
            {"path_lengths": np.array([3, 3])},
            r"path_lengths \[3, 3\] give 4 rules \(sum of \|P_n\| - 1\), Fr has 3 rows",
        ),
        ({"path_lengths": np.array([4, 0])}, r"path_lengths\[1\] must be >= 1, got 0"),
        ({"path_lengths": [[3, 2]]}, r"path_lengths must be a 1-D array of integers"),
        ({"Fr": "matrix"}, "Fr must be a 2-D \\(rules x resources\\) matrix, got 'matrix'"),
    ],
)
def test_control_matrices_bad_input(kwargs, msg):
    """Each kind of bad argument: the package's InvalidInputError (a ValueError),
    naming the argument and the value."""
    args = {"Fr": build_model(TWO).Fr, "path_lengths": np.array([3, 2]), **kwargs}
    Fr, lengths = args.pop("Fr"), args.pop("path_lengths")
    with pytest.raises(InvalidInputError, match=msg):
        control_matrices(Fr, lengths, **args)


def test_control_matrices_plan_policy_follows_rule_time():
    # shared cell (0, 1): rule 0 (agent 0) and rule 2 (agent 1); agent 1 fires first in
    # the plan, so the token starts at agent 1's rule, against LBFS (agent 0 first)
    m = build_model(TWO)
    Fd, _, ud0, _, rule = control_matrices(
        m.Fr, np.array([3, 2]), dispatching="plan", rule_time=np.array([2, 3, 1])
    )
    assert rule.tolist() == [2, 0] and ud0.tolist() == [True, False]
    assert dense(Fd) == [[0, 1], [0, 0], [1, 0]]


def test_and_or_algebra():
    a = np.array([True, False])
    assert or_(a, ~a).all()
    assert not_(a).tolist() == [False, True]
    m = build_model(TWO)
    # rule x2 of agent 1 has no token at k=0: blocked by the dispatching term of eq. (3)
    assert or_and(m.Fd, ~m.ud0).tolist() == [False, False, True]


def test_deadlock_reported_with_reasons():
    # the counterexample of issue 3: agent 0 in front waits for the token of (0, 1),
    # which LBFS gives to agent 1 (longer remaining path), who is behind agent 0
    paths = [
        np.array([[1, 1], [0, 1], [0, 0]]),
        np.array([[2, 1], [1, 1], [0, 1], [0, 2], [0, 3]]),
    ]
    for run in (run_matrix_engine, run_fast_engine):
        r = run(build_model(paths))
        assert r.status == "deadlock"
        assert r.steps == 0
        reasons = {(w.agent, w.reason, w.blocker) for w in r.waits}
        assert reasons == {(0, "token", 1), (1, "occupied", 0)}


def _random_paths(rng, side, n):
    from gridform.transition import plan_transition

    cells = np.argwhere(np.ones((side, side)))
    s = cells[rng.permutation(len(cells))[:n]]
    t = cells[rng.permutation(len(cells))[:n]]
    O = np.zeros((side, side), bool)
    free = np.setdiff1d(
        np.arange(side * side), np.r_[s[:, 0] * side + s[:, 1], t[:, 0] * side + t[:, 1]]
    )
    k = rng.integers(0, max(1, len(free) // 5))
    O.flat[rng.choice(free, size=k, replace=False)] = True
    try:
        return plan_transition(s, t, O, policy=str(rng.choice(["paper", "safe"])))
    except ValueError:
        return None


def test_dense_and_sparse_matrix_engines_agree():
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(150):
        plan = _random_paths(rng, int(rng.integers(3, 7)), int(rng.integers(2, 6)))
        if plan is None:
            continue
        for following in (False, True):
            a = run_matrix_engine(plan.model, following=following)
            b = run_matrix_engine(plan.model, following=following, dense=True)
            assert a.status == b.status
            np.testing.assert_array_equal(a.trajectory, b.trajectory)
        checked += 1
    assert checked > 100


def test_fast_engine_equals_matrix_engine_on_thousands_of_instances():
    """The differential test of issue 6: identical trajectories, both policies and semantics."""
    rng = np.random.default_rng(2026)
    checked = deadlocks = 0
    for _ in range(1200):
        plan = _random_paths(rng, int(rng.integers(3, 9)), int(rng.integers(2, 9)))
        if plan is None:
            continue
        for following in (False, True):
            a = run_matrix_engine(plan.model, following=following)
            b = run_fast_engine(plan.model, following=following)
            assert a.status == b.status
            assert a.steps == b.steps
            np.testing.assert_array_equal(a.trajectory, b.trajectory)
            deadlocks += a.status == "deadlock"
            checked += 1
    assert checked > 2000
    assert deadlocks > 0  # the comparison covers deadlocked runs too


# ------------------------------------------- the model's matrices: numpy and scipy
MATRICES = ("Fv", "Fr", "Sv", "Sr", "Fd", "Sd", "F", "S")


def _random_model(rng):
    """A model of random non-self-crossing walks (shared cells, all three policies)."""
    side = int(rng.integers(2, 7))
    paths = []
    for _ in range(int(rng.integers(1, 7))):
        walk = [(int(rng.integers(side)), int(rng.integers(side)))]
        for _ in range(int(rng.integers(0, 7))):
            dr, dc = [(0, 1), (1, 0), (0, -1), (-1, 0)][int(rng.integers(4))]
            nxt = (walk[-1][0] + dr, walk[-1][1] + dc)
            if nxt not in walk:
                walk.append(nxt)
        paths.append(np.array(walk))
    dispatching = str(rng.choice(["lbfs", "lbfs-arrival", "plan"]))
    n_rules = sum(len(p) - 1 for p in paths)
    times = rng.integers(0, 9, size=n_rules) if dispatching == "plan" else None
    return build_model(paths, dispatching=dispatching, rule_time=times)


def test_numpy_patterns_are_the_scipy_matrices_and_multiply_alike():
    """The matrix engine runs on the patterns, users read the scipy matrices: the
    same ones, and the same products (boolean and integer vectors, both sides)."""
    from scipy import sparse

    rng = np.random.default_rng(7)
    for _ in range(200):
        m = _random_model(rng)
        for name in MATRICES:
            pat, csr = m.pattern(name), getattr(m, name)
            assert isinstance(csr, sparse.csr_matrix) and csr.dtype == bool
            assert pat.shape == csr.shape and pat.nnz == csr.nnz, name
            np.testing.assert_array_equal(pat.toarray(), csr.toarray())
            b = rng.random(csr.shape[1]) < 0.5
            np.testing.assert_array_equal(pat @ b, csr.astype(np.int64) @ b.astype(np.int64))
            v = rng.integers(-3, 4, size=csr.shape[0])
            np.testing.assert_array_equal(pat.T @ v, csr.T.astype(np.int64) @ v)
        assert m.n_jobs == m.Fv.shape[1] and m.n_rules == m.Fv.shape[0]
        assert m.n_resources == m.Fr.shape[1]


def test_scipy_matrices_are_built_once_when_read():
    m = build_model(TWO)
    assert not any(k[0] == "csr" for k in m._cache if isinstance(k, tuple))
    assert m.Fv is m.Fv  # built on the first read, then kept
    assert m.pattern("Sd") is m.pattern("Sd")


@pytest.mark.parametrize(
    ("paths", "msg"),
    [
        ([], "paths must hold at least one path, got none"),
        ([np.array([[0, 0]]), np.zeros((0, 2), int)], r"paths\[1\] must be a non-empty"),
        ([np.array([0, 0, 1])], r"paths\[0\] must be a non-empty \(L, 2\) array"),
    ],
)
def test_build_model_bad_paths(paths, msg):
    with pytest.raises(InvalidInputError, match=msg):
        build_model(paths)


def test_pattern_of_an_unknown_matrix():
    with pytest.raises(InvalidInputError, match=r"name must be one of 'Fv'.*got 'Fx'"):
        build_model(TWO).pattern("Fx")
