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
    # small instances: numpy BFS, components and assignment (the same answers as
    # scipy's, tests/test_numpy_bfs.py, tests/test_lsap.py); scipy.sparse holds the
    # DES model's matrices
    code = (
        "import numpy as np, gridform; b = np.zeros((40, 40), bool); b[5:30, 20] = True; "
        "p = gridform.solve_unlabeled(b, [[0, 0], [39, 39], [10, 10]], "
        "[[39, 0], [0, 39], [20, 30]], following=True); "
        "assert p.status == 'done' and gridform.validate(p) == []"
    )
    heavy = [m for m in _heavy(_modules_after(code)) if not m.startswith("scipy.sparse._")]
    assert [m for m in heavy if m != "scipy.sparse" and not m.startswith("scipy.sparse.")] == []
    assert not any(m.startswith("scipy.sparse.csgraph") for m in heavy)
