"""Type aliases that read like the paper.

``Coord`` is one cell ``(row, col)``; ``Cells`` an ``(N, 2)`` int array of cells,
one row per agent; ``BoolGrid`` a boolean ``(R, C)`` matrix such as a formation
matrix F or an obstacle matrix O; ``Trajectory`` an ``(T+1, N, 2)`` int array.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = ["BoolGrid", "Cells", "Coord", "RngLike", "Trajectory"]

Coord: TypeAlias = tuple[int, int]
Cells: TypeAlias = NDArray[np.int64]
BoolGrid: TypeAlias = NDArray[np.bool_]
Trajectory: TypeAlias = NDArray[np.int64]
# a string, so that importing gridform does not import numpy.random (~10 ms)
RngLike: TypeAlias = "int | np.random.Generator | None"
