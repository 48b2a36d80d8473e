"""The evasion formation F_e: Algorithm 2 (EvasionFormation) and FindFree.

Section IV-B of the paper, step 2 of the evasion strategy ("generate new formation
target positions in the obstacle-free space"). :func:`evasion_formation` is
Algorithm 2 on one screen:

1. ``F_e := F`` -- start from the *desired* formation F, so an agent whose
   designated cell is not threatened keeps (or gets back) that cell: deviations
   are never larger than needed, and the formation is restored as soon as the
   obstacles have passed.
2. ``O_all := O(l) | O(l+1)``, the cells occupied now *or* next.
3. Segment O(l) and O(l+1), match them and compute the motion gradients
   (:mod:`gridform.obstacles`).
4. For every next obstacle O_q(l+1) (with its matched O_p(l), if any): every cell
   of F on ``O_q(l+1) | O_p(l)`` is threatened; remove it from F_e and add instead
   ``FindFree(i, j, O_all, Δi_q, Δj_q, F_e)``.

:func:`find_free` looks for the first cell free of ``O_all`` and not yet in F_e,
in the order of :func:`search_order`:

* the lines through ``(i, j)`` perpendicular to the motion ``(Δi, Δj)``
  (:func:`perpendicular_directions`): for a moving obstacle the two directions
  ``(-Δj, Δi)`` and ``(Δj, -Δi)`` -- for the diagonal motion ``(1, 1)`` these are
  ``(-1, 1)`` and ``(1, -1)``, for ``(1, 0)`` they are ``(0, 1)`` and ``(0, -1)``;
  for a static obstacle ``(0, 0)`` all four axis directions up, left, down, right
  (for a moving one, the first direction is on the obstacle's left-hand side);
* phase 1, **towards the grid center**: along each direction, the cells that get
  strictly closer (Euclidean) to the grid center ``((R-1)/2, (C-1)/2)`` with every
  step, nearest first (ties between directions: the order above);
* phase 2, **towards the nearest edge, then the far edge**: the rest of each line
  -- the whole ray that points away from the center, and the part of the
  center-ward ray beyond the center -- one ray after the other, the ray ending at
  the nearest grid edge first (ties: the order above), nearest cell first;
* **fallback** when those lines hold no free cell: the free cell nearest to
  ``(i, j)`` in L1 distance, ties by Euclidean distance to the grid center, then
  row-major order. FindFree works on the matrix only; whether the cell can be
  reached is the transition's business (see :mod:`gridform.controller`, which
  passes unreachable cells in as ``blocked``).

If no free cell is left at all, :class:`~gridform.exceptions.NoFreeCellError`.

Findings (where this implementation deliberately reads the paper):

* **Line 2 of Algorithm 2** writes ``O_all := O(l) & O(l+1)`` (AND), but the text
  (and the safety argument) needs the cells occupied now *or* next: with AND, an
  agent could be sent to a cell an obstacle occupies at l+1 only. We use the union.
* **Left and merged obstacles.** Line 6 loops over the next obstacles only, so an
  F cell lying on an O(l) obstacle that no next obstacle is matched to (it leaves
  the grid, or it merged into one matched to another obstacle) would stay in F_e
  although O(l) covers it. We also relocate such cells, with the static search
  ``(0, 0)``.
* **Each threatened cell is relocated once.** When two next obstacles are matched
  to the same current one (a split), line 7's masks overlap; a cell is relocated
  by the first next obstacle (in index order) that threatens it, so F_e keeps
  exactly N cells.
* Threatened cells of one obstacle are relocated in row-major order.

Examples
--------
A 1-agent formation at the center of a 5x5 grid, an obstacle coming down column 2
(``(Δi, Δj) = (1, 0)``): the agent steps sideways; both sides are equally near the
center, and the tie goes to the first perpendicular ``(0, 1)`` (the obstacle's left).

>>> import numpy as np
>>> F = np.zeros((5, 5), dtype=bool); F[2, 2] = True
>>> O_now = np.zeros((5, 5), dtype=bool); O_now[1, 2] = True
>>> O_next = np.zeros((5, 5), dtype=bool); O_next[2, 2] = True
>>> np.argwhere(evasion_formation(F, O_now, O_next)).tolist()
[[2, 3]]
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._checks import as_int
from ._typing import BoolGrid, Coord
from .exceptions import InvalidFormationError, InvalidInputError, NoFreeCellError
from .obstacles import EPSILON, check_epsilon, match_obstacles, segment_masks

__all__ = [
    "evasion_formation",
    "find_free",
    "perpendicular_directions",
    "search_order",
]

_AXES: tuple[Coord, ...] = ((-1, 0), (0, -1), (1, 0), (0, 1))


def _check_gradient(di: Any, dj: Any) -> tuple[int, int]:
    out = []
    for name, v in (("di", di), ("dj", dj)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v not in (-1, 0, 1):
            raise InvalidInputError(f"{name} must be -1, 0 or 1, got {v!r}")
        out.append(int(v))
    return out[0], out[1]


def perpendicular_directions(di: int, dj: int) -> tuple[Coord, ...]:
    """Search directions perpendicular to an obstacle motion ``(Δi, Δj)``.

    Returns ``((-Δj, Δi), (Δj, -Δi))`` for a moving obstacle, and the four axis
    directions ``(up, left, down, right)`` for a static one ``(0, 0)``.

    Parameters
    ----------
    di, dj : int
        The obstacle's motion ``(Δi, Δj)``, each -1, 0 or 1 (eq. 8).

    Raises
    ------
    InvalidInputError
        ``di`` or ``dj`` is not -1, 0 or 1.

    Examples
    --------
    >>> perpendicular_directions(1, 1)
    ((-1, 1), (1, -1))
    >>> perpendicular_directions(1, 0)
    ((0, 1), (0, -1))
    >>> perpendicular_directions(0, 0)
    ((-1, 0), (0, -1), (1, 0), (0, 1))
    """
    di, dj = _check_gradient(di, dj)
    return _perpendiculars(di, dj)


def _perpendiculars(di: int, dj: int) -> tuple[Coord, ...]:
    if di == 0 and dj == 0:
        return _AXES
    return ((-dj, di), (dj, -di))


def search_order(i: int, j: int, di: int, dj: int, shape: tuple[int, int]) -> list[Coord]:
    """Cells FindFree examines, in order, before its nearest-cell fallback.

    Parameters
    ----------
    i, j : int
        The threatened cell ``(row, col)``, 0-based.
    di, dj : int
        The obstacle's motion ``(Δi, Δj)``, each -1, 0 or 1.
    shape : (int, int)
        Grid shape ``(R, C)``.

    Returns
    -------
    list of (int, int)
        Phase 1: cells on the perpendicular lines that approach the grid center,
        nearest first; phase 2: the rest of the lines, ray by ray, the ray ending
        at the nearest edge first. See the module docstring.

    Raises
    ------
    InvalidInputError
        Bad ``di``/``dj`` or a cell off the grid.

    Examples
    --------
    A cell left of the center of an 11x11 grid, obstacle moving down: first right
    (towards the center) up to the center, then left to the near edge, then on
    right beyond the center to the far edge.

    >>> search_order(5, 2, 1, 0, (11, 11))
    [(5, 3), (5, 4), (5, 5), (5, 1), (5, 0), (5, 6), (5, 7), (5, 8), (5, 9), (5, 10)]
    """
    di, dj = _check_gradient(di, dj)
    rows, cols = _check_cell(i, j, shape)
    return _search_order(int(i), int(j), di, dj, rows, cols)


def _check_cell(i: Any, j: Any, shape: Any) -> tuple[int, int]:
    try:
        rows, cols = (int(v) for v in shape)
    except (TypeError, ValueError):
        raise InvalidInputError(f"shape must be a pair (rows, cols), got {shape!r}") from None
    for name, v in (("i", i), ("j", j)):
        as_int(v, name)
    if not (0 <= i < rows and 0 <= j < cols):
        raise InvalidInputError(f"cell ({i}, {j}) is off the {rows}x{cols} grid")
    return rows, cols


def _search_order(i: int, j: int, di: int, dj: int, rows: int, cols: int) -> list[Coord]:
    ci, cj = (rows - 1) / 2.0, (cols - 1) / 2.0
    towards: list[tuple[int, int, Coord]] = []  # (k, direction index, cell)
    rests: list[tuple[int, int, list[Coord]]] = []  # (ray length, direction index, cells)
    for idx, (a, b) in enumerate(_perpendiculars(di, dj)):
        ray: list[Coord] = []
        k = 1
        while 0 <= i + k * a < rows and 0 <= j + k * b < cols:
            ray.append((i + k * a, j + k * b))
            k += 1
        # projection of the center on the line: step k is strictly closer than
        # step k-1 iff k < k* + 1/2
        kstar = ((ci - i) * a + (cj - j) * b) / float(a * a + b * b)
        n_towards = min(max(math.ceil(kstar + 0.5) - 1, 0), len(ray))
        towards.extend((k + 1, idx, cell) for k, cell in enumerate(ray[:n_towards]))
        rests.append((len(ray), idx, ray[n_towards:]))
    towards.sort(key=lambda t: (t[0], t[1]))
    rests.sort(key=lambda t: (t[0], t[1]))
    out = [cell for _, _, cell in towards]
    for _, _, cells in rests:
        out.extend(cells)
    return out


def find_free(i: int, j: int, O_all: Any, di: int, dj: int, F_e: Any) -> Coord:
    """FindFree of Algorithm 2: the evasion cell for the agent threatened at ``(i, j)``.

    Parameters
    ----------
    i, j : int
        The threatened cell, 0-based ``(row, col)``.
    O_all : array_like of bool, shape (R, C)
        Cells an agent must not take: O(l) | O(l+1) (plus any blocked cells).
    di, dj : int
        Motion ``(Δi, Δj)`` of the threatening obstacle, each -1, 0 or 1.
    F_e : array_like of bool, shape (R, C)
        The evasion formation built so far; its cells are taken.

    Returns
    -------
    (int, int)
        The first cell of :func:`search_order` free of ``O_all`` and ``F_e``, or
        else the nearest such cell (L1; ties by distance to the grid center, then
        row-major).

    Raises
    ------
    NoFreeCellError
        Every cell of the grid is in ``O_all`` or ``F_e``.
    InvalidInputError
        Malformed arguments.

    Examples
    --------
    >>> import numpy as np
    >>> O = np.zeros((5, 5), dtype=bool); O[2, 1:4] = True   # a wall through the middle
    >>> F_e = np.zeros((5, 5), dtype=bool)
    >>> find_free(2, 2, O, 0, 1, F_e)    # moving right: search up, then down
    (1, 2)
    >>> F_e[1, 2] = True                  # the whole upward ray comes first (a tie:
    >>> find_free(2, 2, O, 0, 1, F_e)     # (2, 2) is the center, both edges as near)
    (0, 2)
    >>> F_e[0, 2] = True
    >>> find_free(2, 2, O, 0, 1, F_e)
    (3, 2)
    """
    blocked = _as_matrix(O_all, "O_all", None)
    taken = _as_matrix(F_e, "F_e", blocked.shape)
    di, dj = _check_gradient(di, dj)
    _check_cell(i, j, blocked.shape)
    return _find_free(int(i), int(j), blocked | taken, di, dj)


def _as_matrix(M: Any, name: str, shape: tuple[int, ...] | None) -> BoolGrid:
    arr = np.asarray(M)
    if arr.dtype == object or arr.ndim != 2 or arr.size == 0:
        raise InvalidInputError(
            f"{name} must be a non-empty binary (R, C) matrix, got an array of shape {arr.shape}"
        )
    if shape is not None and arr.shape != shape:
        raise InvalidInputError(f"{name} has shape {arr.shape}, expected {shape}")
    if arr.dtype != np.bool_ and not np.isin(arr, (0, 1)).all():
        raise InvalidInputError(f"{name} matrix must be binary (0/1)")
    return arr.astype(bool)


def _find_free(i: int, j: int, unavailable: BoolGrid, di: int, dj: int) -> Coord:
    rows, cols = unavailable.shape
    for r, c in _search_order(i, j, di, dj, rows, cols):
        if not unavailable[r, c]:
            return (r, c)
    free = np.argwhere(~unavailable)
    if len(free) == 0:
        raise NoFreeCellError(
            f"no free cell left on the {rows}x{cols} grid for the agent threatened at "
            f"({i}, {j}): every cell is an obstacle (now or next) or taken"
        )
    ci, cj = (rows - 1) / 2.0, (cols - 1) / 2.0
    l1 = np.abs(free[:, 0] - i) + np.abs(free[:, 1] - j)
    center = (free[:, 0] - ci) ** 2 + (free[:, 1] - cj) ** 2
    # lexsort: last key is primary; row-major is free's own order (argwhere)
    k = int(np.lexsort((np.arange(len(free)), center, l1))[0])
    return (int(free[k, 0]), int(free[k, 1]))


def evasion_formation(
    F: Any,
    O_now: Any,
    O_next: Any,
    *,
    epsilon: float = EPSILON,
    blocked: Any = None,
) -> BoolGrid:
    """The evasion formation F_e of Algorithm 2 (EvasionFormation).

    Parameters
    ----------
    F : array_like of bool, shape (R, C)
        The desired formation matrix (N agents).
    O_now, O_next : array_like of bool, shape (R, C)
        Obstacle matrices O(l) and O(l+1).
    epsilon : float, default 1.5
        Matching threshold ε of eq. (7).
    blocked : array_like of bool, shape (R, C), optional
        Extra cells F_e must avoid (e.g. cells the agents cannot reach). Desired
        cells on them are relocated with the static search ``(0, 0)``.

    Returns
    -------
    BoolGrid
        F_e, with exactly N cells, none on ``O(l) | O(l+1) | blocked``. Cells of F
        that are not threatened are kept.

    Raises
    ------
    NoFreeCellError
        There are not enough free cells for all agents.
    InvalidFormationError, InvalidInputError
        Malformed arguments (F not binary, shapes differ, ...).

    Examples
    --------
    The paper's V of five agents on the 11x11 grid; an obstacle comes down column 4
    (``(Δi, Δj) = (1, 0)``) onto the left arm. The agent at ``(5, 4)`` steps aside
    perpendicular to the motion, towards the center, to ``(5, 5)``:

    >>> import numpy as np
    >>> from gridform.grid import named_formation, to_matrix
    >>> F = to_matrix(named_formation("v", 5), (11, 11))
    >>> O_now = np.zeros((11, 11), dtype=bool); O_now[4, 4] = True
    >>> O_next = np.zeros((11, 11), dtype=bool); O_next[5, 4] = True
    >>> np.argwhere(evasion_formation(F, O_now, O_next)).tolist()
    [[4, 5], [5, 5], [5, 6], [6, 3], [6, 7]]

    Once the obstacle has passed, ``F_e`` is ``F`` again:

    >>> O_gone = np.zeros((11, 11), dtype=bool)
    >>> bool((evasion_formation(F, O_gone, O_gone) == F).all())
    True
    """
    F_arr = np.asarray(F)
    if F_arr.ndim != 2 or F_arr.dtype == object or F_arr.size == 0:
        raise InvalidFormationError(
            f"F must be a binary (R, C) formation matrix, got an array of shape {F_arr.shape}"
        )
    if F_arr.dtype != np.bool_ and not np.isin(F_arr, (0, 1)).all():
        raise InvalidFormationError("F matrix must be binary (0/1)")
    F_b = F_arr.astype(bool)
    if not F_b.any():
        raise InvalidFormationError("F has no agents")
    shape = F_b.shape
    O_now = _as_matrix(O_now, "O_now", shape)
    O_next = _as_matrix(O_next, "O_next", shape)
    extra = (
        np.zeros(shape, dtype=bool) if blocked is None else _as_matrix(blocked, "blocked", shape)
    )
    eps = check_epsilon(epsilon)
    return _evasion_formation(F_b, O_now, O_next, extra, eps)


def _evasion_formation(
    F: BoolGrid, O_now: BoolGrid, O_next: BoolGrid, blocked: BoolGrid, epsilon: float
) -> BoolGrid:
    O_all = O_now | O_next | blocked  # the union; the paper's line 2 says '&'
    seg_now, seg_next = segment_masks(O_now), segment_masks(O_next)
    match = match_obstacles(seg_now, seg_next, epsilon)
    threats: list[tuple[BoolGrid, int, int]] = []
    for q, O_q in enumerate(seg_next):
        p = match.predecessor(q)
        mask = O_q if p is None else (O_q | seg_now[p])
        threats.append((mask, int(match.gradients[q, 0]), int(match.gradients[q, 1])))
    threats.extend((seg_now[p], 0, 0) for p in match.left)
    threats.append((blocked, 0, 0))
    F_e = F.copy()
    handled = np.zeros_like(F)
    for mask, di, dj in threats:
        for i, j in np.argwhere(F & mask & ~handled):
            handled[i, j] = True
            F_e[i, j] = False
            r, c = _find_free(int(i), int(j), O_all | F_e, di, dj)
            F_e[r, c] = True
    return F_e
