"""Pictures of one formation transition (a :class:`~gridform.transition.TransitionPlan`).

Design
------
A plan is read through ``_plan_view``, which accepts the plan record, a
``gridform/plan@2`` or ``gridform/plan@1`` dict or the path of a plan file (these
three read and checked by :func:`gridform.io.as_plan`), another object with the
plan's attributes (duck-typed: ``shape``, ``obstacles``, ``start``, ...), or a dict
without a ``format`` (drawn as far as it goes), and returns one small frozen view
with numpy arrays. The drawing then only knows the view.

Every picture of this package follows the paper's style: cell ``(r, c)`` is
drawn centered at ``x = c, y = r`` with the y axis inverted (row 0 at the top),
grid lines on the cell borders, obstacles as black squares, agents in one
colour each. Sizes are in data units (cells), so the pictures scale with the
grid. matplotlib is imported inside the functions only; nothing is shown, the
caller decides (``plt.show()``, ``fig.savefig``); :func:`save_transition_png`
uses a figure outside pyplot, so it leaves no figure open.

The private helpers here (``agent_colors``, ``setup_grid_axes``,
``cells_image``, ``draw_discs``, ``draw_crosses``) are shared by the other modules of
:mod:`gridform.viz`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import as_positive_int
from ..exceptions import FileFormatError, InvalidInputError
from ..formats import PLAN_FORMATS, PLAN_V1
from ..grid import as_obstacles
from ..io.outputs import atomic_output
from ..io.records import as_plan, cell_rows
from . import style
from ._draw import (
    agent_colors,
    cells_image,
    content_window,
    draw_crosses,
    draw_discs,
    draw_polylines,
    figure_size,
    new_axes,
    read_json_file,
    setup_grid_axes,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["plot_transition", "save_transition_png"]


@dataclass(frozen=True)
class _PlanView:
    shape: tuple[int, int]
    obstacles: np.ndarray  # (R, C) bool
    start: np.ndarray  # (N, 2)
    target: np.ndarray  # (N, 2)
    targets: np.ndarray | None  # (N, 2), assigned target per agent
    paths: tuple[np.ndarray, ...]
    trajectory: np.ndarray | None  # (T+1, N, 2)
    status: str
    makespan: int | None
    waits: tuple[tuple[int, int, int, int, int], ...] = ()  # agent, blocker, token?, next cell
    deadlock_step: int | None = None
    moving: np.ndarray | None = None  # (K, 2) cells of moving obstacles among the obstacles


def wait_rows(deadlock: Any) -> tuple[list[list[int]], int | None]:
    """A plan's DES waiting relation as rows ``[agent, blocker, token?, next_row, next_col]``.

    ``deadlock`` is a :class:`~gridform.transition.Deadlock`, its dict (as in a plan
    file) or ``None``; also the step of the deadlock.
    """
    if deadlock is None:
        return [], None
    get = deadlock.get if isinstance(deadlock, Mapping) else lambda k: getattr(deadlock, k, None)
    rows = []
    for w in get("waits") or ():
        wg: Any = w.get if isinstance(w, Mapping) else lambda k, w=w: getattr(w, k, None)
        try:
            nr, nc = (int(x) for x in wg("next_cell"))
            token = int(wg("reason") == "token")
            rows.append([int(wg("agent")), int(wg("blocker")), token, nr, nc])
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"a wait must have agent, blocker, reason and next_cell, got {w!r}"
            ) from None
    step = get("step")
    return rows, None if step is None else int(step)


def _cells_array(value: Any, name: str) -> np.ndarray:
    return cell_rows(value, f"plan {name}", InvalidInputError)


def _plan_view(plan: Any) -> _PlanView:
    """Read a plan record, a plan@2 / plan@1 dict, the path of a plan file (all three
    checked by :func:`gridform.io.as_plan`), another object with the plan's
    attributes, or a dict without a ``format`` (drawn as far as it goes)."""
    if isinstance(plan, _PlanView):
        return plan
    if isinstance(plan, (str, Path)):  # a file: the one reader of plan files
        doc = read_json_file(plan, "plan")
        if doc.get("format") in PLAN_FORMATS:
            plan = as_plan(doc, name=str(plan))
        else:
            plan = doc  # refused below, naming the format
    if isinstance(plan, Mapping) and plan.get("format") in PLAN_FORMATS:
        plan = as_plan(plan)  # a plan@2 or plan@1 dict, checked as load_plan checks it
    if isinstance(plan, Mapping):  # a dict without a format, drawn as far as it goes
        return _plan_view_from_dict(plan)
    missing = [a for a in ("shape", "obstacles", "start") if not hasattr(plan, a)]
    if missing:
        raise InvalidInputError(
            f"plan must be a TransitionPlan, a {PLAN_V1} dict or a plan file, "
            f"got {type(plan).__name__} (no attribute {missing[0]!r})"
        )
    rows, cols = (int(v) for v in plan.shape)
    metrics = getattr(plan, "metrics", None)  # TransitionMetrics, or a file's own object
    if isinstance(metrics, Mapping):
        makespan = metrics.get("makespan")
    else:
        makespan = getattr(metrics, "makespan", None)
    traj = getattr(plan, "trajectory", None)
    waits, dl_step = wait_rows(getattr(plan, "deadlock", None))
    return _PlanView(
        shape=(rows, cols),
        obstacles=as_obstacles(plan.obstacles, (rows, cols), name="plan obstacles"),
        start=_cells_array(plan.start, "start"),
        target=_cells_array(getattr(plan, "target", np.zeros((0, 2))), "target"),
        targets=(
            None
            if getattr(plan, "assigned", None) is None
            else _cells_array(plan.assigned, "assigned")
        ),
        paths=tuple(_cells_array(p, "path") for p in (getattr(plan, "paths", None) or ())),
        trajectory=None if traj is None else np.asarray(traj, dtype=np.int64),
        status=str(getattr(plan, "status", "")),
        makespan=None if makespan is None else int(makespan),
        waits=tuple(tuple(w) for w in waits),  # type: ignore[misc]
        deadlock_step=dl_step,
    )


def _plan_view_from_dict(d: Mapping[str, Any]) -> _PlanView:
    fmt = d.get("format")
    if fmt is not None:  # plan@2 / plan@1 dicts were read by as_plan
        raise FileFormatError(f"plan format must be one of {PLAN_FORMATS}, got {fmt!r}")
    grid = d.get("grid")
    if isinstance(grid, Mapping) and "rows" in grid and "cols" in grid:
        rows, cols = int(grid["rows"]), int(grid["cols"])
    elif "shape" in d:
        rows, cols = (int(v) for v in d["shape"])
    else:
        raise FileFormatError("plan dict has no 'grid' {'rows', 'cols'} entry")
    if "start" not in d:
        raise FileFormatError("plan dict has no 'start' entry")
    metrics = d.get("metrics") or {}
    makespan = metrics.get("makespan") if isinstance(metrics, Mapping) else None
    traj = d.get("trajectory")
    waits, dl_step = wait_rows(d.get("deadlock"))
    return _PlanView(
        shape=(rows, cols),
        obstacles=as_obstacles(d.get("obstacles"), (rows, cols), name="plan obstacles"),
        start=_cells_array(d["start"], "start"),
        target=_cells_array(d.get("target", []), "target"),
        targets=None if d.get("targets") is None else _cells_array(d["targets"], "targets"),
        paths=tuple(_cells_array(p, "path") for p in (d.get("paths") or ())),
        trajectory=None if traj is None else np.asarray(traj, dtype=np.int64),
        status=str(d.get("status", "")),
        makespan=None if makespan is None else int(makespan),
        waits=tuple(tuple(w) for w in waits),  # type: ignore[misc]
        deadlock_step=dl_step,
        moving=None
        if d.get("moving_obstacles") is None
        else _cells_array(d["moving_obstacles"], "moving_obstacles"),
    )


# --------------------------------------------------------------------------- drawing helpers


def _agent_offsets(n: int, radius: float = 0.17) -> np.ndarray:
    """``(n, 2)`` small (drow, dcol) offsets, one per agent (golden-angle spiral).

    Paths drawn through the same cells are shifted apart by these, so each route
    stays readable where routes share cells.
    """
    theta = np.arange(n) * 2.399963  # the golden angle
    r = radius * np.sqrt((np.arange(n) % 7 + 1) / 7)
    return np.stack([r * np.sin(theta), r * np.cos(theta)], axis=1)


def _path_arrows(
    ax: Axes, lines: Sequence[np.ndarray], colors: Any, *, linestyle: str = "-", zorder: float = 2
) -> Any:
    """Each agent's route, offset a little, with an arrow head on its last move."""
    offs = _agent_offsets(len(lines))
    shifted = [np.asarray(p, dtype=float) + offs[i] for i, p in enumerate(lines)]
    coll = draw_polylines(
        ax, shifted, colors, zorder=zorder, linewidths=1.8, alpha=0.9, linestyles=linestyle
    )
    ends = [(i, p) for i, p in enumerate(shifted) if len(p) >= 2 and (p[-1] != p[-2]).any()]
    if ends:
        src = np.array([p[-2] for _, p in ends])
        d = np.array([p[-1] - p[-2] for _, p in ends])
        ax.quiver(
            src[:, 1] + 0.35 * d[:, 1],
            src[:, 0] + 0.35 * d[:, 0],
            0.65 * d[:, 1],
            0.65 * d[:, 0],
            color=np.asarray(colors)[[i for i, _ in ends]],
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.004,
            headwidth=5,
            headlength=5,
            zorder=zorder + 0.1,
        )
    return coll


