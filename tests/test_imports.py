"""The public API of ``import gridform`` and what importing it costs (issues 13, 14)."""

from __future__ import annotations

import json
import subprocess
import sys

import gridform

#: third-party packages ``import gridform`` must not import (the functions that
#: need them import them): each costs 0.1-0.5 s, against ~0.13 s for numpy
HEAVY = (
    "scipy.optimize",
    "scipy.sparse",
    "scipy.spatial",
    "scipy.ndimage",
    "matplotlib",
    "PIL",
    "pysat",
    "ortools",
    "highspy",
)


#: standard-library modules ``import gridform`` must not import either: the temporary
#: file names of the atomic writes used ``secrets``, which imports ``hashlib`` (OpenSSL)
#: and ``random``, 3-5 ms
DEFERRED_STDLIB = ("secrets", "hashlib", "random", "shutil")


def _modules_after(code: str) -> list[str]:
    """The modules loaded in a fresh interpreter after running ``code``."""
    out = subprocess.run(
        [sys.executable, "-c", code + "; import sys, json; print(json.dumps(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        check=True,
    )
    return list(json.loads(out.stdout.strip().splitlines()[-1]))


def _heavy(mods: list[str]) -> list[str]:
    return [m for m in mods if any(m == h or m.startswith(h + ".") for h in HEAVY)]


def test_import_gridform_loads_no_heavy_third_party_package() -> None:
    mods = _modules_after("import gridform")
    assert "gridform.validator" in mods and "gridform.viz" in mods  # imported eagerly
    assert _heavy(mods) == []
    assert [m for m in DEFERRED_STDLIB if m in mods] == []


def test_the_heavy_check_can_fail() -> None:
    # the same check sees a heavy package when one is imported
    assert _heavy(_modules_after("import gridform, scipy.optimize")) != []


def test_every_public_name_is_a_real_attribute_listed_by_dir() -> None:
    names = dir(gridform)
    for name in gridform.__all__:
        assert name in names, name
        assert getattr(gridform, name) is not None


def test_solve_unlabeled_and_violation_are_exported() -> None:
    from gridform.mapf import solve_unlabeled
    from gridform.validator import Violation

    assert gridform.solve_unlabeled is solve_unlabeled
    assert gridform.Violation is Violation
    assert {"solve_unlabeled", "Violation"} <= set(gridform.__all__)


def test_a_small_solve_imports_neither_scipy_optimize_nor_csgraph() -> None:
    # small instances: numpy BFS and components (tests/test_numpy_bfs.py), scipy's
    # assignment loaded alone from its compiled module (tests/test_scipy_lsa.py), and
    # the matrix engine on the model's numpy patterns (tests/test_des.py)
    code = (
        "import numpy as np, gridform, sys; b = np.zeros((40, 40), bool); b[5:30, 20] = True; "
        "p = gridform.solve_unlabeled([[0, 0], [39, 39], [10, 10]], "
        "[[39, 0], [0, 39], [20, 30]], b, following=True); "
        "assert p.status == 'done' and gridform.validate(p) == []; "
        "assert p.engine == 'matrix', p.engine; "
        "assert 'scipy.optimize._lsap' in sys.modules; "
        "from gridform.io import save_plan; import tempfile, os; "
        "save_plan(p, os.path.join(tempfile.mkdtemp(), 'p.json')); "
        "assert type(p.model.Fv).__module__.startswith('scipy.sparse')"
    )
    mods = _modules_after(code)
    assert "scipy.optimize" not in mods
    # csgraph beyond what scipy.sparse itself imports (scipy < 1.16 imports it with it)
    base = set(_modules_after("import scipy.sparse"))
    assert not [m for m in mods if m.startswith("scipy.sparse.csgraph") and m not in base]


def test_the_scipy_check_of_a_small_solve_can_fail() -> None:
    # the same kind of check sees scipy when the matrix engine reads the scipy matrices
    code = (
        "import numpy as np, sys; from gridform.des import build_model, run_matrix_engine; "
        "m = build_model([np.array([[0, 0], [0, 1]])]); run_matrix_engine(m, dense=True); "
        "assert 'scipy' in sys.modules"
    )
    assert "scipy.sparse" in _modules_after(code)
