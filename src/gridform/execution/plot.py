"""Pictures of executions (matplotlib imported lazily).

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> from gridform import plan_transition
>>> from gridform.execution import execute
>>> ex = execute(plan_transition([[0, 0], [0, 1]], [[1, 0], [1, 1]], shape=(2, 2)))
>>> len(plot_execution(ex, plan=False))
2
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import as_positive_int
from ..io.outputs import atomic_output

__all__ = ["plot_execution", "plot_progress", "save_execution_png"]


def plot_execution(
    ex: Any, ax: Any = None, *, robots: Any = None, plan: bool = True, cmap: str = "viridis"
) -> list[Any]:
    """Time-space paths: each robot's ``(col, row)`` over time ``t`` (up), in 3-D.

    Parameters
    ----------
    ex : Execution
    ax : matplotlib 3-D axes, optional
        Drawn into a new figure when omitted.
    robots : sequence of int, optional
        The robots to draw (default all).
    plan : bool
        Also draw each robot's path on the plan's clock (thin dotted line).
    cmap : str
        Colour map over robots.

    Returns
    -------
    list of matplotlib artists (one line per robot drawn, plus the plan lines).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    ids = list(range(ex.n_robots)) if robots is None else [int(r) for r in robots]
    colours = plt.get_cmap(cmap)(np.linspace(0, 1, max(len(ids), 2)))
    p = ex.precedence
    artists = []
    for colour, i in zip(colours, ids):
        s = ex.samples(i)
        (line,) = ax.plot(s[:, 2], s[:, 1], s[:, 0], color=colour, lw=1.2)
        artists.append(line)
        if plan:
            lo, hi = p.move_offset[i], p.move_offset[i + 1]
            steps = np.concatenate([[0], p.step[lo:hi] - 1, p.step[lo:hi]])
            cells = np.concatenate([[p.start[i]], p.src[lo:hi], p.dst[lo:hi]])
            order = np.argsort(steps, kind="stable")
            (pl,) = ax.plot(
                cells[order, 1], cells[order, 0], steps[order], ":", color=colour, lw=0.7
            )
            artists.append(pl)
    ax.set_xlabel("col")
    ax.set_ylabel("row")
    ax.set_zlabel("t (move times)")
    ax.invert_yaxis()
    ax.set_title(
        f"execution: makespan {ex.metrics.makespan:.1f} (plan {ex.metrics.plan_makespan})"
        + ("" if ex.delay is None else f", p_stall {ex.delay.p_stall}")
    )
    return artists


def plot_progress(ex: Any, ax: Any = None, *, cmap: str = "viridis") -> list[Any]:
    """Each robot's progress along its path (moves done) over time; dotted: the plan's clock.

    Flat parts are the robot standing on a cell (stalled or waiting for its next
    cell); the dotted staircase is the same robot executed step by step on the clock.

    Parameters
    ----------
    ex : Execution
        The execution to draw.
    ax : matplotlib Axes, optional
        Axes to draw in; a new figure when None.
    cmap : str
        Matplotlib colour map of the robots.

    Returns
    -------
    list of matplotlib artists.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from gridform import plan_transition
    >>> from gridform.execution import execute
    >>> ex = execute(plan_transition([[0, 0], [0, 1]], [[1, 0], [1, 1]], shape=(2, 2)))
    >>> len(plot_progress(ex))
    4
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    p = ex.precedence
    colours = plt.get_cmap(cmap)(np.linspace(0, 1, max(ex.n_robots, 2)))
    artists = []
    for i in range(ex.n_robots):
        lo, hi = int(p.move_offset[i]), int(p.move_offset[i + 1])
        k = np.arange(hi - lo)
        t = np.column_stack([ex.start[lo:hi], ex.arrive[lo:hi]]).ravel()
        y = np.column_stack([k, k + 1]).ravel()
        t = np.concatenate([[0.0], t, [ex.metrics.makespan]])
        y = np.concatenate([[0], y, [hi - lo]])
        (line,) = ax.plot(t, y, color=colours[i], lw=1.3)
        steps = np.concatenate([[0], np.column_stack([p.step[lo:hi] - 1, p.step[lo:hi]]).ravel()])
        (pl,) = ax.plot(steps, y[: len(steps)], ":", color=colours[i], lw=0.8)
        artists += [line, pl]
    ax.set_xlabel("t (move times)")
    ax.set_ylabel("moves done")
    ax.set_title("progress along each robot's path (dotted: the plan's clock)")
    return artists


def save_execution_png(ex: Any, path: Any, *, dpi: int = 110) -> None:
    """Write the time-space paths and the progress plot side by side to ``path``.

    Parameters
    ----------
    ex : Execution
        The execution to draw.
    path : str or Path
        The PNG file to write.
    dpi : int
        Resolution of the picture.
    """
    dpi = as_positive_int(dpi, "dpi")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 5.5))
    plot_execution(ex, fig.add_subplot(1, 2, 1, projection="3d"))
    plot_progress(ex, fig.add_subplot(1, 2, 2))
    fig.tight_layout()

    with atomic_output(path, overwrite=True) as tmp:
        fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
