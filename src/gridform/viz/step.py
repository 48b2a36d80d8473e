"""The picture of one obstacle step, in the style of the paper's Figs. 1 and 2.

Design
------
One obstacle step ``l`` of the evasion (Algorithm 2) is shown on the formation
grid: the current obstacles O(l) as black squares, the predicted obstacles
O(l+1) as grey squares, the desired formation as outlined cells, each agent's
position before the step as a hollow disc and after the step as a filled disc
of its colour, its moves during the step as unit arrows, and the group heading
as a solid red line from the grid center. The inputs are plain arrays; they
are checked once (:func:`gridform.grid.as_obstacles`, shapes of the
positions), then drawn with the helpers of :mod:`gridform.viz.transition`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import as_positive_int
from ..exceptions import InvalidInputError
from ..grid import as_obstacles
from ..io.outputs import atomic_output
from ._draw import agent_colors, cells_image, draw_discs, new_axes, setup_grid_axes
from .run import last_frames, run_view

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["plot_paper_figure", "plot_step", "save_paper_figure"]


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
    legend: bool = False,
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
        The group heading, drawn as a red line from the grid center.
    legend : bool
        Add a legend right of the axes (:func:`plot_paper_figure` puts one
        legend under all its panels instead).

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
    o_now, o_next, before, traj, want, head = _step_inputs(
        O_now, O_next, positions_before, trajectory, desired, heading
    )
    rows, cols = o_now.shape
    n = len(before)
    ax = new_axes(ax, rows, cols)
    colors = agent_colors(n)
    cells_image(ax, [(o_next & ~o_now, "0.6"), (o_now, "black")], rows, cols)
    setup_grid_axes(ax, rows, cols)
    if want is not None and len(want):
        _desired_boxes(ax, want)
    after = before if traj is None else traj[-1]
    draw_discs(ax, before, colors, hollow=True, size=0.75, zorder=2.5)
    draw_discs(ax, after, colors, size=0.6, zorder=3)
    if traj is not None and len(traj) > 1:
        _move_arrows(ax, traj, colors)
    if head is not None:
        center = np.array([(rows - 1) / 2, (cols - 1) / 2])
        length = max(1.0, min(rows, cols) / 3)
        tip = center + head / np.linalg.norm(head) * length
        ax.plot([center[1], tip[1]], [center[0], tip[0]], color="red", linewidth=2.5, zorder=5)
    ax.set_title(f"{n} agents, {int(o_now.sum())} obstacle cells")
    if legend:
        ax.legend(
            handles=_step_handles(),
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=8,
            framealpha=1.0,
        )
    return ax


def _step_inputs(
    O_now: Any, O_next: Any, positions_before: Any, trajectory: Any, desired: Any, heading: Any
) -> tuple[Any, Any, np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
    """The checked arguments of :func:`plot_step`."""
    now_arr = np.asarray(O_now)
    if now_arr.ndim != 2:
        raise InvalidInputError(
            f"O_now must be an (R, C) obstacle matrix, got an array of shape {now_arr.shape}"
        )
    shape = (int(now_arr.shape[0]), int(now_arr.shape[1]))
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
    return o_now, o_next, before, traj, want, head


def _desired_boxes(ax: Axes, want: np.ndarray) -> None:
    """The desired cells as dashed green outlines."""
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


def _move_arrows(ax: Axes, traj: np.ndarray, colors: np.ndarray) -> None:
    """One arrow per move of the trajectory, in the agent's colour."""
    d = np.diff(traj, axis=0)  # (T, N, 2)
    moved = d.any(axis=2)
    if not moved.any():
        return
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


# --------------------------------------------------------------------------- Figs. 1-2


