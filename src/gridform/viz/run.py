"""Pictures and animations of a group navigation run (``gridform/run@1``).

Design
------
A run records a group crossing a world map while moving obstacles pass by. Its
dict format (``gridform/run@1``) is::

    world           {rows, cols, blocked: [[row, col], ...]}   static obstacles
    moves_per_step  agent moves per obstacle step
    desired         [[drow, dcol], ...] the formation, offsets from the group centre
    goal            [row, col]
    frames          one per agent move time:
                    {t, step, center: [row, col], agents: [[row, col], ...] (N),
                     moving_obstacles: [[row, col], ...]}
    status, metrics {..., per_step: [{step, off_desired, deviation, moves, holds,
                                      budget_violation, planning_time}, ...]}

:func:`_run_view` reads such a dict (or a run object with ``to_dict()``, or the
path of a run JSON file) once into numpy arrays; everything else works on that
view. Two kinds of picture are made from it:

* vector figures with matplotlib (imported lazily): :func:`plot_run_summary`
  (the world, the centre's route and snapshots of the group, in the paper's
  style) and :func:`plot_formation_error` (the formation error per obstacle
  step);
* rasters with numpy only: :func:`render_frame` paints each cell with a
  palette index and upscales with ``numpy.repeat`` (agents become discs, cell
  borders grid lines), and :func:`animate_run` hands the index images straight
  to pillow as palette ("P") images, so a GIF of a few hundred frames takes a
  second or two and no colour is quantised.

Colours: static and moving obstacles black, the moving obstacles' positions at
the next obstacle step grey, the desired cells (centre + ``desired``) light
green, the goal gold, agents in the 20 tab10/tab20 colours (cycled), and the
heading -- the direction of the centre's next move -- a red line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import FileFormatError, InvalidInputError
from ..grid import as_obstacles
from .transition import (
    AGENT_PALETTE,
    _agent_colors,
    _cells_image,
    _discs,
    _figsize,
    _load_json,
    _new_axes,
    _setup_grid_axes,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = [
    "animate_run",
    "plot_formation_error",
    "plot_run_summary",
    "render_frame",
    "save_run_summary",
]

RUN_FORMAT = "gridform/run@1"
_SMALL_WORLD = 64  # worlds up to this many cells a side are shown whole

# palette indices of the rasters
_FREE, _LINE, _BLOCKED, _MOVING, _NEXT, _DESIRED, _GOAL, _HEADING, _BANNER = range(9)
_AGENT0 = 16
_BASE_COLORS = (
    (255, 255, 255),  # free
    (205, 205, 205),  # grid line
    (0, 0, 0),  # static obstacle
    (0, 0, 0),  # moving obstacle
    (150, 150, 150),  # moving obstacle at the next obstacle step
    (200, 235, 200),  # desired cell
    (255, 200, 0),  # goal
    (220, 0, 0),  # heading
    (240, 240, 240),  # banner of the animation
)


def _palette() -> np.ndarray:
    pal = np.zeros((256, 3), dtype=np.uint8)
    pal[: len(_BASE_COLORS)] = _BASE_COLORS
    pal[_AGENT0 : _AGENT0 + len(AGENT_PALETTE)] = AGENT_PALETTE
    return pal


_PALETTE = _palette()


# --------------------------------------------------------------------------- run view


@dataclass(frozen=True)
class _RunView:
    rows: int
    cols: int
    blocked: np.ndarray  # (R, C) bool
    moves_per_step: int | None
    desired: np.ndarray | None  # (M, 2) offsets from the centre
    goal: np.ndarray | None  # (2,)
    t: np.ndarray  # (K,)
    step: np.ndarray  # (K,)
    center: np.ndarray  # (K, 2)
    agents: np.ndarray  # (K, N, 2)
    moving: tuple[np.ndarray, ...]  # K arrays (m_k, 2)
    next_moving: tuple[np.ndarray, ...]  # K arrays: moving obstacles at the next step
    next_center: np.ndarray  # (K, 2): the centre after its next move (itself at the end)
    status: str
    per_step: tuple[Mapping[str, Any], ...]
    span: int  # Chebyshev radius of the group around its centre, over the run


def _cells(value: Any, name: str) -> np.ndarray:
    arr = np.asarray(value if value is not None else [])
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != 2 or not np.issubdtype(arr.dtype, np.number):
        raise FileFormatError(f"run {name} must be a list of [row, col] cells, got {value!r}")
    return arr.astype(np.int64)


def _run_view(run: Any) -> _RunView:
    """Read a run dict, a run object with ``to_dict()`` or a run JSON file."""
    if isinstance(run, _RunView):
        return run
    if isinstance(run, (str, Path)):
        run = _load_json(run, "run")
    if not isinstance(run, Mapping) and callable(getattr(run, "to_dict", None)):
        run = run.to_dict()
    if not isinstance(run, Mapping):
        raise InvalidInputError(
            f"run must be a {RUN_FORMAT} dict, a run object with to_dict() or a run file, "
            f"got {type(run).__name__}"
        )
    fmt = run.get("format")
    if fmt is not None and fmt != RUN_FORMAT:
        raise FileFormatError(f"run format must be {RUN_FORMAT!r}, got {fmt!r}")
    world = run.get("world")
    if not isinstance(world, Mapping) or "rows" not in world or "cols" not in world:
        raise FileFormatError("run has no 'world' {'rows', 'cols', 'blocked'} entry")
    rows, cols = int(world["rows"]), int(world["cols"])
    blocked = as_obstacles(
        _cells(world.get("blocked"), "world blocked"), (rows, cols), name="run world blocked"
    )
    frames = run.get("frames")
    if not isinstance(frames, Sequence) or len(frames) == 0:
        raise FileFormatError("run has no frames (its 'frames' entry is missing or empty)")
    k_n = len(frames)
    agents_l = [_cells(f.get("agents"), f"frame {k} agents") for k, f in enumerate(frames)]
    n = len(agents_l[0])
    for k, a in enumerate(agents_l):
        if len(a) != n:
            raise FileFormatError(f"run frame {k} has {len(a)} agents, frame 0 has {n}")
    agents = np.stack(agents_l) if n else np.zeros((k_n, 0, 2), dtype=np.int64)
    center = np.zeros((k_n, 2), dtype=np.int64)
    for k, f in enumerate(frames):
        c = f.get("center")
        if c is None:
            c = np.rint(agents[k].mean(axis=0)) if n else (rows // 2, cols // 2)
        center[k] = np.asarray(c, dtype=np.int64).reshape(2)
    t = np.array([int(f.get("t", k)) for k, f in enumerate(frames)], dtype=np.int64)
    step = np.array([int(f.get("step", k)) for k, f in enumerate(frames)], dtype=np.int64)
    moving = tuple(
        _cells(f.get("moving_obstacles"), f"frame {k} moving_obstacles")
        for k, f in enumerate(frames)
    )
    # moving obstacles at the next obstacle step: those of the first later frame of
    # another step (nothing after the last step)
    next_moving: list[np.ndarray] = [np.zeros((0, 2), dtype=np.int64)] * k_n
    nxt = np.zeros((0, 2), dtype=np.int64)
    for k in range(k_n - 1, -1, -1):
        next_moving[k] = nxt
        if k == 0 or step[k - 1] != step[k]:
            nxt = moving[k]
    next_center = center.copy()
    for k in range(k_n - 2, -1, -1):
        nc = center[k + 1] if (center[k + 1] != center[k]).any() else next_center[k + 1]
        next_center[k] = nc
    desired = None
    if run.get("desired") is not None:
        desired = _cells(run["desired"], "desired")
    goal = None
    if run.get("goal") is not None:
        goal = np.asarray(run["goal"], dtype=np.int64).reshape(2)
    span = int(np.abs(agents - center[:, None, :]).max()) if n else 0
    if desired is not None and len(desired):
        span = max(span, int(np.abs(desired).max()))
    metrics = run.get("metrics") or {}
    per_step = metrics.get("per_step") if isinstance(metrics, Mapping) else None
    mps = run.get("moves_per_step")
    return _RunView(
        rows=rows,
        cols=cols,
        blocked=blocked,
        moves_per_step=None if mps is None else int(mps),
        desired=desired,
        goal=goal,
        t=t,
        step=step,
        center=center,
        agents=agents,
        moving=moving,
        next_moving=tuple(next_moving),
        next_center=next_center,
        status=str(run.get("status", "")),
        per_step=tuple(p for p in (per_step or ()) if isinstance(p, Mapping)),
        span=span,
    )


def _inside(cells: np.ndarray, rows: int, cols: int) -> np.ndarray:
    cells = cells.reshape(-1, 2)
    ok = (cells[:, 0] >= 0) & (cells[:, 0] < rows) & (cells[:, 1] >= 0) & (cells[:, 1] < cols)
    return cells[ok]


def _mask(cells: np.ndarray, rows: int, cols: int) -> np.ndarray:
    m = np.zeros((rows, cols), dtype=bool)
    c = _inside(cells, rows, cols)
    m[c[:, 0], c[:, 1]] = True
    return m


def _last_frames(v: _RunView) -> tuple[np.ndarray, np.ndarray]:
    """The obstacle steps in order and the last frame index of each."""
    ends = np.flatnonzero(np.r_[v.step[1:] != v.step[:-1], True])
    return v.step[ends], ends


def _formation_errors(v: _RunView) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(steps, off_desired, deviation)`` per obstacle step.

    From ``metrics.per_step`` where it has the keys; otherwise computed from the
    frames at the end of each step (needs ``desired``): the desired cells
    without an agent, and the least total L1 distance of the agents to the
    desired cells (optimal assignment).
    """
    ps = v.per_step
    if ps and all("off_desired" in p or "deviation" in p for p in ps):
        steps = np.array([p.get("step", i) for i, p in enumerate(ps)], dtype=float)
        off = np.array([p.get("off_desired", np.nan) for p in ps], dtype=float)
        dev = np.array([p.get("deviation", np.nan) for p in ps], dtype=float)
        return steps, off, dev
    if v.desired is None or len(v.desired) == 0:
        raise InvalidInputError(
            "run has no per-step formation errors (metrics.per_step) and no desired "
            "formation to compute them from"
        )
    from scipy.optimize import linear_sum_assignment

    steps, ends = _last_frames(v)
    off = np.zeros(len(ends))
    dev = np.zeros(len(ends))
    for i, k in enumerate(ends):
        want = v.desired + v.center[k]
        have = v.agents[k]
        occupied = {tuple(c) for c in have.tolist()}
        off[i] = sum(tuple(c) not in occupied for c in want.tolist())
        cost = np.abs(have[:, None, :] - want[None, :, :]).sum(axis=2)
        r, c = linear_sum_assignment(cost)
        dev[i] = cost[r, c].sum()
    return steps.astype(float), off, dev


