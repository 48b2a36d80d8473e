"""The picture of one obstacle step, in the style of the paper's Figs. 1 and 2.

Design
------
One obstacle step ``l`` of the evasion (Algorithm 2) is shown on the formation
grid: the current obstacles O(l) as black squares, the predicted obstacles
O(l+1) as grey squares, the desired formation as outlined cells, each agent's
position before the step as a hollow disc and after the step as a filled disc
of its colour, its moves during the step as unit arrows, and the group heading
as a solid red line from the grid centre. The inputs are plain arrays; they
are checked once (:func:`gridform.grid.as_obstacles`, shapes of the
positions), then drawn with the helpers of :mod:`gridform.viz.transition`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidInputError
from ..grid import as_obstacles
from .transition import _agent_colors, _cells_image, _discs, _new_axes, _setup_grid_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["plot_step"]


def _positions(value: Any, name: str) -> np.ndarray:
    arr = np.asarray(value)
    if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.number):
        raise InvalidInputError(
            f"{name} must be an (N, 2) array of cells, got an array of shape {arr.shape}"
        )
    return arr.astype(np.int64)


def plot_step(
    positions_before: Any,
    trajectory: Any,
    O_now: Any,
    O_next: Any,
    ax: Axes | None = None,
    *,
    desired: Any = None,
    heading: Any = None,
) -> Axes:
    """Draw one obstacle step: O(l) black, O(l+1) grey, agents and their moves.

    Parameters
    ----------
    positions_before : (N, 2) array_like
        Agent cells ``(row, col)`` at the start of the step.
    trajectory : (T+1, N, 2) array_like or None
        The agents' cells at each move time of the step (``trajectory[0]``
        normally equals ``positions_before``); ``None`` draws no moves.
    O_now, O_next : (R, C) array_like
        The obstacle matrices O(l) and O(l+1) (or ``(K, 2)`` cells of the grid
        shape of ``O_now``, which must be a matrix).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure is made when omitted.
    desired : (N, 2) array_like, optional
        The desired formation, drawn as outlined cells.
    heading : (drow, dcol), optional
        The group heading, drawn as a red line from the grid centre.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    InvalidInputError
        Arrays of the wrong shape, or a zero heading.

    Examples
    --------
    >>> import numpy as np
    >>> from matplotlib.figure import Figure
    >>> O_now = np.zeros((5, 5), bool); O_now[0, 2] = True
    >>> O_next = np.zeros((5, 5), bool); O_next[1, 2] = True
    >>> before = [[2, 1], [2, 3]]
    >>> traj = [before, [[2, 0], [2, 3]]]
    >>> ax = plot_step(before, traj, O_now, O_next, ax=Figure().add_subplot(),
    ...                desired=before, heading=(-1, 0))
    >>> len(ax.lines)  # the heading
    1
    """
    now_arr = np.asarray(O_now)
    if now_arr.ndim != 2:
        raise InvalidInputError(
            f"O_now must be an (R, C) obstacle matrix, got an array of shape {now_arr.shape}"
        )
    shape = (int(now_arr.shape[0]), int(now_arr.shape[1]))
    rows, cols = shape
    o_now = as_obstacles(now_arr, shape, name="O_now")
    o_next = as_obstacles(O_next, shape, name="O_next")
    before = _positions(positions_before, "positions_before")
    n = len(before)
    traj: np.ndarray | None = None
    if trajectory is not None:
        traj = np.asarray(trajectory)
        if traj.ndim != 3 or traj.shape[1:] != (n, 2):
            raise InvalidInputError(
                f"trajectory must be a (T+1, {n}, 2) array, got an array of shape {traj.shape}"
            )
        traj = traj.astype(np.int64)
    want = None if desired is None else _positions(desired, "desired")
    head = None
    if heading is not None:
        head = np.asarray(heading, dtype=float).reshape(-1)
        if head.shape != (2,) or not np.all(np.isfinite(head)) or not head.any():
            raise InvalidInputError(f"heading must be a non-zero (drow, dcol), got {heading!r}")

    ax = _new_axes(ax, rows, cols)
    colors = _agent_colors(n)
    _cells_image(ax, [(o_next & ~o_now, "0.6"), (o_now, "black")], rows, cols)
    _setup_grid_axes(ax, rows, cols)
    if want is not None and len(want):
        from matplotlib.collections import PatchCollection
        from matplotlib.patches import Rectangle

        boxes = [Rectangle((c - 0.45, r - 0.45), 0.9, 0.9) for r, c in want]
        ax.add_collection(
            PatchCollection(
                boxes,
                facecolors="none",
                edgecolors="tab:green",
                linewidths=1.5,
                linestyles="--",
                zorder=1.5,
            )
        )
    after = before if traj is None else traj[-1]
    _discs(ax, before, colors, hollow=True, size=0.75, zorder=2.5)
    _discs(ax, after, colors, size=0.6, zorder=3)
    if traj is not None and len(traj) > 1:
        d = np.diff(traj, axis=0)  # (T, N, 2)
        moved = d.any(axis=2)
        if moved.any():
            src = traj[:-1][moved].astype(float)
            dv = d[moved].astype(float)
            ax.quiver(
                src[:, 1],
                src[:, 0],
                dv[:, 1],
                dv[:, 0],
                color=np.repeat(colors[None], len(d), axis=0)[moved],
                angles="xy",
                scale_units="xy",
                scale=1.0,
                width=0.006,
                zorder=4,
            )
    if head is not None:
        centre = np.array([(rows - 1) / 2, (cols - 1) / 2])
        length = max(1.0, min(rows, cols) / 3)
        tip = centre + head / np.linalg.norm(head) * length
        ax.plot([centre[1], tip[1]], [centre[0], tip[0]], color="red", linewidth=2.5, zorder=5)
    ax.set_title(f"{n} agents, {int(o_now.sum())} obstacle cells")
    return ax