def _walked(cells: np.ndarray) -> np.ndarray:
    keep = np.r_[True, (np.diff(cells, axis=0) != 0).any(axis=1)] if len(cells) else []
    return cells[keep]


def _cycle(waits: Sequence[tuple[int, ...]]) -> set[int]:
    """The agents on a cycle of the waiting relation (agent -> blocker)."""
    nxt = {w[0]: w[1] for w in waits}
    on: set[int] = set()
    for a0 in nxt:
        seen, a = [], a0
        while a in nxt and a not in seen:
            seen.append(a)
            a = nxt[a]
        if a == a0:
            on.update(seen)
    return on


def _draw_waits(ax: Axes, v: _PlanView, where: np.ndarray) -> set[int]:
    """The DES waiting relation at the deadlock: who waits for whom, the cycle ringed."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    on = _cycle(v.waits)
    for a, b, token, _, _ in v.waits:
        color = style.WAIT if a in on else style.WAIT_OTHER
        p, q = where[a].astype(float), where[b].astype(float)
        d = q - p
        side = np.array([d[1], -d[0]]) / max(np.hypot(*d), 1e-9) * 0.12  # two arrows apart
        ax.annotate(
            "",
            xy=(q[1] - 0.28 * np.sign(d[1]) + side[1], q[0] - 0.28 * np.sign(d[0]) + side[0]),
            xytext=(p[1] + side[1], p[0] + side[0]),
            arrowprops={
                "arrowstyle": "-|>",
                "color": color,
                "lw": 1.8,
                "linestyle": "--" if token else "-",
                "shrinkA": 0,
                "shrinkB": 0,
            },
            zorder=6,
        )
    boxes = [Rectangle((w[4] - 0.42, w[3] - 0.42), 0.84, 0.84) for w in v.waits]
    ax.add_collection(
        PatchCollection(
            boxes,
            facecolors="none",
            edgecolors=style.WAIT,
            linewidths=1.2,
            linestyles=":",
            zorder=5,
        )
    )
    if on:
        draw_discs(ax, where[sorted(on)], style.WAIT, size=0.95, hollow=True, zorder=5.5)
    # the waiting agents' numbers (colours repeat after 20 agents)
    for a in sorted({w[0] for w in v.waits} | {w[1] for w in v.waits}):
        r, c = where[a]
        ax.text(
            c - 0.45,
            r - 0.45,
            str(a),
            fontsize=8,
            fontweight="bold",
            ha="left",
            va="top",
            color=style.WAIT,
            zorder=6,
            clip_on=True,
        )
    return on


def _legend_handles(v: _PlanView, deadlocked: bool) -> list[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    h: list[Any] = [
        Line2D(
            [],
            [],
            marker="o",
            color="0.3",
            markerfacecolor="none",
            linestyle="none",
            markersize=8,
            label="start",
        ),
        Line2D(
            [],
            [],
            marker="x",
            color="0.3",
            linestyle="none",
            markersize=7,
            label="assigned target" if v.targets is not None else "target formation",
        ),
        Line2D(
            [], [], color="0.3", marker=">", markevery=[1], label="route (one colour per agent)"
        ),
    ]
    if v.obstacles.any():
        h.append(Patch(facecolor=style.WALL, label="obstacle"))
    if v.moving is not None and len(v.moving):
        h.append(Patch(facecolor=style.MOVING, label="moving obstacle"))
    if deadlocked:
        h += [
            Line2D(
                [],
                [],
                marker="o",
                color="0.3",
                linestyle="none",
                markersize=8,
                label="where it waits",
            ),
            Line2D(
                [],
                [],
                color=style.WAIT,
                marker=">",
                markevery=[1],
                label="waits for (dashed: a token)",
            ),
            Line2D(
                [],
                [],
                marker="o",
                color=style.WAIT,
                markerfacecolor="none",
                linestyle="none",
                markersize=10,
                label="on the deadlock cycle",
            ),
        ]
    return h


# --------------------------------------------------------------------------- public


def plot_transition(
    plan: Any,
    ax: Axes | None = None,
    *,
    show_paths: bool = True,
    show_grid: bool = True,
    annotate: bool = False,
    legend: bool = True,
    zoom: bool = True,
) -> Axes:
    """Draw a formation transition: grid, obstacles, start, targets and routes.

    Obstacles (O) are slate squares, start cells hollow discs and assigned
    target cells crosses, both in the agent's colour; each agent's route (its
    trajectory without the waits, or its allocated path when the plan has no
    trajectory) is a line of that colour ending in an arrow head, shifted by a
    small per-agent offset so that routes through the same cells stay apart.
    The view is zoomed to the cells the agents use (plus a margin). A
    deadlocked plan shows where each agent waits (filled discs), its planned
    path dashed, and the DES waiting relation: an arrow from each waiting agent
    to the agent it waits for (dashed when it waits for a token), its next cell
    outlined, the agents on a cycle ringed in red. The title gives the number
    of agents and the makespan and status, or the deadlock step.

    Parameters
    ----------
    plan : TransitionPlan, dict or path
        A plan object (duck-typed: ``shape``, ``obstacles``, ``start``,
        ``target``, ``targets``, ``paths``, ``trajectory``, ``status``,
        ``metrics.makespan``, ``deadlock``), a ``gridform/plan@2`` or
        ``gridform/plan@1`` dict, or a plan JSON file (these checked as
        :func:`gridform.io.load_plan` checks a file: a malformed one is refused).
        A dict without a ``format`` is drawn as far as it goes; it may also
        list ``moving_obstacles`` (cells among its obstacles that are moving
        obstacles, drawn black, the other obstacles slate), as the transition
        picture of a run does.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure is made when omitted.
    show_paths : bool
        Draw the routes.
    show_grid : bool
        Draw the cell borders.
    annotate : bool
        Write each agent's index next to its start cell.
    legend : bool
        Add a legend (right of the axes).
    zoom : bool
        Show only the agents' bounding box plus a margin (else the whole grid).

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    InvalidInputError
        ``plan`` is none of the accepted kinds.
    FileFormatError
        A plan dict or file lacks the grid or the start.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> plan = {"grid": {"rows": 3, "cols": 4}, "start": [[0, 0], [2, 0]],
    ...         "target": [[0, 3], [2, 3]], "targets": [[0, 3], [2, 3]],
    ...         "obstacles": [[1, 1]], "status": "done", "metrics": {"makespan": 3},
    ...         "trajectory": [[[0, c], [2, c]] for c in range(4)]}
    >>> ax = plot_transition(plan, ax=Figure().add_subplot())
    >>> ax.get_title()
    '2 agents, makespan 3, done'
    """
    v = _plan_view(plan)
    rows, cols = v.shape
    n = len(v.start)
    has_traj = v.trajectory is not None and v.trajectory.ndim == 3 and v.trajectory.shape[1] == n
    traj = v.trajectory if has_traj else None
    deadlocked = v.status == "deadlock"
    used = [v.start, v.target, *v.paths]
    if traj is not None:
        used.append(traj.reshape(-1, 2))
    window = content_window(used, rows, cols) if zoom else (0, 0, rows, cols)
    ax = new_axes(ax, window[2] - window[0], window[3] - window[1])
    colors = agent_colors(n)
    cells_image(ax, _map_layers(v), rows, cols)
    setup_grid_axes(ax, rows, cols, show_grid=show_grid, window=window)
    if show_paths:
        _draw_paths(ax, v, traj, colors, deadlocked)
    if v.targets is not None and len(v.targets) == n:
        draw_crosses(ax, v.targets, colors)
    elif len(v.target):
        draw_crosses(ax, v.target, "0.3")
    if n:
        draw_discs(ax, v.start, colors, hollow=True)
    on: set[int] = set()
    if deadlocked and traj is not None:
        draw_discs(ax, traj[-1], colors, size=0.6, zorder=4)
        if v.waits:
            on = _draw_waits(ax, v, traj[-1])
    if annotate:
        fs = max(5.0, min(10.0, 200.0 / max(window[2] - window[0], window[3] - window[1])))
        for i, (r, c) in enumerate(v.start):
            ax.annotate(
                str(i),
                (c, r),
                xytext=(c + 0.3, r - 0.3),
                fontsize=fs,
                color=colors[i],
                zorder=4,
                clip_on=True,
            )
    ax.set_title(_title(v, n, deadlocked, len(on)))
    if legend and n:
        ax.legend(
            handles=_legend_handles(v, deadlocked),
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=8,
            framealpha=1.0,
        )
    return ax


def _map_layers(v: _PlanView) -> list[tuple[np.ndarray, Any]]:
    """The obstacle cells, and the moving obstacles' cells, as image layers."""
    rows, cols = v.shape
    layers: list[tuple[np.ndarray, Any]] = [(v.obstacles, style.WALL)]
    if v.moving is not None and len(v.moving):
        moving = np.zeros((rows, cols), dtype=bool)
        inside = v.moving[(v.moving >= 0).all(axis=1) & (v.moving < (rows, cols)).all(axis=1)]
        moving[inside[:, 0], inside[:, 1]] = True
        layers.append((moving, style.MOVING))
    return layers


