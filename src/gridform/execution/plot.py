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

__all__ = ["plot_execution"]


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
