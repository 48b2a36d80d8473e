"""Pixel tests of the static pictures: what a reader sees, not only that a file was written.

Each picture is rendered with Agg and its pixels are read at the cells that matter:
the agents' colours where the agents are, the wall / moving-obstacle / predicted
colours (distinct) where those are, a legend box outside the map, red where the
waiting relation of a deadlock is drawn. Plans come from the planner and runs
from the simulator, both checked by the independent validator.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from gridform.cli import main
from gridform.grid import named_formation
from gridform.io import load_instance
from gridform.transition import plan_transition
from gridform.validator import validate, validate_run
from gridform.viz import (
    animate_run,
    plot_formation_error,
    plot_paper_figure,
    plot_run_summary,
    plot_transition,
    style,
)
from gridform.viz._draw import AGENT_PALETTE
from gridform.viz.run import _MARGIN, _separated, _snapshot_frames, run_view
from gridform.world import builtin_scenario, load_scenario, run_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _render(fig: Figure) -> np.ndarray:
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int)


def _px(ax, img: np.ndarray, r: float, c: float) -> np.ndarray:
    """The pixel at the center of cell (r, c) of ``ax``."""
    x, y = ax.transData.transform((c, r))
    return img[int(img.shape[0] - y), int(x)]


def _close(pixel, color, tol: int = 10) -> bool:
    want = style.rgb(color) if isinstance(color, str) else color
    return int(np.abs(np.asarray(pixel) - np.asarray(want)).max()) <= tol


def _legend_box(ax, img: np.ndarray) -> np.ndarray:
    """The legend's pixels; asserts it is drawn outside the map (covers no cell)."""
    leg = ax.get_legend()
    assert leg is not None
    box = leg.get_window_extent()
    axbox = ax.get_window_extent()
    assert box.x0 >= axbox.x1 - 1 or box.y0 >= axbox.y1 - 1  # right of / above the axes
    h = img.shape[0]
    return img[int(h - box.y1) : int(h - box.y0), int(box.x0) : int(box.x1)]


@pytest.fixture(scope="module")
def two_gates():
    run = run_scenario(load_scenario(EXAMPLES / "two_gates.toml"))
    d = run.to_dict()
    assert validate_run(d) == []
    return d


# --------------------------------------------------------------------------- plans


def test_transition_picture_pixels():
    obstacles = np.zeros((41, 41), dtype=bool)
    obstacles[22:25, 19:23] = True  # inside the V, below the line
    start = named_formation("line", 20, (41, 41))
    target = named_formation("v", 20, (41, 41))
    plan = plan_transition(start, target, obstacles=obstacles)
    assert plan.status == "done" and validate(plan) == []
    fig = Figure(figsize=(9, 6), dpi=100, layout="constrained")
    ax = plot_transition(plan, ax=fig.add_subplot())
    img = _render(fig)
    # zoomed to the agents: far less than the 41 x 41 grid
    (x0, x1), (y1, y0) = ax.get_xlim(), ax.get_ylim()
    assert (x1 - x0) * (y1 - y0) < 0.5 * 41 * 41
    # the legend: a box with dark handles and text, outside the map
    legend = _legend_box(ax, img)
    assert (legend.max(axis=2) < 120).sum() > 200
    # each agent's colour at its assigned target (the cross's center)
    for i, (r, c) in enumerate(plan.assigned):
        assert _close(_px(ax, img, r, c), AGENT_PALETTE[i % 20], tol=40), i
    # obstacle cells in the wall colour
    for r, c in np.argwhere(obstacles):
        if x0 < c < x1 and y0 < r < y1:
            assert _close(_px(ax, img, r + 0.3, c + 0.3), style.WALL)


