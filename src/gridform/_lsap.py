"""The linear sum assignment of small square matrices in numpy, without scipy.optimize.

Design. :func:`scipy.optimize.linear_sum_assignment` is the assignment of every
dense path, but importing ``scipy.optimize`` takes about 0.13 s (it pulls in
``scipy.sparse``, ``scipy.linalg``, ``scipy.special``, ...), several times what
assigning 100 agents takes. :func:`linear_sum_assignment` here is the same
algorithm — the shortest augmenting path method (Jonker–Volgenant, in Crouse's
form, as in scipy's ``rectangular_lsap.cpp``) — with the loop over the columns
vectorised: the same arithmetic in the same order, the same scan order of the
remaining columns and the same tie rule (among equally short paths, one that
ends at a free column), so it returns scipy's assignment, not just one as good
(tests/test_lsap.py compares them on random matrices with ties and ``inf``).
Each augmentation costs O(n) numpy calls on rows of n, so it is meant for small n
(:data:`gridform.assignment.NUMPY_ASSIGNMENT_MAX`); lap's LAPJV was measured
too and refused: it takes entries >= 1e6 (its ``LARGE``) as infinite, and gave a
wrong 2x2 assignment with 1e12 entries, while the tie-breaking weights of
:func:`gridform.assignment.assign_targets` reach 1e15.

This module is private: :func:`gridform.assignment.assign_targets` runs it on every
square matrix of at most ``NUMPY_ASSIGNMENT_MAX`` rows (by the size alone), scipy above.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["linear_sum_assignment"]


def linear_sum_assignment(cost: NDArray[np.float64]) -> NDArray[np.int64]:
    """A min-sum assignment of a square matrix: ``perm[row]`` is the column of row.

    ``inf`` entries are forbidden pairs.

    Raises
    ------
    ValueError
        The matrix holds NaN or ``-inf``, or no assignment of finite cost exists
        (as scipy does).

    Examples
    --------
    >>> linear_sum_assignment(np.array([[4.0, 1.0, 3.0], [2.0, 0.0, 5.0], [3.0, 2.0, 2.0]]))
    array([1, 0, 2])
    >>> linear_sum_assignment(np.array([[1.0, np.inf], [2.0, np.inf]]))
    Traceback (most recent call last):
    ...
    ValueError: cost matrix is infeasible
    """
    c = np.asarray(cost, dtype=np.float64)
    n = c.shape[0]
    if c.ndim != 2 or c.shape[1] != n:
        raise ValueError(f"cost must be a square matrix, got shape {c.shape}")
    if np.isnan(c).any() or np.isneginf(c).any():
        raise ValueError("matrix contains invalid numeric entries")
    u = np.zeros(n)
    v = np.zeros(n)
    col4row = np.full(n, -1, dtype=np.int64)
    row4col = np.full(n, -1, dtype=np.int64)
    for cur in range(n):
        sink, min_val, shortest, path, sr, sc = _shortest_path(c, u, v, row4col, cur)
        if sink < 0:
            raise ValueError("cost matrix is infeasible")
        # the duals, as scipy updates them
        u[cur] += min_val
        rows = np.flatnonzero(sr)
        rows = rows[rows != cur]
        u[rows] += min_val - shortest[col4row[rows]]
        v[sc] -= min_val - shortest[sc]
        j = sink
        while True:  # flip the path back to cur
            i = int(path[j])
            row4col[j] = i
            col4row[i], j = j, int(col4row[i])
            if i == cur:
                break
    return col4row


def _shortest_path(
    c: NDArray[np.float64],
    u: NDArray[np.float64],
    v: NDArray[np.float64],
    row4col: NDArray[np.int64],
    cur: int,
) -> tuple[
    int, float, NDArray[np.float64], NDArray[np.int64], NDArray[np.bool_], NDArray[np.bool_]
]:
    """Dijkstra over the reduced costs from row ``cur`` to a free column (hot loop)."""
    n = c.shape[0]
    shortest = np.full(n, np.inf)
    path = np.full(n, -1, dtype=np.int64)
    sr = np.zeros(n, dtype=bool)
    sc = np.zeros(n, dtype=bool)
    remaining = np.arange(n - 1, -1, -1, dtype=np.int64)  # scipy's order (reversed)
    left = n
    min_val = 0.0
    i = cur
    while True:
        sr[i] = True
        rem = remaining[:left]
        r = min_val + c[i, rem] - u[i] - v[rem]
        better = r < shortest[rem]
        shortest[rem[better]] = r[better]
        path[rem[better]] = i
        vals = shortest[rem]
        lowest = float(vals.min())
        if lowest == np.inf:
            return -1, lowest, shortest, path, sr, sc
        tied = vals == lowest
        free = np.flatnonzero(tied & (row4col[rem] < 0))
        # scipy's scan keeps the first minimum, or a later equal one on a free column
        index = int(free[-1]) if len(free) else int(np.argmax(tied))
        min_val = lowest
        j = int(rem[index])
        sc[j] = True
        left -= 1
        remaining[index] = remaining[left]
        if row4col[j] < 0:
            return j, min_val, shortest, path, sr, sc
        i = int(row4col[j])
