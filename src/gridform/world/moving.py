"""Moving obstacles: scripted cells (or footprints) that move through the world.

Design. A :class:`MovingObstacle` is an *anchor* path over obstacle steps
``l = 0, 1, ...`` plus a *footprint*, a set of ``(drow, dcol)`` offsets from the anchor
(default the single cell ``(0, 0)``). At step ``l`` it occupies the world cells
``anchor(l) + footprint`` that lie inside the world (cells off the map are simply not
there: an obstacle may enter and leave the world). The anchor comes either

* from a scripted path, one cell per step (:meth:`MovingObstacle.from_path`);
  after the last entry it stays where it is (``after="stay"``), disappears
  (``after="vanish"``) or starts the path again (``after="loop"``, the last and
  first cells must then be neighbours); or
* from a start cell and a constant velocity ``(drow, dcol)`` with each component
  in ``{-1, 0, 1}`` (:meth:`MovingObstacle.from_velocity`), optionally for a
  limited number of steps.

Within one obstacle step a cell moves at most to one of its 8 neighbours (the
paper's assumption, Sec. IV)::

    x x x
    x o x      o may stay or go to any x between two steps
    x x x

Paths that break this rule are rejected with an error naming the obstacle and
the step.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._checks import is_integer
from .._typing import BoolGrid, Cells
from ..exceptions import InvalidInputError

__all__ = ["MovingObstacle", "moving_cells", "moving_occupancy"]

_AFTER = ("stay", "vanish", "loop")


def _int_cells(value: Any, what: str) -> Cells:
    arr = np.asarray(value)
    if arr.dtype == object or arr.size == 0:
        raise InvalidInputError(
            f"{what} must be a non-empty list of [row, col] cells, got {value!r}"
        )
    arr = arr.reshape(-1, 2) if arr.ndim == 1 and arr.size == 2 else arr
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidInputError(f"{what} must be a list of [row, col] cells, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.issubdtype(arr.dtype, np.number) or not np.all(arr == np.round(arr)):
            raise InvalidInputError(f"{what} cells must be integers, got {value!r}")
    return np.ascontiguousarray(arr.astype(np.int64))


@dataclass(frozen=True, eq=False)
class MovingObstacle:
    """One moving obstacle: an anchor path over obstacle steps and a footprint.

    Build it with :meth:`from_path` or :meth:`from_velocity`; they validate.

    Attributes
    ----------
    name : str
        Used in error messages and run files.
    anchors : Cells
        ``(L, 2)`` anchor cell at steps ``0..L-1`` (scripted) or ``(1, 2)`` start
        cell (velocity).
    footprint : Cells
        ``(K, 2)`` offsets from the anchor occupied by the obstacle.
    velocity : (int, int) or None
        Constant velocity per step, or ``None`` for a scripted path.
    steps : int or None
        With a velocity: move for this many steps and then stay (``None`` = forever).
    after : {'stay', 'vanish', 'loop'}
        What a scripted obstacle does after its last path cell.
    start_step : int
        The obstacle appears at this step (absent before; its path starts here).

    Examples
    --------
    >>> ob = MovingObstacle.from_velocity((0, 0), (1, 1), footprint=[(0, 0), (0, 1)])
    >>> ob.cells_at(2).tolist()
    [[2, 2], [2, 3]]
    >>> MovingObstacle.from_path([(0, 0), (0, 1), (0, 3)], name="cart")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gridform.exceptions.InvalidInputError: moving obstacle 'cart' jumps from (0, 1) at step 1 ...
    """

    name: str
    anchors: Cells
    footprint: Cells = field(default_factory=lambda: np.zeros((1, 2), dtype=np.int64))
    velocity: tuple[int, int] | None = None
    steps: int | None = None
    after: Literal["stay", "vanish", "loop"] = "stay"
    start_step: int = 0

    @classmethod
    def from_path(
        cls,
        path: Any,
        *,
        footprint: Any = None,
        name: str = "obstacle",
        after: str = "stay",
        start_step: int = 0,
    ) -> MovingObstacle:
        """A scripted obstacle: ``path[l]`` is its anchor at step ``start_step + l``.

        Parameters
        ----------
        path : sequence of (int, int)
            World anchor cells, one per obstacle step; each an 8-neighbour of the one
            before (or the same cell).
        footprint : sequence of (int, int), optional
            Offsets from the anchor that the obstacle occupies (default: the anchor only).
        name : str
            Used in error messages and run files.
        after : {'stay', 'vanish', 'loop'}
            What the obstacle does after its last path cell.
        start_step : int
            The obstacle step at which it appears.

        Raises
        ------
        InvalidInputError
            A path entry more than one 8-neighbour from the one before (the message
            names the obstacle and the step), a bad ``after`` or ``footprint``.

        Examples
        --------
        >>> ob = MovingObstacle.from_path([(1, 1), (1, 2)], after="vanish")
        >>> ob.cells_at(1).tolist(), ob.cells_at(2).tolist()
        ([[1, 2]], [])
        """
        name = str(name)
        cells = _int_cells(path, f"path of moving obstacle {name!r}")
        if after not in _AFTER:
            raise InvalidInputError(
                f"after of moving obstacle {name!r} must be one of {_AFTER}, got {after!r}"
            )
        steps = cells if after != "loop" else np.vstack([cells, cells[:1]])
        jump = np.abs(np.diff(steps, axis=0)).max(axis=1) > 1 if len(steps) > 1 else np.zeros(0)
        if jump.any():
            k = int(np.flatnonzero(jump)[0])
            a, b = tuple(int(v) for v in steps[k]), tuple(int(v) for v in steps[k + 1])
            where = f"step {k + 1}" if k + 1 < len(cells) else "the loop back to step 0"
            raise InvalidInputError(
                f"moving obstacle {name!r} jumps from {a} at step {k} to {b} at {where}; "
                "it may move at most to one of its 8 neighbours per step"
            )
        return cls(
            name=name,
            anchors=cells,
            footprint=_footprint(footprint, name),
            after=after,  # type: ignore[arg-type]
            start_step=_start(start_step, name),
        )

    @classmethod
    def from_velocity(
        cls,
        start: Any,
        velocity: Any,
        *,
        steps: int | None = None,
        footprint: Any = None,
        name: str = "obstacle",
        start_step: int = 0,
    ) -> MovingObstacle:
        """An obstacle moving with a constant ``velocity`` from ``start``.

        Parameters
        ----------
        start : (int, int)
            World anchor cell at ``start_step``.
        velocity : (int, int)
            ``(drow, dcol)`` per obstacle step, each component -1, 0 or 1.
        steps : int, optional
            Move for this many steps and then stay (default: forever).
        footprint : sequence of (int, int), optional
            Offsets from the anchor that the obstacle occupies (default: the anchor only).
        name : str
            Used in error messages and run files.
        start_step : int
            The obstacle step at which it appears.

        Raises
        ------
        InvalidInputError
            A velocity component outside ``{-1, 0, 1}`` (a cell may move at most to
            one of its 8 neighbours per step), a negative ``steps``.

        Examples
        --------
        >>> MovingObstacle.from_velocity((5, 0), (0, 1), steps=2).cells_at(9).tolist()
        [[5, 2]]
        """
        name = str(name)
        s = _int_cells(start, f"start of moving obstacle {name!r}")
        if len(s) != 1:
            raise InvalidInputError(f"start of moving obstacle {name!r} must be one cell")
        v = _int_cells(velocity, f"velocity of moving obstacle {name!r}")
        if len(v) != 1:
            raise InvalidInputError(f"velocity of moving obstacle {name!r} must be one pair")
        if np.abs(v).max() > 1:
            raise InvalidInputError(
                f"velocity of moving obstacle {name!r} is {tuple(int(x) for x in v[0])}; "
                "components must be -1, 0 or 1 (at most one of the 8 neighbours per step)"
            )
        if steps is not None:
            if not is_integer(steps) or steps < 0:
                raise InvalidInputError(
                    f"steps of moving obstacle {name!r} must be a non-negative integer, "
                    f"got {steps!r}"
                )
            steps = int(steps)
        return cls(
            name=name,
            anchors=s,
            footprint=_footprint(footprint, name),
            velocity=(int(v[0, 0]), int(v[0, 1])),
            steps=steps,
            start_step=_start(start_step, name),
        )

    def anchor_at(self, step: int) -> tuple[int, int] | None:
        """The anchor cell at obstacle step ``step`` (``None`` when absent).

        Parameters
        ----------
        step : int
            The obstacle step.
        """
        k = int(step) - self.start_step
        if k < 0:
            return None
        if self.velocity is not None:
            if self.steps is not None:
                k = min(k, self.steps)
            r, c = self.anchors[0]
            return (int(r + k * self.velocity[0]), int(c + k * self.velocity[1]))
        n = len(self.anchors)
        if k >= n:
            if self.after == "vanish":
                return None
            k = k % n if self.after == "loop" else n - 1
        return (int(self.anchors[k, 0]), int(self.anchors[k, 1]))

    def cells_at(self, step: int, world_shape: tuple[int, int] | None = None) -> Cells:
        """World cells occupied at ``step``, ``(K, 2)``; clipped to the world if given.

        Parameters
        ----------
        step : int
            The obstacle step.
        world_shape : (int, int), optional
            The world's shape, to clip to.
        """
        a = self.anchor_at(step)
        if a is None:
            return np.zeros((0, 2), dtype=np.int64)
        cells = self.footprint + np.array(a, dtype=np.int64)
        if world_shape is not None:
            h, w = world_shape
            inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
            cells = cells[inside]
        return cells

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (the scenario file's keys)."""
        out: dict[str, Any] = {"name": self.name}
        if self.velocity is not None:
            out["start"] = self.anchors[0].tolist()
            out["velocity"] = list(self.velocity)
            if self.steps is not None:
                out["steps"] = self.steps
        else:
            out["path"] = self.anchors.tolist()
            out["after"] = self.after
        out["footprint"] = self.footprint.tolist()
        if self.start_step:
            out["start_step"] = self.start_step
        return out


