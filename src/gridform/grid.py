"""The formation grid G, formations F and obstacle matrices O.

A formation grid has ``R x C`` cells addressed ``(row, col)``, zero-based, origin
at the top-left corner (standard matrix notation, as in the paper). For ``N``
agents the paper's grid is ``(2N+1) x (2N+1)`` with the center cell ``(N, N)``;
any size is allowed here.

A formation is given either as a binary *formation matrix* F of shape ``(R, C)``
(``F[i, j] = 1`` iff an agent is on cell ``(i, j)``) or as an ``(N, 2)`` integer
array of cells, one row per agent. The obstacle matrix O is a binary ``(R, C)``
matrix. Agents are numbered in row-major order when a formation comes as a
matrix, and in the given order when it comes as cells.

Named shapes (:func:`named_formation`) are laid out with the group heading
towards row 0 (up) and centered on the grid::

    v        line       column    wedge      diamond    box       circle
    ..o..    .....      ..o..     ..o..      ..o..      .ooo.     .ooo.
    .o.o.    ooooo      ..o..     .ooo.      .ooo.      .ooo.     o...o
    o...o    .....      ..o..     o....      ..o..      .oo..     .ooo.

(illustrations, not to scale). Formations also load from ASCII art
(:func:`parse_ascii`: ``'.'`` free, ``'#'`` obstacle, ``'o'`` agent) and from
``.npy`` files (:func:`load_formation`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ._checks import as_grid_shape, as_int, as_real_array
from ._decode import NPY_MAGIC, load_npy_bytes, read_input_bytes
from ._scipy_lsa import linear_sum_assignment
from ._typing import BoolGrid, Cells
from .exceptions import FileFormatError, InvalidFormationError, InvalidObstaclesError
from .limits import check_memory

if TYPE_CHECKING:
    from pathlib import Path

__all__ = [
    "FORMATION_NAMES",
    "as_cells",
    "as_obstacles",
    "cell_text",
    "check_shape",
    "default_grid_shape",
    "format_ascii",
    "formation_error",
    "load_formation",
    "named_formation",
    "off_grid",
    "parse_ascii",
    "shape_text",
    "to_matrix",
]

FORMATION_NAMES = ("v", "line", "column", "wedge", "diamond", "box", "circle")


def default_grid_shape(n_agents: int, dims: int = 2) -> tuple[int, ...]:
    """The paper's ``(2N+1) x (2N+1)`` grid shape for ``N`` agents (3-D: ``(2N+1)^3``).

    Parameters
    ----------
    n_agents : int
        The number of agents N.
    dims : {2, 3}
        The grid's dimension.

    Examples
    --------
    >>> default_grid_shape(5)
    (11, 11)
    >>> default_grid_shape(2, dims=3)
    (5, 5, 5)
    """
    as_int(n_agents, "n_agents", minimum=1, error=InvalidFormationError)
    if dims not in (2, 3):
        raise InvalidFormationError(f"dims must be 2 or 3, got {dims!r}")
    side = 2 * int(n_agents) + 1
    return (side,) * dims


def check_shape(shape: Any, name: str = "shape") -> tuple[int, ...]:
    """A grid shape: ``(R, C)`` or, 3-D, ``(L, R, C)``, positive integers.

    Parameters
    ----------
    shape : sequence of int
        The shape to check.
    name : str
        The argument's name in error messages.

    Examples
    --------
    >>> check_shape((2, 3, 4))
    (2, 3, 4)
    """
    return as_grid_shape(shape, name, error=InvalidFormationError)


def shape_text(shape: Sequence[int]) -> str:
    """The grid as its message names it: ``"2x3"``, ``"2x3x4"``.

    Parameters
    ----------
    shape : sequence of int
        The grid shape.

    Examples
    --------
    >>> shape_text((2, 3, 4))
    '2x3x4'
    """
    return "x".join(str(int(v)) for v in shape)


def cell_text(cell: Any) -> str:
    """One cell as messages write it: ``"(1, 2)"``, ``"(0, 1, 2)"``.

    Parameters
    ----------
    cell : sequence of int
        The cell.

    Examples
    --------
    >>> cell_text(np.array([0, 1, 2]))
    '(0, 1, 2)'
    """
    return "(" + ", ".join(str(int(v)) for v in cell) + ")"


def off_grid(cells: Cells, shape: Sequence[int]) -> NDArray[np.bool_]:
    """Which of the ``(K, D)`` cells lie outside the grid ``shape`` (of dimension D).

    Parameters
    ----------
    cells : (K, D) int array
        The cells.
    shape : sequence of int
        The grid shape, ``D`` sizes.

    Examples
    --------
    >>> off_grid(np.array([[0, 1], [2, 0]]), (2, 2)).tolist()
    [False, True]
    """
    return np.asarray(((cells < 0) | (cells >= np.asarray(shape, dtype=np.int64))).any(axis=1))


def _is_matrix(arr: NDArray[Any], shape: tuple[int, ...] | None) -> bool:
    """Is ``arr`` a formation matrix (else a list of cells)? 3-D arrays are (but not
    on a 2-D grid);
    an ``(N, 3)`` integer array is a list of cells on a 3-D grid, else (as an
    ``(N, k)`` array with ``k != 2``) a 2-D matrix."""
    if arr.ndim == 3:  # a 3-D matrix, unless the grid is 2-D
        return shape is None or len(shape) == 3
    if arr.ndim != 2:
        return False
    if shape is not None and len(shape) == 3:
        return False
    return arr.dtype == np.bool_ or arr.shape[1] != 2


def as_cells(
    formation: Any, shape: tuple[int, ...] | None = None, *, name: str = "formation"
) -> Cells:
    """Return a formation as an ``(N, 2)`` int array of ``(row, col)`` cells (3-D:
    ``(N, 3)`` of ``(layer, row, col)``).

    Parameters
    ----------
    formation : array_like
        A binary formation matrix F of shape ``(R, C)`` or ``(L, R, C)`` (agents in
        C order), or an ``(N, 2)`` (3-D: ``(N, 3)``) array of cells.
    shape : (int, int) or (int, int, int), optional
        The grid shape. Required to check cells given as an array of cells (and to
        read ``(N, 3)`` integers as 3-D cells: without a 3-D shape they are a 2-D
        matrix of three columns); a matrix must have this shape if it is given.
    name : str
        The argument's name, used in error messages.

    Raises
    ------
    InvalidFormationError
        Empty formation, duplicate cells, cells off the grid, non-binary matrix.

    Examples
    --------
    >>> F = np.array([[0, 1, 0], [1, 0, 0]])
    >>> as_cells(F).tolist()
    [[0, 1], [1, 0]]
    >>> as_cells([[1, 0, 2]], shape=(2, 2, 3)).tolist()
    [[1, 0, 2]]
    >>> as_cells([[2, 0]], shape=(2, 2))
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidFormationError: formation cell (2, 0) of agent 0 is off the 2x2 grid
    """
    arr = as_real_array(formation, name, error=InvalidFormationError)
    if shape is not None:
        shape = check_shape(shape)
    if _is_matrix(arr, shape):
        if shape is not None and arr.shape != shape:
            raise InvalidFormationError(
                f"{name} matrix has shape {arr.shape}, the grid is {shape_text(shape)}"
            )
        if not np.isin(arr, (0, 1)).all():
            raise InvalidFormationError(f"{name} matrix must be binary (0/1)")
        cells = np.argwhere(arr.astype(bool)).astype(np.int64)
    else:
        cells = _cell_list(arr, name, 3 if shape is not None and len(shape) == 3 else 2)
    if len(cells) == 0:
        raise InvalidFormationError(f"{name} has no agents")
    if shape is not None:
        bad = off_grid(cells, shape)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InvalidFormationError(
                f"{name} cell {cell_text(cells[k])} of agent {k} is off the "
                f"{shape_text(shape)} grid"
            )
    uniq, counts = np.unique(cells, axis=0, return_counts=True)
    if (counts > 1).any():
        cell = uniq[int(np.flatnonzero(counts > 1)[0])]
        agents = np.flatnonzero((cells == cell).all(axis=1)).tolist()
        raise InvalidFormationError(
            f"{name} has agents {agents} on the same cell {cell_text(cell)}"
        )
    return np.ascontiguousarray(cells)


def _cell_list(arr: NDArray[Any], name: str, dims: int) -> Cells:
    """An ``(N, dims)`` array of whole numbers as int64 cells (the grid not yet checked)."""
    if arr.size == 0:
        raise InvalidFormationError(f"{name} has no agents")
    if arr.ndim != 2 or arr.shape[1] != dims:
        matrix = "(R, C) matrix" if dims == 2 else "(L, R, C) matrix"
        raise InvalidFormationError(
            f"{name} must be a binary {matrix} or an (N, {dims}) array of cells, "
            f"got an array of shape {arr.shape}"
        )
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            raise InvalidFormationError(f"{name} cells must be integers")
        if np.abs(arr).max() >= 2.0**62:  # beyond int64: no grid is that large
            raise InvalidFormationError(f"{name} has a cell beyond 2**62: {np.abs(arr).max()}")
    return arr.astype(np.int64)


def as_obstacles(obstacles: Any, shape: tuple[int, ...], *, name: str = "obstacles") -> BoolGrid:
    """Return the obstacle matrix O as a boolean ``(R, C)`` (3-D: ``(L, R, C)``) array.

    ``None`` means no obstacles. A binary matrix must have the grid's shape; an
    ``(K, 2)`` (3-D: ``(K, 3)``) array (or list) of cells is also accepted.

    Parameters
    ----------
    obstacles : array_like or None
        A binary matrix of the grid's shape, an array or list of cells, or None.
    shape : (int, int) or (int, int, int)
        The grid shape.
    name : str
        The argument's name in error messages.

    Examples
    --------
    >>> as_obstacles([[0, 1]], (2, 3)).astype(int).tolist()
    [[0, 1, 0], [0, 0, 0]]
    >>> as_obstacles(None, (1, 2)).tolist()
    [[False, False]]
    >>> int(as_obstacles([[1, 0, 0]], (2, 1, 1)).sum())
    1
    """
    shape = check_shape(shape)
    if obstacles is None:
        return np.zeros(shape, dtype=bool)
    arr = np.asarray(obstacles)
    if arr.size == 0:
        return np.zeros(shape, dtype=bool)
    if arr.shape == shape:
        if arr.dtype != np.bool_ and not np.isin(arr, (0, 1)).all():
            raise InvalidObstaclesError(f"{name} matrix must be binary (0/1)")
        return arr.astype(bool)
    if arr.ndim == 2 and arr.shape[1] == len(shape):
        if not np.issubdtype(arr.dtype, np.integer):
            raise InvalidObstaclesError(f"{name} cells must be integers")
        bad = off_grid(arr, shape)
        if bad.any():
            cell = cell_text(arr[int(np.flatnonzero(bad)[0])])
            raise InvalidObstaclesError(f"{name} cell {cell} is off the {shape_text(shape)} grid")
        out = np.zeros(shape, dtype=bool)
        out[tuple(arr.T)] = True
        return out
    raise InvalidObstaclesError(
        f"{name} must be a binary matrix of the grid's shape {shape} or a (K, {len(shape)}) "
        f"array of cells, got an array of shape {arr.shape}"
    )


def to_matrix(cells: Any, shape: tuple[int, ...]) -> BoolGrid:
    """The binary formation matrix F of shape ``shape`` with agents on ``cells``.

    Parameters
    ----------
    cells : array_like
        ``(N, 2)`` cells ``(row, col)`` (3-D: ``(N, 3)``).
    shape : (int, int) or (int, int, int)
        The grid shape.

    Examples
    --------
    >>> to_matrix([[0, 0], [1, 2]], (2, 3)).astype(int).tolist()
    [[1, 0, 0], [0, 0, 1]]
    """
    c = as_cells(cells, shape)
    out = np.zeros(check_shape(shape), dtype=bool)
    out[tuple(c.T)] = True
    return out


def _offsets(name: str, n: int) -> list[tuple[int, int]]:
    """Cells of a named shape as offsets from an apex or center, before centering."""
    if name == "v":
        out = [(0, 0)]
        k = 1
        while len(out) < n:
            out.append((k, -k))
            if len(out) < n:
                out.append((k, k))
            k += 1
        return out
    if name == "line":
        return [(0, j) for j in range(n)]
    if name == "column":
        return [(i, 0) for i in range(n)]
    if name == "wedge":
        out = []
        r = 0
        while len(out) < n:
            for j in sorted(range(-r, r + 1), key=lambda x: (abs(x), x)):
                if len(out) < n:
                    out.append((r, j))
            r += 1
        return out
    if name == "diamond":
        out = [(0, 0)]
        d = 1
        while len(out) < n:
            ring = [
                (i, j) for i in range(-d, d + 1) for j in range(-d, d + 1) if abs(i) + abs(j) == d
            ]
            ring.sort(key=lambda p: math.atan2(p[1], -p[0]) % (2 * math.pi))
            out.extend(ring[: n - len(out)])
            d += 1
        return out
    if name == "box":
        side = math.ceil(math.sqrt(n))
        return [(k // side, k % side) for k in range(n)]
    if name == "circle":
        if n == 1:
            return [(0, 0)]
        r = 1
        while True:
            ring = [
                (i, j)
                for i in range(-r - 1, r + 2)
                for j in range(-r - 1, r + 2)
                if round(math.hypot(i, j)) == r
            ]
            if len(ring) >= n:
                break
            r += 1
        ring.sort(key=lambda p: math.atan2(p[1], -p[0]) % (2 * math.pi))
        pick = [ring[(k * len(ring)) // n] for k in range(n)]
        return pick
    raise InvalidFormationError(
        f"unknown formation name {name!r}; known names: {', '.join(FORMATION_NAMES)}"
    )


def named_formation(name: str, n_agents: int, shape: tuple[int, ...] | None = None) -> Cells:
    """Cells of a named formation of ``n_agents`` agents centered on the grid.

    Parameters
    ----------
    name : {'v', 'line', 'column', 'wedge', 'diamond', 'box', 'circle'}
        ``v`` is the paper's V: apex in front (towards row 0), two diagonal arms.
    n_agents : int
        Number of agents N.
    shape : (int, int), optional
        Grid shape; default the paper's ``(2N+1, 2N+1)``.

    Returns
    -------
    Cells
        ``(N, 2)`` cells in the shape's own order (apex first for ``v``).

    Raises
    ------
    InvalidFormationError
        Unknown name, or the shape does not fit the grid.

    Examples
    --------
    >>> named_formation("v", 5).tolist()
    [[4, 5], [5, 4], [5, 6], [6, 3], [6, 7]]
    >>> named_formation("line", 3).tolist()
    [[3, 2], [3, 3], [3, 4]]
    """
    if not isinstance(name, str):
        raise InvalidFormationError(f"shape name must be a string, got {name!r}")
    grid = default_grid_shape(n_agents) if shape is None else check_shape(shape)
    if len(grid) != 2:
        raise InvalidFormationError(f"named formations are 2-D here; got the grid {grid}")

    # the offsets are built agent by agent: refuse absurd counts before the loop
    check_memory(64 * int(n_agents), what=f"a {name!r} formation of {n_agents} agents")
    offs = np.array(_offsets(name.lower(), int(n_agents)), dtype=np.int64)
    lo, hi = offs.min(axis=0), offs.max(axis=0)
    center = np.array([(grid[0] - 1) // 2, (grid[1] - 1) // 2])
    cells = offs - (lo + hi) // 2 + center
    if (cells < 0).any() or (cells[:, 0] >= grid[0]).any() or (cells[:, 1] >= grid[1]).any():
        raise InvalidFormationError(
            f"shape {name!r} of {n_agents} agents does not fit the {grid[0]}x{grid[1]} grid"
        )
    return cells


def parse_ascii(text: str) -> tuple[tuple[int, int], BoolGrid, Cells]:
    """Read a grid from ASCII art: ``'.'`` free, ``'#'`` obstacle, ``'o'`` agent.

    Blank lines at either end are ignored; every other line is one grid row and all
    rows must have the same length.

    Parameters
    ----------
    text : str
        The picture, one line per grid row.

    Returns
    -------
    shape : (int, int)
    obstacles : BoolGrid
    agents : Cells
        Agents in row-major order.

    Examples
    --------
    >>> shape, O, F = parse_ascii('''
    ... o.#
    ... .o.
    ... ''')
    >>> shape, O.astype(int).tolist(), F.tolist()
    ((2, 3), [[0, 0, 1], [0, 0, 0]], [[0, 0], [1, 1]])
    """
    lines = [ln.strip() for ln in text.strip("\n").splitlines()]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    if not lines:
        raise InvalidFormationError("ascii grid is empty")
    width = len(lines[0])
    for i, ln in enumerate(lines):
        if len(ln) != width:
            raise InvalidFormationError(
                f"ascii grid row {i} has {len(ln)} characters, row 0 has {width}"
            )
        bad = set(ln) - set(".#o")
        if bad:
            raise InvalidFormationError(
                f"ascii grid row {i} has unknown character {sorted(bad)[0]!r} (use '.', '#', 'o')"
            )
    chars = np.array([list(ln) for ln in lines])
    obstacles = chars == "#"
    agents = np.argwhere(chars == "o").astype(np.int64)
    return (len(lines), width), obstacles, agents


def format_ascii(
    shape: tuple[int, int], obstacles: Any = None, agents: Sequence[Sequence[int]] | Any = ()
) -> str:
    """Draw a grid as ASCII art, the inverse of :func:`parse_ascii`.

    Parameters
    ----------
    shape : (int, int)
        The grid shape ``(R, C)``.
    obstacles : array_like, optional
        Obstacle matrix or cells (see :func:`as_obstacles`).
    agents : array_like
        ``(N, 2)`` agent cells.

    Examples
    --------
    >>> print(format_ascii((2, 3), [[0, 2]], [[0, 0], [1, 1]]))
    o.#
    .o.
    """
    grid = check_shape(shape)
    chars = np.full(grid, ".")
    chars[as_obstacles(obstacles, grid)] = "#"
    a = np.asarray(agents, dtype=np.int64).reshape(-1, 2)
    chars[tuple(a.T)] = "o"
    return "\n".join("".join(row) for row in chars)


def load_formation(path: str | Path, shape: tuple[int, int] | None = None) -> Cells:
    """Load a formation from a ``.npy`` file (a binary matrix or ``(N, 2)`` cells).

    A file that does not start with the ``.npy`` magic bytes is read as ASCII art
    (:func:`parse_ascii`; its ``'o'`` cells are the formation, its shape the grid's
    unless ``shape`` is given).

    Parameters
    ----------
    path : str or Path
        The ``.npy`` file, or an ASCII grid.
    shape : (int, int), optional
        The grid shape, to check the cells against.

    Raises
    ------
    FileFormatError
        The file is neither a readable ``.npy`` array (no pickled objects are
        loaded) nor an ASCII grid, is a directory, or its cells are not a formation
        on ``shape``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "f.txt"
    >>> _ = p.write_text("o.\\n.o\\n")
    >>> load_formation(p).tolist()
    [[0, 0], [1, 1]]
    """
    from pathlib import Path

    p = Path(path)
    data = read_input_bytes(p)
    if not data.startswith(NPY_MAGIC):
        try:
            text = data.decode("utf-8-sig")
            ascii_shape, _, agents = parse_ascii(text)
        except (UnicodeDecodeError, InvalidFormationError):
            raise FileFormatError(
                f"cannot read formation file {str(p)!r}: neither a .npy array nor an ASCII "
                "grid ('.' free, '#' obstacle, 'o' agent)"
            ) from None
        return _file_cells(agents, shape or ascii_shape, p)
    arr = load_npy_bytes(data, f"cannot read formation file {str(p)!r}")
    return _file_cells(arr, shape, p)


def _file_cells(arr: Any, shape: tuple[int, int] | None, p: Path) -> Cells:
    try:
        return as_cells(arr, shape, name=f"formation in {p.name}")
    except InvalidFormationError as exc:
        raise FileFormatError(str(exc)) from None


def formation_error(positions: Any, desired: Any) -> tuple[int, int]:
    """How far the agents are from a formation: ``(off, deviation)``.

    ``off`` is the number of desired cells no agent holds; ``deviation`` the least
    total L1 distance of moving the agents onto the desired cells, one agent a
    cell (Kuhn–Munkres). Both are 0 exactly when the formation is restored. The
    controller's :class:`~gridform.controller.StepMetrics`, the world
    simulation's per-step rows and the run pictures all report these two.

    Parameters
    ----------
    positions : array_like of int, shape (N, 2) or (N, 3)
        The agents' cells.
    desired : array_like of int, the shape of ``positions``
        The desired cells, in the same frame.

    Returns
    -------
    (int, int)

    Examples
    --------
    >>> formation_error([[0, 0], [0, 3]], [[0, 0], [0, 1]])
    (1, 2)
    >>> formation_error([[1, 0, 0], [0, 0, 1]], [[0, 0, 0], [0, 0, 1]])
    (1, 1)
    """
    pos = np.asarray(positions, dtype=np.int64)
    dims = pos.shape[-1] if pos.ndim == 2 else 2  # (N, 2) or (N, 3) cells
    pos = pos.reshape(-1, dims)
    want = np.asarray(desired, dtype=np.int64).reshape(-1, dims)
    held = {tuple(int(v) for v in cell) for cell in pos}
    off = sum(tuple(int(v) for v in cell) not in held for cell in want)
    cost = np.abs(pos[:, None, :] - want[None, :, :]).sum(axis=2)
    rows, cols = linear_sum_assignment(cost)
    return int(off), int(cost[rows, cols].sum())