def _grid_steps(v: Any) -> list[dict[str, Any]]:
    """Each obstacle step of a run in the formation grid's frame (for :func:`plot_step`).

    For step ``l`` at center ``c`` (next center ``c'``): the agents' grid cells
    over the step's frames, O(l) = walls and moving obstacles at ``l`` with the
    grid at ``c``, O(l+1) = those at ``l+1`` with the grid at ``c'`` (cells off
    the world count as blocked), and the heading ``c' - c``.
    """

    rows, cols = v.grid if v.grid is not None else (2 * v.span + 1, 2 * v.span + 1)
    g = np.array([(rows - 1) // 2, (cols - 1) // 2])
    pad = max(rows, cols) + 1
    steps, ends = last_frames(v)
    firsts = np.r_[0, ends[:-1] + 1]

    def obstacles(k: int, center: np.ndarray) -> np.ndarray:
        world = np.pad(v.blocked, pad, constant_values=True)
        m = v.moving[k]
        if len(m):
            m = m + pad
            ok = (m[:, 0] >= 0) & (m[:, 0] < world.shape[0]) & (m[:, 1] >= 0)
            ok &= m[:, 1] < world.shape[1]
            world[m[ok, 0], m[ok, 1]] = True
        r0, c0 = center - g + pad
        return world[r0 : r0 + rows, c0 : c0 + cols]

    out = []
    for j, (k0, k1) in enumerate(zip(firsts, ends)):
        c = v.center[k0]
        nxt = firsts[j + 1] if j + 1 < len(firsts) else k1
        c_next = v.center[nxt]
        out.append(
            {
                "step": int(steps[j]),
                "trajectory": v.agents[k0 : k1 + 1] - c + g,
                "O_now": obstacles(k0, c),
                "O_next": obstacles(nxt, c_next) if nxt != k1 else obstacles(k0, c),
                "heading": None if (c_next == c).all() else (c_next - c),
                "desired": None if v.desired_offsets is None else v.desired_offsets + g,
            }
        )
    return out


def _paper_steps(cells: list[dict[str, Any]], panels: int) -> list[int]:
    """Indices of the steps to show: the encounter (steps with agent moves), spread out.

    One step before the first step in which agents move (to evade or to restore
    the formation) and one after the last, the rest evenly in between; all
    steps when no agent ever moves.
    """
    busy = [i for i, s in enumerate(cells) if len(s["trajectory"]) > 1]
    lo, hi = (
        (max(0, busy[0] - 1), min(len(cells) - 1, busy[-1] + 1)) if busy else (0, len(cells) - 1)
    )
    return sorted({int(x) for x in np.rint(np.linspace(lo, hi, min(panels, hi - lo + 1)))})


def plot_paper_figure(run: Any, *, panels: int = 6, fig: Any = None) -> Any:
    """The layout of the paper's Figs. 1-2: snapshots of a run on its formation grid.

    Each panel is :func:`plot_step` of one obstacle step ``l`` in the grid's
    frame: the current obstacles O(l) black, the predicted O(l+1) grey, the
    desired formation outlined, the agents before (hollow) and after (filled)
    the step with their moves as arrows, the group heading a solid red line.
    The steps shown cover the encounter with the obstacles (from one step
    before the first step in which agents move to one step after the last),
    evenly spaced.

    Parameters
    ----------
    run : dict, run object or path
        A ``gridform/run@1`` run (see :func:`gridform.viz.plot_run_summary`).
    panels : int
        How many snapshots (at most; fewer when the run is shorter).
    fig : matplotlib.figure.Figure, optional
        Where to draw; a new figure (outside pyplot) when omitted.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from gridform.world import builtin_scenario, run_scenario
    >>> fig = plot_paper_figure(run_scenario(builtin_scenario("corridor")), panels=4)
    >>> titles = [ax.get_title() for ax in fig.axes]
    >>> len(titles), titles[0].startswith("l = ")
    (4, True)
    """
    from matplotlib.figure import Figure

    as_positive_int(panels, "panels")
    v = run_view(run)
    cells = _grid_steps(v)
    picks = _paper_steps(cells, int(panels))
    ncols = min(3, len(picks))
    nrows = int(np.ceil(len(picks) / ncols))
    if fig is None:
        fig = Figure(figsize=(3.3 * ncols, 3.4 * nrows + 0.6), layout="constrained")
    for i, j in enumerate(picks):
        s = cells[j]
        ax = fig.add_subplot(nrows, ncols, i + 1)
        plot_step(
            s["trajectory"][0],
            s["trajectory"],
            s["O_now"],
            s["O_next"],
            ax=ax,
            desired=s["desired"],
            heading=s["heading"],
        )
        ax.set_title(f"l = {s['step']}")
        ax.set_xlabel("")
        ax.set_ylabel("")
    fig.legend(handles=_step_handles(), loc="outside lower center", ncol=3, fontsize=8)
    return fig


def _step_handles() -> list[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    return [
        Patch(facecolor="black", label="obstacles O(l)"),
        Patch(facecolor="0.6", label="predicted O(l+1)"),
        Patch(facecolor="none", edgecolor="tab:green", linestyle="--", label="desired formation"),
        Line2D(
            [],
            [],
            marker="o",
            color="0.3",
            markerfacecolor="none",
            linestyle="none",
            label="agent before the step",
        ),
        Line2D([], [], marker="o", color="0.3", linestyle="none", label="after (moves: arrows)"),
        Line2D([], [], color="red", linewidth=2.5, label="group heading"),
    ]


def save_paper_figure(run: Any, path: Any, *, panels: int = 6, dpi: int = 100) -> Any:
    """Write :func:`plot_paper_figure` of ``run`` to the PNG ``path``; return the path.

    Parameters
    ----------
    run : Run or dict
        A run (or a ``gridform/run@1`` dict).
    path : str or Path
        The PNG file to write.
    panels : int
        Number of snapshots.
    dpi : int
        Resolution of the picture.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from gridform.world import builtin_scenario, run_scenario
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "fig.png"
    >>> save_paper_figure(run_scenario(builtin_scenario("diagonal")), out).exists()
    True
    """
    from pathlib import Path

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    as_positive_int(dpi, "dpi")
    fig = plot_paper_figure(run, panels=panels)
    FigureCanvasAgg(fig)
    path = Path(path)
    with atomic_output(path, overwrite=True) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path