def _footprint(footprint: Any, name: str) -> Cells:
    if footprint is None:
        return np.zeros((1, 2), dtype=np.int64)
    cells = _int_cells(footprint, f"footprint of moving obstacle {name!r}")
    if len(np.unique(cells, axis=0)) != len(cells):
        raise InvalidInputError(f"footprint of moving obstacle {name!r} repeats a cell")
    return cells


def _start(start_step: Any, name: str) -> int:
    if not is_integer(start_step):
        raise InvalidInputError(
            f"start_step of moving obstacle {name!r} must be an integer, got {start_step!r}"
        )
    if start_step < 0:
        raise InvalidInputError(
            f"start_step of moving obstacle {name!r} must be >= 0, got {start_step}"
        )
    return int(start_step)


def moving_cells(
    obstacles: Iterable[MovingObstacle], step: int, world_shape: tuple[int, int]
) -> Cells:
    """All world cells held by moving obstacles at ``step`` (unique, sorted), ``(K, 2)``.

    Parameters
    ----------
    obstacles : iterable of MovingObstacle
        The moving obstacles.
    step : int
        The obstacle step.
    world_shape : (int, int)
        The world's shape; cells outside it are dropped.

    Examples
    --------
    >>> obs = [MovingObstacle.from_velocity((0, 0), (0, 1)),
    ...        MovingObstacle.from_path([(2, 2), (1, 1)])]
    >>> moving_cells(obs, 1, (3, 3)).tolist()
    [[0, 1], [1, 1]]
    """
    parts = [ob.cells_at(step, world_shape) for ob in obstacles]
    if not parts:
        return np.zeros((0, 2), dtype=np.int64)
    cells = np.vstack(parts)
    if len(cells) == 0:
        return cells.reshape(0, 2)
    return np.unique(cells, axis=0)


def moving_occupancy(
    obstacles: Sequence[MovingObstacle], step: int, world_shape: tuple[int, int]
) -> BoolGrid:
    """The world's moving-obstacle matrix at ``step``: ``True`` where one is.

    Parameters
    ----------
    obstacles : sequence of MovingObstacle
        The moving obstacles.
    step : int
        The obstacle step.
    world_shape : (int, int)
        The world's shape.

    Examples
    --------
    >>> moving_occupancy([MovingObstacle.from_velocity((0, 0), (1, 0))], 1, (2, 2)).tolist()
    [[False, False], [True, False]]
    """
    out = np.zeros(world_shape, dtype=bool)
    cells = moving_cells(obstacles, step, world_shape)
    if len(cells):
        out[cells[:, 0], cells[:, 1]] = True
    return out