def _draw_paths(
    ax: Axes, v: _PlanView, traj: np.ndarray | None, colors: np.ndarray, deadlocked: bool
) -> None:
    """The walked paths as arrows; after a deadlock, the paths still to go dashed."""
    n = len(v.start)
    walked = [_walked(traj[:, i]) for i in range(n)] if traj is not None else list(v.paths)
    if walked:
        _path_arrows(ax, walked, colors[: len(walked)])
    if deadlocked and v.paths:  # what the agents still had to do
        rest = list(v.paths)
        draw_polylines(
            ax,
            [np.asarray(p, float) + o for p, o in zip(rest, _agent_offsets(n))],
            colors[: len(rest)],
            linewidths=1.2,
            linestyles="--",
            alpha=0.7,
        )


def _title(v: _PlanView, n: int, deadlocked: bool, on_cycle: int) -> str:
    """The title: agents, then the makespan and status, or where it deadlocked."""
    parts = [f"{n} agents"]
    if deadlocked:
        step = v.deadlock_step if v.deadlock_step is not None else v.makespan
        parts.append("deadlock" if step is None else f"deadlock at step {step}")
        if v.waits:
            parts.append(f"{len(v.waits)} waiting, {on_cycle} on a cycle")
    else:
        if v.makespan is not None:
            parts.append(f"makespan {v.makespan}")
        if v.status:
            parts.append(v.status)
    return ", ".join(parts)


def save_transition_png(plan: Any, path: str | Path, *, dpi: int = 100) -> Path:
    """Write :func:`plot_transition` of ``plan`` to the PNG file ``path``.

    The figure is made outside pyplot, so nothing is left open; its size follows
    the zoomed window, with room for the legend on the right.

    Parameters
    ----------
    plan : TransitionPlan, dict or path
        As in :func:`plot_transition`.
    path : str or Path
        The PNG file to write.
    dpi : int
        Resolution of the picture.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> plan = {"grid": {"rows": 2, "cols": 2}, "start": [[0, 0]], "target": [[1, 1]]}
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "t.png"
    >>> save_transition_png(plan, out).exists()
    True
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    as_positive_int(dpi, "dpi")
    v = _plan_view(plan)
    used = [v.start, v.target, *v.paths]
    if v.trajectory is not None:
        used.append(v.trajectory.reshape(-1, 2))
    r0, c0, r1, c1 = content_window(used, *v.shape)
    w, h = figure_size(r1 - r0, c1 - c0)
    fig = Figure(figsize=(w + 2.4, h), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    plot_transition(v, ax=ax)
    path = Path(path)
    with atomic_output(path, overwrite=True) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path
