"""scipy's assignment loaded alone (``gridform._scipy_lsa``) is scipy's own function."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gridform._scipy_lsa import SCIPY_LSAP, assignment_solver, linear_sum_assignment


def _fresh(code: str) -> dict[str, object]:
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    return dict(json.loads(out.strip().splitlines()[-1]))


def test_loaded_alone_without_importing_scipy_optimize() -> None:
    got = _fresh(
        "import sys, json; from gridform._scipy_lsa import linear_sum_assignment as f; "
        "r, c = f([[3, 1], [1, 3]]); "
        "print(json.dumps({'cols': c.tolist(), 'optimize': 'scipy.optimize' in sys.modules, "
        f"'lsap': {SCIPY_LSAP!r} in sys.modules}}))"
    )
    assert got == {"cols": [1, 0], "optimize": False, "lsap": True}


def test_the_package_import_afterwards_finds_the_same_function() -> None:
    got = _fresh(
        "import json; from gridform._scipy_lsa import assignment_solver; f = assignment_solver(); "
        "import scipy.optimize; "
        "print(json.dumps({'same': f is scipy.optimize.linear_sum_assignment}))"
    )
    assert got == {"same": True}


def test_after_the_package_import_it_is_the_package_function() -> None:
    import scipy.optimize

    assert assignment_solver() is scipy.optimize.linear_sum_assignment


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 9),
    st.integers(1, 9),
    st.integers(0, 2**31 - 1),
    st.booleans(),
)
def test_agrees_with_scipy_on_random_matrices(n: int, m: int, seed: int, ties: bool) -> None:
    from scipy.optimize import linear_sum_assignment as scipy_lsa

    rng = np.random.default_rng(seed)
    cost = rng.integers(0, 3, (n, m)) if ties else rng.random((n, m))
    for maximize in (False, True):
        ours = linear_sum_assignment(cost, maximize)
        theirs = scipy_lsa(cost, maximize)
        assert [a.tolist() for a in ours] == [b.tolist() for b in theirs]


def test_a_scipy_without_the_file_gets_the_package_import(monkeypatch) -> None:
    import scipy.optimize

    from gridform import _scipy_lsa

    monkeypatch.setattr(_scipy_lsa, "_load_alone", lambda: None)
    assert assignment_solver() is scipy.optimize.linear_sum_assignment
