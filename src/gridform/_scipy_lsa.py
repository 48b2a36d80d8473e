"""scipy's linear sum assignment without the import of ``scipy.optimize`` (private).

Design. :func:`scipy.optimize.linear_sum_assignment` is the one dense assignment of
gridform at every size (issue 24: no copy of library code). The function itself is
a compiled module, ``scipy/optimize/_lsap*.so``, that needs only numpy; but
importing it through its package runs ``scipy/optimize/__init__.py``, which loads
``scipy.linalg``, ``scipy.sparse`` and the optimizers, about 0.4 s of start-up, more
than a small transition takes in all.

:func:`linear_sum_assignment` therefore loads scipy's own compiled module alone, by
its file in the installed scipy, under its own name ``scipy.optimize._lsap``; when
``scipy.optimize`` is imported later, Python finds that module in ``sys.modules``
and uses it, so both names are one function object. If the installed scipy has no
such file (its layout changed), the package import is used. Either way it is scipy's
code, the same function: the answer never depends on how it was loaded
(``tests/test_scipy_lsa.py`` checks both are the same object and agree with the
package's on random matrices).
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: scipy's module of the compiled assignment (``scipy/optimize/_lsap*.so``)
SCIPY_LSAP = "scipy.optimize._lsap"

_Solver = Callable[..., tuple[NDArray[np.intp], NDArray[np.intp]]]


def _load_alone() -> Any | None:
    """scipy's compiled assignment module loaded by its file, or None without one."""
    if SCIPY_LSAP in sys.modules:
        return sys.modules[SCIPY_LSAP]
    spec = importlib.util.find_spec("scipy")  # finds the package, imports nothing
    if spec is None or spec.origin is None:
        return None
    folder = os.path.join(os.path.dirname(spec.origin), "optimize")
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = os.path.join(folder, "_lsap" + suffix)
        if os.path.isfile(path):
            found = importlib.util.spec_from_file_location(SCIPY_LSAP, path)
            if found is None or found.loader is None:
                return None
            module = importlib.util.module_from_spec(found)
            found.loader.exec_module(module)
            sys.modules[SCIPY_LSAP] = module
            return module
    return None


def assignment_solver() -> _Solver:
    """scipy's :func:`~scipy.optimize.linear_sum_assignment` function object.

    Loaded alone from scipy's compiled module when the installed scipy has it, else
    imported from ``scipy.optimize``; both are the same object once both are loaded.

    Examples
    --------
    >>> import scipy.optimize
    >>> assignment_solver() is scipy.optimize.linear_sum_assignment
    True
    """
    solver: _Solver | None = getattr(_load_alone(), "linear_sum_assignment", None)
    if solver is not None:
        return solver
    # scipy's layout differs from the one above: import it the documented way
    from scipy.optimize import linear_sum_assignment  # lazy: ~0.4 s

    return linear_sum_assignment


def linear_sum_assignment(
    cost: ArrayLike, maximize: bool = False
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """:func:`scipy.optimize.linear_sum_assignment`, without importing ``scipy.optimize``.

    Parameters
    ----------
    cost : array_like, shape (n, m)
        The cost matrix.
    maximize : bool, optional
        Maximise the sum instead.

    Returns
    -------
    rows, cols : ndarray
        scipy's answer, unchanged.

    Examples
    --------
    >>> rows, cols = linear_sum_assignment([[4, 1, 3], [2, 0, 5], [3, 2, 2]])
    >>> rows.tolist(), cols.tolist()
    ([0, 1, 2], [1, 0, 2])
    """
    return assignment_solver()(cost, maximize)
