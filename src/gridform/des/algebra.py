"""The and/or algebra of eqs. (3)–(5).

In and/or algebra a matrix "product" replaces multiplication by AND and addition
by OR; the paper writes it ``Δ`` and the matrix "sum" (element-wise OR) ``∇``; an
overline is element-wise NOT. With boolean sparse matrices:

* :func:`or_and` — ``(A Δ b)_i = OR_j (A_ij AND b_j)``, one sparse mat-vec;
* :func:`or_` — ``a ∇ b``, element-wise OR;
* :func:`not_` — the overline.

Eq. (3) then reads ``x = not_(or_(or_and(F, not_(m)), or_and(Fd, not_(u))))``:
a rule fires iff every job and resource it needs is available and it holds its
dispatching token. Eqs. (4)–(5) are ordinary integer updates.

Examples
--------
>>> from scipy import sparse
>>> A = sparse.csr_matrix(np.array([[1, 0, 1], [0, 1, 0]], dtype=bool))
>>> or_and(A, np.array([False, True, True])).tolist()
[True, True]
>>> or_and(A, np.array([True, False, False])).tolist()
[True, False]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy import sparse

__all__ = ["not_", "or_", "or_and"]


def or_and(a: sparse.spmatrix | NDArray[np.bool_], b: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The and/or product ``A Δ b`` of a boolean matrix and a boolean vector.

    Parameters
    ----------
    a : scipy.sparse matrix or ndarray of bool
        A boolean matrix ``A`` (rows x columns).
    b : ndarray of bool
        A boolean vector of length ``columns``.
    """
    if a.shape[1] == 0:
        return np.zeros(a.shape[0], dtype=bool)
    return np.asarray(a @ np.asarray(b, dtype=np.int32)).ravel() > 0


def or_(a: NDArray[np.bool_], b: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The and/or sum ``a ∇ b`` (element-wise OR).

    Parameters
    ----------
    a, b : ndarray of bool
        Boolean arrays of one shape.
    """
    return np.logical_or(a, b)


def not_(a: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Element-wise negation, the overline of eq. (3).

    Parameters
    ----------
    a : ndarray of bool
        A boolean vector or matrix.
    """
    return np.logical_not(a)