def _snapshot_frames(v: _RunView, snapshots: int) -> list[int]:
    """Frames to show: evenly spaced obstacle steps plus the formation-error peaks.

    Up to ``max(1, snapshots // 3)`` peaks (largest ``off_desired +
    deviation``, at least ``gap`` steps apart), then ``snapshots`` evenly
    spaced steps, dropping those closer than ``gap`` to a peak (the first and
    last steps stay); each step is shown at its last frame.
    """
    if snapshots == 0:
        return []
    steps, ends = _last_frames(v)
    n_steps = len(ends)
    gap = max(1, n_steps // (2 * snapshots))
    peaks: list[int] = []
    try:
        e_steps, off, dev = _formation_errors(v)
    except InvalidInputError:
        e_steps = np.zeros(0)
        off = dev = np.zeros(0)
    if len(e_steps):
        err = np.where(np.isnan(dev), 0.0, dev) + np.where(np.isnan(off), 0.0, off)
        pos = {int(s): i for i, s in enumerate(steps.tolist())}
        for j in np.argsort(-err, kind="stable"):
            if len(peaks) >= max(1, snapshots // 3) or err[j] <= 0:
                break
            i = pos.get(int(e_steps[j]))
            if i is not None and all(abs(i - p) >= gap for p in peaks):
                peaks.append(i)
    even = np.unique(np.rint(np.linspace(0, n_steps - 1, snapshots)).astype(int)).tolist()
    picks = set(peaks)
    for i in even:
        if i in (0, n_steps - 1) or all(abs(i - p) >= gap for p in peaks):
            picks.add(i)
    return sorted(int(ends[i]) for i in picks)


# --------------------------------------------------------------------------- vector figures


def plot_run_summary(run: Any, ax: Axes | None = None, *, snapshots: int = 6) -> Axes:
    """Draw a run: the world, the centre's route and snapshots of the group.

    Static obstacles are black; the centre's route a grey line from a circle
    (start) to the goal (a gold star). At each snapshot -- evenly spaced
    obstacle steps plus the steps where the formation error peaks, each shown
    at its last frame -- the agents are discs of their colours, the moving
    obstacles of that time black and their positions at the next obstacle
    step grey, and the heading (the direction of the centre's next move) a
    red line from the centre. Earlier snapshots are drawn fainter.

    Parameters
    ----------
    run : dict, run object or path
        A ``gridform/run@1`` dict, an object with ``to_dict()`` giving one, or
        a run JSON file.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure is made when omitted.
    snapshots : int
        How many evenly spaced snapshots (the peaks of the formation error
        come on top); 0 draws only the map and the route.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    InvalidInputError
        ``run`` is none of the accepted kinds, or ``snapshots`` is negative.
    FileFormatError
        The run lacks its world or frames.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> run = {"world": {"rows": 6, "cols": 8, "blocked": [[0, 4]]}, "goal": [3, 6],
    ...        "desired": [[0, 0], [0, 1]],
    ...        "frames": [{"t": k, "step": k, "center": [3, 1 + k],
    ...                    "agents": [[3, 1 + k], [3, 2 + k]],
    ...                    "moving_obstacles": [[5 - k, 4]]} for k in range(5)],
    ...        "status": "done"}
    >>> ax = plot_run_summary(run, ax=Figure().add_subplot(), snapshots=2)
    >>> ax.get_title()
    '2 agents, 5 obstacle steps, done'
    """
    if isinstance(snapshots, bool) or not isinstance(snapshots, (int, np.integer)):
        raise InvalidInputError(f"snapshots must be an integer, got {snapshots!r}")
    if snapshots < 0:
        raise InvalidInputError(f"snapshots must be >= 0, got {snapshots}")
    v = _run_view(run)
    rows, cols = v.rows, v.cols
    ax = _new_axes(ax, rows, cols)
    picks = _snapshot_frames(v, int(snapshots))
    moving_now = np.zeros((rows, cols), dtype=bool)
    moving_next = np.zeros((rows, cols), dtype=bool)
    for k in picks:
        moving_now |= _mask(v.moving[k], rows, cols)
        moving_next |= _mask(v.next_moving[k], rows, cols)
    _cells_image(
        ax,
        [(moving_next & ~moving_now, "0.6"), (moving_now, "black"), (v.blocked, "black")],
        rows,
        cols,
    )
    _setup_grid_axes(ax, rows, cols, show_grid=max(rows, cols) <= 100)
    ax.plot(v.center[:, 1], v.center[:, 0], color="0.45", linewidth=1.2, zorder=1.8)
    ax.plot(
        [v.center[0, 1]], [v.center[0, 0]], "o", color="0.45", markerfacecolor="none", zorder=1.8
    )
    if v.goal is not None:
        ax.plot(
            [v.goal[1]],
            [v.goal[0]],
            "*",
            color="gold",
            markeredgecolor="black",
            markersize=14,
            zorder=5,
        )
    n = v.agents.shape[1]
    colors = _agent_colors(n)
    head_len = v.span + 1.5
    for i, k in enumerate(picks):
        alpha = 1.0 if len(picks) == 1 else 0.35 + 0.65 * i / (len(picks) - 1)
        if n:
            coll = _discs(ax, v.agents[k], colors, size=0.8, zorder=3 + i * 1e-3)
            coll.set_alpha(alpha)
        c = v.center[k].astype(float)
        d = (v.next_center[k] - v.center[k]).astype(float)
        if d.any():
            tip = c + d / np.linalg.norm(d) * head_len
            ax.plot([c[1], tip[1]], [c[0], tip[0]], color="red", linewidth=2.0, zorder=4)
        ax.annotate(
            f"l={int(v.step[k])}",
            (c[1], c[0]),
            xytext=(c[1] + v.span + 1, c[0] - v.span - 1),
            fontsize=7,
            color="0.2",
            zorder=5,
        )
    n_steps = len(np.unique(v.step))
    parts = [f"{n} agents", f"{n_steps} obstacle steps"]
    if v.status:
        parts.append(v.status)
    ax.set_title(", ".join(parts))
    return ax


def plot_formation_error(run: Any, ax: Axes | None = None) -> Axes:
    """Draw the formation error over the obstacle steps of a run.

    The number of agents off their designated (desired) cells on the left axis
    (a step line), the total deviation from the desired formation on a twin
    right axis; steps with a move-budget violation are shaded. The values come
    from ``metrics.per_step``, or are computed from the frames and ``desired``
    when the run has no per-step metrics.

    Parameters
    ----------
    run : dict, run object or path
        As in :func:`plot_run_summary`.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure is made when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The left axes (the twin is ``ax.right_ax``).

    Raises
    ------
    InvalidInputError
        The run has neither per-step metrics nor a desired formation.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> run = {"world": {"rows": 4, "cols": 4, "blocked": []},
    ...        "frames": [{"step": 0, "center": [1, 1], "agents": [[1, 1]]}],
    ...        "metrics": {"per_step": [{"step": 0, "off_desired": 1, "deviation": 2},
    ...                                 {"step": 1, "off_desired": 0, "deviation": 0}]}}
    >>> ax = plot_formation_error(run, ax=Figure().add_subplot())
    >>> ax.get_xlabel()
    'obstacle step l'
    """
    v = _run_view(run)
    steps, off, dev = _formation_errors(v)
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(7.0, 2.8)).add_subplot()
    (l1,) = ax.step(steps, off, where="mid", color="tab:blue", label="agents off desired cells")
    ax.set_xlabel("obstacle step l")
    ax.set_ylabel("agents off desired cells", color="tab:blue")
    ax.set_ylim(0, max(1.0, 1.1 * float(np.nanmax(off, initial=0.0))))
    for p in v.per_step:
        if p.get("budget_violation"):
            s = float(p.get("step", 0))
            ax.axvspan(s - 0.5, s + 0.5, color="tab:orange", alpha=0.2, linewidth=0)
    right = ax.twinx()
    (l2,) = right.plot(steps, dev, color="tab:red", label="total deviation")
    right.set_ylabel("total deviation", color="tab:red")
    right.set_ylim(0, max(1.0, 1.1 * float(np.nanmax(dev, initial=0.0))))
    ax.legend(handles=[l1, l2], loc="upper right", fontsize=8)
    ax.right_ax = right  # type: ignore[attr-defined]
    return ax


def save_run_summary(run: Any, path: str | Path, *, snapshots: int = 6, dpi: int = 100) -> Path:
    """Write :func:`plot_run_summary` (and the formation error below it) to a PNG.

    The formation-error panel is added when the run has per-step metrics or a
    desired formation. The figure is made outside pyplot, so nothing is left
    open.

    Parameters
    ----------
    run : dict, run object or path
        As in :func:`plot_run_summary`.
    path : str or Path
        The PNG file to write.
    snapshots : int
        As in :func:`plot_run_summary`.
    dpi : int
        Resolution of the picture.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> run = {"world": {"rows": 4, "cols": 4, "blocked": []},
    ...        "frames": [{"step": 0, "center": [1, 1], "agents": [[1, 1]]}]}
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "summary.png"
    >>> save_run_summary(run, out).exists()
    True
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if isinstance(dpi, bool) or not isinstance(dpi, (int, np.integer)) or dpi < 1:
        raise InvalidInputError(f"dpi must be a positive integer, got {dpi!r}")
    v = _run_view(run)
    try:
        _formation_errors(v)
        with_error = True
    except InvalidInputError:
        with_error = False
    w, h = _figsize(v.rows, v.cols, base=7.0)
    if with_error:
        fig = Figure(figsize=(w, h + 2.4), dpi=dpi, layout="constrained")
        gs = fig.add_gridspec(2, 1, height_ratios=(h, 2.2))
        plot_run_summary(v, ax=fig.add_subplot(gs[0]), snapshots=snapshots)
        plot_formation_error(v, ax=fig.add_subplot(gs[1]))
    else:
        fig = Figure(figsize=(w, h), dpi=dpi, layout="constrained")
        plot_run_summary(v, ax=fig.add_subplot(), snapshots=snapshots)
    FigureCanvasAgg(fig)
    path = Path(path)
    fig.savefig(path, format="png", dpi=dpi)
    return path


# --------------------------------------------------------------------------- rasters


def _window_size(v: _RunView, window: Any) -> tuple[int, int]:
    if window is None:
        if v.rows <= _SMALL_WORLD and v.cols <= _SMALL_WORLD:
            return v.rows, v.cols
        side = 2 * v.span + 9
        return min(side, v.rows), min(side, v.cols)
    if isinstance(window, (int, np.integer)) and not isinstance(window, bool):
        h = w = int(window)
    else:
        try:
            h, w = (int(x) for x in window)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"window must be None, a side length or (rows, cols), got {window!r}"
            ) from None
    if h < 1 or w < 1:
        raise InvalidInputError(f"window must be positive, got {window!r}")
    return min(h, v.rows), min(w, v.cols)


def _window_at(v: _RunView, size: tuple[int, int], k: int) -> tuple[int, int]:
    """Top-left cell of a ``size`` window centred on the group at frame ``k``."""
    h, w = size
    cr, cc = (int(x) for x in v.center[k])
    r0 = min(max(cr - h // 2, 0), v.rows - h)
    c0 = min(max(cc - w // 2, 0), v.cols - w)
    return r0, c0


def _disc(scale: int) -> np.ndarray:
    if scale < 3:
        return np.ones((scale, scale), dtype=bool)
    yy, xx = np.mgrid[0:scale, 0:scale]
    mid = (scale - 1) / 2
    return (yy - mid) ** 2 + (xx - mid) ** 2 <= (0.42 * scale) ** 2


def _index_frame(v: _RunView, k: int, size: tuple[int, int], scale: int) -> np.ndarray:
    """Palette-index raster ``(h*scale, w*scale)`` of frame ``k``."""
    h, w = size
    r0, c0 = _window_at(v, size, k)
    rows, cols = v.rows, v.cols
    origin = np.array([r0, c0])

    def local(cells: np.ndarray) -> np.ndarray:
        return _inside(cells - origin, h, w)

    bg = np.full((h, w), _FREE, dtype=np.uint8)
    if v.desired is not None and len(v.desired):
        c = local(_inside(v.desired + v.center[k], rows, cols))
        bg[c[:, 0], c[:, 1]] = _DESIRED
    if v.goal is not None:
        c = local(v.goal.reshape(1, 2))
        bg[c[:, 0], c[:, 1]] = _GOAL
    c = local(v.next_moving[k])
    bg[c[:, 0], c[:, 1]] = _NEXT
    c = local(v.moving[k])
    bg[c[:, 0], c[:, 1]] = _MOVING
    bg[v.blocked[r0 : r0 + h, c0 : c0 + w]] = _BLOCKED
    fg = np.zeros((h, w), dtype=np.uint8)
    n = v.agents.shape[1]
    if n:
        a = v.agents[k] - origin
        ok = (a[:, 0] >= 0) & (a[:, 0] < h) & (a[:, 1] >= 0) & (a[:, 1] < w)
        idx = np.flatnonzero(ok)
        fg[a[ok, 0], a[ok, 1]] = _AGENT0 + idx % len(AGENT_PALETTE)
    out = np.repeat(np.repeat(bg, scale, axis=0), scale, axis=1)
    if scale >= 4:
        border = np.zeros((scale, scale), dtype=bool)
        border[0, :] = True
        border[:, 0] = True
        lines = np.tile(border, (h, w)) & ((out == _FREE) | (out == _DESIRED))
        out[lines] = _LINE
    d = (v.next_center[k] - v.center[k]).astype(float)
    if d.any():
        start = (v.center[k] - origin + 0.5) * scale
        tip = start + d / np.linalg.norm(d) * (v.span + 1.5) * scale
        m = int(np.ceil(np.abs(tip - start).max())) + 1
        pts = np.rint(np.linspace(start, tip, m)).astype(np.int64)
        thick = max(1, scale // 4)
        for dr in range(thick):
            for dc in range(thick):
                p = pts + np.array([dr - thick // 2, dc - thick // 2])
                p = _inside(p, h * scale, w * scale)
                out[p[:, 0], p[:, 1]] = _HEADING
    fg_up = np.repeat(np.repeat(fg, scale, axis=0), scale, axis=1)
    disc = np.tile(_disc(scale), (h, w))
    on = (fg_up > 0) & disc
    out[on] = fg_up[on]
    return out


def _check_frame(v: _RunView, k: Any) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
        raise InvalidInputError(f"k must be a frame index, got {k!r}")
    n = len(v.t)
    if not -n <= k < n:
        raise InvalidInputError(f"k = {k} is out of range for a run of {n} frames")
    return int(k) % n


def _check_scale(scale: Any) -> int:
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or scale < 1:
        raise InvalidInputError(f"scale must be a positive integer, got {scale!r}")
    return int(scale)


def render_frame(run: Any, k: int, *, window: Any = None, scale: int = 8) -> np.ndarray:
    """An RGB raster of frame ``k`` of a run, ``scale`` pixels per cell.

    Static and moving obstacles black, the moving obstacles' next-step
    positions grey, the desired cells light green, the goal gold, agents as
    discs of their colours, the heading a red line, grid lines between free
    cells (when ``scale >= 4``).

    Parameters
    ----------
    run : dict, run object or path
        As in :func:`plot_run_summary`.
    k : int
        The frame index (negative counts from the end).
    window : None, int or (int, int)
        The cells shown, centred on the group (and kept inside the world):
        ``None`` shows the whole world when it is at most 64 cells a side and
        a square of ``2*span + 9`` cells otherwise (``span`` the group's
        largest distance from its centre over the run); an int is the side
        of a square, a pair ``(rows, cols)`` a rectangle.
    scale : int
        Pixels per cell.

    Returns
    -------
    numpy.ndarray
        ``uint8`` array of shape ``(h * scale, w * scale, 3)``.

    Examples
    --------
    >>> run = {"world": {"rows": 4, "cols": 6, "blocked": [[0, 0]]},
    ...        "frames": [{"step": 0, "center": [2, 2], "agents": [[2, 2]]}]}
    >>> img = render_frame(run, 0, scale=5)
    >>> img.shape, img.dtype.name
    ((20, 30, 3), 'uint8')
    >>> img[2, 2].tolist()  # inside the blocked cell (0, 0)
    [0, 0, 0]
    """
    v = _run_view(run)
    k = _check_frame(v, k)
    scale = _check_scale(scale)
    return _PALETTE[_index_frame(v, k, _window_size(v, window), scale)]


def animate_run(
    run: Any, path: str | Path, *, fps: float = 8, window: Any = None, dpi: int = 80
) -> Path:
    """Write an animation of a run, one picture per frame, as a GIF (or an MP4).

    Each picture is :func:`render_frame` (the window follows the group) under a
    banner with the time ``t`` and the obstacle step ``l`` (when the picture is
    at least 80 pixels wide). GIFs are written with pillow from palette images
    (fast, exact colours, looping forever); pillow merges identical consecutive
    pictures into one frame of the summed duration.
    a path ending in ``.mp4`` needs imageio with imageio-ffmpeg (the ``video``
    extra).

    Parameters
    ----------
    run : dict, run object or path
        As in :func:`plot_run_summary`.
    path : str or Path
        The ``.gif`` (or ``.mp4``) file to write.
    fps : float
        Pictures per second (a GIF rounds each picture's time to 10 ms).
    window : None, int or (int, int)
        As in :func:`render_frame`.
    dpi : int
        Resolution: ``dpi // 10`` pixels per cell (8 at the default), reduced
        so that a picture is at most 1024 pixels a side.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InvalidInputError
        Bad ``fps``/``dpi``/``window``, a suffix other than ``.gif``/``.mp4``,
        or ``.mp4`` without the ``video`` extra.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from PIL import Image
    >>> run = {"world": {"rows": 4, "cols": 6, "blocked": []},
    ...        "frames": [{"t": k, "step": k, "center": [2, 1 + k],
    ...                    "agents": [[2, 1 + k]]} for k in range(3)]}
    >>> out = animate_run(run, pathlib.Path(tempfile.mkdtemp()) / "run.gif")
    >>> with Image.open(out) as im:
    ...     im.n_frames
    3
    """
    if isinstance(fps, bool) or not isinstance(fps, (int, float, np.number)) or not fps > 0:
        raise InvalidInputError(f"fps must be a positive number, got {fps!r}")
    if isinstance(dpi, bool) or not isinstance(dpi, (int, np.integer)) or dpi < 1:
        raise InvalidInputError(f"dpi must be a positive integer, got {dpi!r}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InvalidInputError(f"path must end in .gif or .mp4, got {str(path)!r}")
    if suffix == ".mp4":
        try:
            import imageio.v2 as imageio
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise InvalidInputError(
                f"path {str(path)!r} asks for an MP4 video, which needs the 'video' extra "
                "(pip install 'gridform[video]': imageio and imageio-ffmpeg); "
                "write a .gif instead"
            ) from None
    v = _run_view(run)
    size = _window_size(v, window)
    scale = max(1, min(int(dpi) // 10, 1024 // max(size)))
    banner = 12 if size[1] * scale >= 80 else 0
    pictures = []
    for k in range(len(v.t)):
        idx = _index_frame(v, k, size, scale)
        if banner:
            idx = np.vstack([np.full((banner, idx.shape[1]), _BANNER, dtype=np.uint8), idx])
        pictures.append(idx)
    if suffix == ".mp4":
        _write_mp4(pictures, path, fps, imageio)
        return path
    from PIL import Image, ImageDraw

    palette = _PALETTE.reshape(-1).tolist()
    images = []
    for k, idx in enumerate(pictures):
        im = Image.frombytes("P", (idx.shape[1], idx.shape[0]), np.ascontiguousarray(idx).tobytes())
        im.putpalette(palette)
        if banner:
            ImageDraw.Draw(im).text((3, 0), f"t={int(v.t[k])}  l={int(v.step[k])}", fill=_BLOCKED)
        images.append(im)
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=max(10, 10 * round(100 / float(fps))),  # GIF times are centiseconds
        loop=0,
        optimize=False,
        disposal=1,
    )
    return path


def _write_mp4(pictures: list[np.ndarray], path: Path, fps: float, imageio: Any) -> None:
    h, w = pictures[0].shape
    ph, pw = -h % 16, -w % 16  # pad to the codec's 16-pixel blocks
    with imageio.get_writer(path, fps=float(fps), macro_block_size=16) as writer:
        for idx in pictures:
            rgb = _PALETTE[np.pad(idx, ((0, ph), (0, pw)), constant_values=_FREE)]
            writer.append_data(rgb)