def test_deadlock_picture_shows_the_waiting_relation():
    inst = load_instance(EXAMPLES / "counterexample.json")
    plan = plan_transition(inst.start, inst.target, shape=inst.shape, policy="paper")
    assert plan.status == "deadlock" and validate(plan) == []
    fig = Figure(figsize=(7, 4), dpi=100, layout="constrained")
    ax = plot_transition(plan, ax=fig.add_subplot())
    title = ax.get_title()
    assert "makespan" not in title
    assert f"deadlock at step {plan.deadlock.step}" in title and "2 on a cycle" in title
    img = _render(fig)
    red = (np.abs(img - style.rgb(style.WAIT)).max(axis=2) <= 20).sum()
    assert red > 300  # arrows, rings and outlined next cells
    for i, (r, c) in enumerate(plan.trajectory[-1]):  # filled discs where they wait
        assert _close(_px(ax, img, r, c), AGENT_PALETTE[i])
    legend = _legend_box(ax, img)
    assert (np.abs(legend - style.rgb(style.WAIT)).max(axis=2) <= 20).sum() > 10


# --------------------------------------------------------------------------- runs


def test_summary_pixels(two_gates):
    fig = Figure(figsize=(9, 8), dpi=100, layout="constrained")
    ax = plot_run_summary(two_gates, ax=fig.add_subplot())
    img = _render(fig)
    v = run_view(two_gates)
    assert ax.get_title() == f"5 agents, {two_gates['metrics']['steps']} obstacle steps, goal"
    picks = _separated(v, _snapshot_frames(v, 6))
    last = picks[-1]  # drawn last and not faded
    for i, (r, c) in enumerate(v.agents[last]):
        assert _close(_px(ax, img, r, c), AGENT_PALETTE[i]), i
    # a wall cell, a moving obstacle of a snapshot, the goal: three distinct colours
    wr, wc = next(
        (r, c)
        for r, c in np.argwhere(v.blocked)
        if all((r, c) != tuple(a) for k in picks for a in v.agents[k])
    )
    wall = _px(ax, img, wr + 0.35, wc + 0.35)
    assert _close(wall, style.WALL)
    near = [
        k
        for k in picks
        if len(v.moving[k]) and np.abs(v.moving[k] - v.center[k]).max(axis=1).min() <= v.span + 3
    ]
    assert near, "the cart passes the group in this scenario"
    r, c = v.moving[near[0]][np.abs(v.moving[near[0]] - v.center[near[0]]).max(axis=1).argmin()]
    moving = _px(ax, img, r + 0.4, c + 0.4)  # off the step number in the cell's middle
    assert _close(moving, style.MOVING, tol=30)
    assert np.abs(wall - moving).max() > 60  # a moving obstacle does not look like a wall
    gr, gc = two_gates["goal"]
    assert _close(_px(ax, img, gr, gc), style.GOAL, tol=30)
    legend = _legend_box(ax, img)
    for color in (style.WALL, style.MOVING_NEXT, style.HEADING):
        assert (np.abs(legend - style.rgb(color)).max(axis=2) <= 10).sum() > 10, color


def test_summary_does_not_merge_moving_obstacles(two_gates):
    """Only each snapshot's own moving obstacles near its group are drawn (no fake wall)."""
    fig = Figure(figsize=(9, 8), dpi=100)
    ax = plot_run_summary(two_gates, ax=fig.add_subplot())
    img = _render(fig)
    v = run_view(two_gates)
    picks = _separated(v, _snapshot_frames(v, 6))
    shown = {(r, c) for k in picks for r, c in v.moving[k].tolist()}
    every = {(r, c) for m in v.moving for r, c in m.tolist()}
    assert every - shown  # cells the cart held at other times
    for r, c in sorted(every - shown - {tuple(x) for m in v.next_moving for x in m.tolist()}):
        assert not _close(_px(ax, img, r + 0.4, c + 0.4), style.MOVING, tol=30), (r, c)


def test_formation_error_axes():
    d = {
        "world": {"rows": 4, "cols": 4, "blocked": []},
        "frames": [{"step": 0, "center": [1, 1], "agents": [[1, 1]]}],
        "metrics": {
            "per_step": [{"step": s, "off_desired": s % 3, "deviation": 2.5 * s} for s in range(9)]
        },
    }
    fig = Figure(figsize=(7, 3), dpi=100, layout="constrained")
    ax = plot_formation_error(d, ax=fig.add_subplot())
    img = _render(fig)
    ticks = ax.get_yticks()
    assert len(ticks) >= 2 and np.all(ticks == np.round(ticks))  # a count: integer ticks
    leg = ax.get_legend().get_window_extent()
    assert leg.y0 >= ax.get_window_extent().y1 - 1  # above the curves, never on them
    blue = (np.abs(img - (31, 119, 180)).max(axis=2) <= 10).sum()
    assert blue > 100


