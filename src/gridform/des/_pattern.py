"""Boolean sparse matrices in numpy: the model's matrices as their non-zeros.

Every matrix of the DES model (``Fv, Fr, Sv, Sr, Fd, Sd`` and ``F, S``) is a 0/1
matrix with ``O(total path length)`` ones. :class:`BoolPattern` holds one as the
row and column of each one (no duplicates) and multiplies it with a vector by a
``numpy.bincount`` over them: the sparse matrix-vector product of
``scipy.sparse``, without importing it. The matrix engine runs eqs. (3)-(5) on
these; :meth:`BoolPattern.tocsr` gives the ``scipy.sparse`` matrix the model
shows its users (``DESModel.Fv`` etc.), built from the same ones, and a test
checks that every product agrees with scipy's.

(Importing ``scipy.sparse`` takes about 0.1 s, most of a small ``gridform solve``:
``docs/architecture.md``, "Import time".)

Examples
--------
>>> A = BoolPattern(np.array([0, 0, 1]), np.array([0, 2, 1]), (2, 3))
>>> A.toarray().astype(int).tolist()
[[1, 0, 1], [0, 1, 0]]
>>> (A @ np.array([False, True, True])).tolist()  # how many ones of each row meet b
[1, 1]
>>> (A.T @ np.array([2, 5])).tolist()
[2, 5, 2]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy import sparse

__all__ = ["BoolPattern", "hstack", "vstack"]


class BoolPattern:
    """A boolean sparse matrix: the ``(row, col)`` of each of its ones.

    Parameters
    ----------
    rows, cols : ndarray of int
        The row and column of each one; no pair twice.
    shape : (int, int)
        The matrix's shape.
    """

    __slots__ = ("cols", "rows", "shape")

    def __init__(
        self, rows: NDArray[np.int64], cols: NDArray[np.int64], shape: tuple[int, int]
    ) -> None:
        self.rows = np.asarray(rows, dtype=np.int64)
        self.cols = np.asarray(cols, dtype=np.int64)
        self.shape = (int(shape[0]), int(shape[1]))

    @property
    def nnz(self) -> int:
        """The number of ones."""
        return len(self.rows)

    @property
    def T(self) -> BoolPattern:
        """The transpose."""
        return BoolPattern(self.cols, self.rows, (self.shape[1], self.shape[0]))

    def __matmul__(self, vector: NDArray) -> NDArray[np.int64]:
        """The product with a vector: ``(A @ b)_i = sum_j A_ij b_j``, as int64.

        A boolean ``b`` counts the ones of each row that meet it (exact); an
        integer ``b`` is summed through ``bincount``'s float64 weights, exact up to
        ``2**53``, far beyond any model's counts.
        """
        b = np.asarray(vector)
        if b.dtype == np.bool_:
            return np.bincount(self.rows[b[self.cols]], minlength=self.shape[0])
        sums = np.bincount(self.rows, weights=b[self.cols], minlength=self.shape[0])
        return sums.astype(np.int64)

    def toarray(self) -> NDArray[np.bool_]:
        """The dense boolean matrix."""
        out = np.zeros(self.shape, dtype=bool)
        out[self.rows, self.cols] = True
        return out

    def tocsr(self) -> sparse.csr_matrix:
        """The same matrix as a boolean ``scipy.sparse.csr_matrix`` (imports scipy)."""
        from scipy import sparse

        data = np.ones(len(self.rows), dtype=bool)
        return sparse.csr_matrix((data, (self.rows, self.cols)), shape=self.shape)


def hstack(a: BoolPattern, b: BoolPattern) -> BoolPattern:
    """``[A B]``: ``b``'s columns after ``a``'s (same number of rows).

    Parameters
    ----------
    a, b : BoolPattern
        Matrices with the same number of rows.
    """
    rows = np.concatenate([a.rows, b.rows])
    cols = np.concatenate([a.cols, b.cols + a.shape[1]])
    return BoolPattern(rows, cols, (a.shape[0], a.shape[1] + b.shape[1]))


def vstack(a: BoolPattern, b: BoolPattern) -> BoolPattern:
    """``[A; B]``: ``b``'s rows under ``a``'s (same number of columns).

    Parameters
    ----------
    a, b : BoolPattern
        Matrices with the same number of columns.
    """
    rows = np.concatenate([a.rows, b.rows + a.shape[0]])
    cols = np.concatenate([a.cols, b.cols])
    return BoolPattern(rows, cols, (a.shape[0] + b.shape[0], a.shape[1]))
