"""Group navigation: the route of the formation grid's center through the world.

Design. The paper splits the problem in two (Sec. II): a higher level drives the
center cell of the formation grid towards the goal, and the formation controller
keeps the agents in formation around it. This module is the higher level. The
route is an 8-connected A* path over the free cells of the world, one cell per
obstacle step, with

* no corner cutting: a diagonal move is allowed only when both orthogonal
  neighbours it passes are free::

      a #        a may not go to b: the corner (0, 1) is blocked
      . b

* a cost that prefers wide passages. Each move costs its length (1 or sqrt 2)
  times ``1 + weight * max(0, clearance - d) / clearance``, where ``d`` is the
  Euclidean distance (:func:`scipy.ndimage.distance_transform_edt`) from the
  entered cell to the nearest blocked cell, cells outside the world counting as
  blocked (:func:`wall_distance`). Far from walls the cost is the plain length; in
  a one-cell corridor it is ``1 + weight * (clearance - 1) / clearance``. With the
  default ``weight = 4`` the group takes the widest way that exists unless it
  is much longer.

The octile distance is an admissible heuristic (every multiplier is >= 1), so the
route is optimal for this cost. Moving obstacles are ignored here: the formation
controller evades them.
"""

from __future__ import annotations

import heapq
import math
from typing import Any

import numpy as np

from .._checks import as_bool_grid
from .._typing import BoolGrid, Cells
from ..exceptions import InvalidInputError, NoRouteError

__all__ = ["plan_route", "route_cost_field", "wall_distance"]

_MOVES = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)]
_SQRT2 = math.sqrt(2.0)


def wall_distance(obstacles: BoolGrid) -> np.ndarray:
    """Euclidean distance of each cell to the nearest blocked cell or the world edge.

    A free cell next to a wall (or on the border) has distance 1; blocked cells 0.

    Parameters
    ----------
    obstacles : (H, W) bool ndarray
        True on blocked world cells.

    Examples
    --------
    >>> wall_distance(np.zeros((1, 3), dtype=bool)).tolist()
    [[1.0, 1.0, 1.0]]
    >>> wall_distance(np.zeros((5, 5), dtype=bool))[2, 2]
    np.float64(3.0)
    """
    from scipy import ndimage

    padded = np.pad(~as_bool_grid(obstacles, "obstacles"), 1, constant_values=False)
    return np.asarray(ndimage.distance_transform_edt(padded))[1:-1, 1:-1]


def route_cost_field(obstacles: BoolGrid, clearance: float, weight: float) -> np.ndarray:
    """The cost multiplier ``1 + weight * max(0, clearance - d) / clearance`` of each cell.

    Blocked cells get ``inf``.

    Parameters
    ----------
    obstacles : (H, W) bool ndarray
        True on blocked world cells.
    clearance : float
        Distance to the walls below which a cell costs more.
    weight : float
        The extra cost of a cell next to a wall.

    Examples
    --------
    >>> route_cost_field(np.array([[0, 0, 1]], dtype=bool), 2.0, 1.0).tolist()
    [[1.5, 1.5, inf]]
    """
    blocked = as_bool_grid(obstacles, "obstacles")
    d = wall_distance(blocked)
    field = 1.0 + weight * np.maximum(0.0, clearance - d) / clearance
    field[blocked] = np.inf
    return field


def _cell(value: Any, name: str, shape: tuple[int, int]) -> tuple[int, int]:
    arr = np.asarray(value)
    if arr.shape != (2,) or not np.issubdtype(arr.dtype, np.integer):
        raise InvalidInputError(f"{name} must be a (row, col) pair of integers, got {value!r}")
    r, c = int(arr[0]), int(arr[1])
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise InvalidInputError(f"{name} ({r}, {c}) is off the {shape[0]}x{shape[1]} world")
    return r, c