def test_gif_colours_match_the_pngs(tmp_path, two_gates):
    v = run_view(two_gates)
    k = next(k for k in range(len(v.t)) if len(v.moving[k]) and len(v.next_moving[k]))
    out = animate_run(two_gates, tmp_path / "run.gif", dpi=100)
    with Image.open(out) as im:
        im.seek(k)
        img = np.asarray(im.convert("RGB")).astype(int)
    top, left, _, _ = _MARGIN
    s = 10

    def at(r, c):  # the world is 21 x 22: shown whole, no window offset
        return img[top + r * s + s // 2, left + c * s + s // 2]

    for i, (r, c) in enumerate(v.agents[k]):
        assert _close(at(r, c), AGENT_PALETTE[i], tol=0)
    r, c = np.argwhere(v.blocked)[0]
    assert _close(at(r, c), style.WALL, tol=0)
    r, c = v.moving[k][0]
    assert _close(at(r, c), style.MOVING, tol=0)
    nxt = {tuple(x) for x in v.next_moving[k].tolist()} - {tuple(x) for x in v.moving[k].tolist()}
    r, c = sorted(nxt)[0]
    assert _close(at(r, c), style.MOVING_NEXT, tol=0)
    gr, gc = two_gates["goal"]
    assert _close(at(gr, gc), style.GOAL, tol=0)  # the star's center
    wall, moving, pred = at(*np.argwhere(v.blocked)[0]), at(*v.moving[k][0]), at(r, c)
    assert (
        min(np.abs(wall - moving).max(), np.abs(wall - pred).max(), np.abs(moving - pred).max())
        > 60
    )


# --------------------------------------------------------------------------- Figs. 1-2


@pytest.mark.parametrize("name", ["corridor", "diagonal"])
def test_paper_figure(name):
    run = run_scenario(builtin_scenario(name))
    d = run.to_dict()
    assert validate_run(d) == []
    fig = plot_paper_figure(d, panels=6)
    img = _render(fig)
    panels = [ax for ax in fig.axes if ax.get_title().startswith("l = ")]
    assert len(panels) == 6
    steps = [int(ax.get_title()[4:]) for ax in panels]
    assert steps == sorted(steps) and len(set(steps)) == 6
    black = (img.max(axis=2) <= 5).sum()
    grey = (np.abs(img - 153).max(axis=2) <= 3).sum()  # O(l+1): matplotlib "0.6"
    red = ((img[..., 0] > 200) & (img[..., 1] < 30) & (img[..., 2] < 30)).sum()
    assert black > 2000 and grey > 500 and red > 200


def test_demo_paper_figure_cli(tmp_path, capsys):
    assert (
        main(["demo", "diagonal", "--out", str(tmp_path), "--paper-figure", "-q", "--no-animation"])
        == 0
    )
    assert "paper_figure.png" in capsys.readouterr().out
    with Image.open(tmp_path / "paper_figure.png") as im:
        assert im.size[0] > 600
    run = json.loads((tmp_path / "run.json").read_text())
    assert validate_run(run) == []


def test_run_transition_picture_tells_moving_obstacles_from_walls():
    from gridform.cli._simulate import busiest_transition

    run = run_scenario(load_scenario(EXAMPLES / "two_gates.toml"))
    plan = busiest_transition(run)
    assert validate(plan) == []
    fig = Figure(figsize=(8, 6), dpi=100, layout="constrained")
    ax = plot_transition(plan, ax=fig.add_subplot())
    img = _render(fig)
    moving = {tuple(c) for c in plan["moving_obstacles"]}
    walls = {tuple(c) for c in plan["obstacles"]} - moving
    assert moving and walls
    (x0, x1), (y1, y0) = ax.get_xlim(), ax.get_ylim()
    for cells, color in ((moving, style.MOVING), (walls, style.WALL)):
        seen = [(r, c) for r, c in cells if x0 < c < x1 and y0 < r < y1]
        assert seen
        for r, c in seen:
            assert _close(_px(ax, img, r + 0.3, c + 0.3), color), (r, c, color)