def plan_route(
    start: Any,
    goal: Any,
    obstacles: BoolGrid,
    *,
    clearance: float = 3.0,
    weight: float = 4.0,
) -> Cells:
    """The center's route from ``start`` to ``goal``: 8-connected A*, wide passages first.

    Parameters
    ----------
    start, goal : (int, int)
        World cells ``(row, col)``; both must be free.
    obstacles : BoolGrid
        The world, ``True`` = blocked (:func:`gridform.world.load_world`).
    clearance : float
        Wall distance from which a cell costs nothing extra (about the formation's
        half width).
    weight : float
        Extra cost factor of a cell touching a wall; 0 gives the plain shortest
        8-connected route.

    Returns
    -------
    Cells
        ``(K+1, 2)`` cells, ``route[0] == start``, ``route[-1] == goal``; each cell
        one of the 8 neighbours of the one before, without corner cutting.

    Raises
    ------
    InvalidInputError
        Start or goal off the world or blocked, bad ``clearance``/``weight``.
    NoRouteError
        The goal cannot be reached from the start.

    Examples
    --------
    >>> from gridform.world import parse_world_ascii
    >>> w = parse_world_ascii('''
    ... ....
    ... .##.
    ... ....
    ... ''')
    >>> plan_route((1, 0), (1, 3), w, weight=0).tolist()   # no cutting past '#'
    [[1, 0], [0, 0], [0, 1], [0, 2], [0, 3], [1, 3]]
    >>> plan_route((0, 0), (0, 2), np.array([[0, 1, 0]], dtype=bool))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridform.exceptions.NoRouteError: goal (0, 2) cannot be reached from start (0, 0): ...
    """
    world = as_bool_grid(obstacles, "obstacles")
    if world.size == 0:
        raise InvalidInputError(
            f"obstacles must be a non-empty 2-D matrix, got shape {world.shape}"
        )
    shape = (int(world.shape[0]), int(world.shape[1]))
    s = _cell(start, "start", shape)
    g = _cell(goal, "goal", shape)
    if world[s]:
        raise InvalidInputError(f"start {s} is a blocked cell of the world")
    if world[g]:
        raise InvalidInputError(f"goal {g} is a blocked cell of the world")
    if not (isinstance(clearance, (int, float)) and clearance > 0 and math.isfinite(clearance)):
        raise InvalidInputError(f"clearance must be a positive number, got {clearance!r}")
    if not (isinstance(weight, (int, float)) and weight >= 0 and math.isfinite(weight)):
        raise InvalidInputError(f"weight must be a non-negative number, got {weight!r}")
    field = route_cost_field(world, float(clearance), float(weight))
    return _astar(world, field, s, g)


def _astar(world: BoolGrid, field: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> Cells:
    rows, cols = world.shape
    free = ~world

    def h(r: int, c: int) -> float:
        dr, dc = abs(r - g[0]), abs(c - g[1])
        return max(dr, dc) + (_SQRT2 - 1.0) * min(dr, dc)

    best = {s: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    heap: list[tuple[float, float, int, int]] = [(h(*s), 0.0, s[0], s[1])]
    closed: set[tuple[int, int]] = set()
    while heap:
        _, cost, r, c = heapq.heappop(heap)
        if (r, c) in closed:
            continue
        if (r, c) == g:
            path = [g]
            while path[-1] != s:
                path.append(parent[path[-1]])
            return np.array(path[::-1], dtype=np.int64)
        closed.add((r, c))
        for dr, dc in _MOVES:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or not free[nr, nc]:
                continue
            if dr and dc:
                if not (free[r + dr, c] and free[r, c + dc]):
                    continue
                step = _SQRT2
            else:
                step = 1.0
            new = cost + step * float(field[nr, nc])
            if new < best.get((nr, nc), math.inf) - 1e-12:
                best[(nr, nc)] = new
                parent[(nr, nc)] = (r, c)
                heapq.heappush(heap, (new + h(nr, nc), new, nr, nc))
    raise NoRouteError(
        f"goal {g} cannot be reached from start {s}: no free 8-connected route "
        "(without corner cutting) joins them"
    )
