"""Tests of gridform.viz: plans, obstacle steps, run summaries, rasters and animations.

Plans and runs are built by hand (dicts and namespaces), so these tests do not
depend on the planners. Pictures are checked through the artists they return,
the pixels of the rasters, and the size / frame count of the written files.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.quiver import Quiver
from matplotlib.text import Annotation
from PIL import Image

from gridform.exceptions import FileFormatError, InvalidInputError
from gridform.viz import (
    animate_run,
    plot_formation_error,
    plot_run_summary,
    plot_step,
    plot_transition,
    render_frame,
    save_run_summary,
    save_transition_png,
)
from gridform.viz._draw import AGENT_PALETTE
from gridform.viz.run import _BASE_COLORS, _MARGIN, _snapshot_frames, run_view
from gridform.viz.style import WALL, rgb


@pytest.fixture(autouse=True)
def _no_figure_leaks():
    before = set(plt.get_fignums())
    yield
    leaked = set(plt.get_fignums()) - before
    plt.close("all")
    assert not leaked, f"figures left open: {sorted(leaked)}"


def _axes() -> Axes:
    return Figure().add_subplot()


# --------------------------------------------------------------------------- plans


def _traj() -> np.ndarray:
    return np.array(
        [
            [[0, 0], [2, 0], [4, 0]],
            [[0, 1], [2, 1], [4, 1]],
            [[0, 2], [1, 1], [4, 2]],
            [[0, 3], [0, 1], [4, 3]],
        ]
    )


def _plan_ns(**kw):
    traj = _traj()
    obs = np.zeros((5, 6), dtype=bool)
    obs[2:4, 3] = True
    fields = dict(
        shape=(5, 6),
        obstacles=obs,
        start=traj[0],
        target=traj[-1][::-1],
        assigned=traj[-1],
        paths=tuple(traj[:, i] for i in range(3)),
        trajectory=traj,
        status="done",
        metrics=SimpleNamespace(makespan=3),
    )
    fields.update(kw)
    return SimpleNamespace(**fields)


def _plan_dict() -> dict:
    traj = _traj()
    return {
        "format": "gridform/plan@1",
        "grid": {"rows": 5, "cols": 6},
        "obstacles": [[2, 3], [3, 3]],
        "start": traj[0].tolist(),
        "target": traj[-1].tolist(),
        "targets": traj[-1].tolist(),
        "paths": [traj[:, i].tolist() for i in range(3)],
        "trajectory": traj.tolist(),
        "following": False,
        "status": "done",
        "metrics": {"makespan": 3, "sum_of_costs": 7},
    }


def _trajectory_lines(ax: Axes) -> list[np.ndarray]:
    """The polylines of the LineCollection with one segment per agent (len > 2)."""
    for coll in ax.collections:
        if isinstance(coll, LineCollection):
            segs = coll.get_segments()
            if segs and len(segs[0]) > 2:
                return segs
    return []


def test_plot_transition_object_draws_everything():
    ax = plot_transition(_plan_ns(), ax=_axes())
    assert isinstance(ax, Axes)
    assert ax.get_title() == "3 agents, makespan 3, done"
    # trajectories as (x=col, y=row) polylines
    lines = _trajectory_lines(ax)
    assert len(lines) == 3
    # each route through its cells, shifted by a small offset of its own
    np.testing.assert_allclose(lines[1], _traj()[:, 1, ::-1], atol=0.2)
    offsets = [ln[0] - _traj()[0, i, ::-1] for i, ln in enumerate(lines)]
    assert len({tuple(np.round(o, 6)) for o in offsets}) == 3
    # start discs (hollow) at x=col, y=row
    discs = [c for c in ax.collections if isinstance(c, EllipseCollection)]
    assert len(discs) == 1
    np.testing.assert_array_equal(discs[0].get_offsets(), _traj()[0][:, ::-1])
    # y axis inverted: row 0 at the top
    bottom, top = ax.get_ylim()
    assert bottom > top
    assert ax.get_xlim() == (-0.5, 5.5)
    # obstacles raster: slate where O is set, transparent elsewhere
    img = ax.get_images()[0].get_array()
    assert img.shape == (5, 6, 4)
    assert img[2, 3, 3] == 1.0
    np.testing.assert_allclose(img[2, 3, :3] * 255, rgb(WALL), atol=0.5)
    assert img[0, 0, 3] == 0.0
    assert ax.get_legend() is not None


def test_plot_transition_dict_and_file(tmp_path):
    d = _plan_dict()
    ax = plot_transition(d, ax=_axes())
    assert ax.get_title() == "3 agents, makespan 3, done"
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(d))
    ax2 = plot_transition(path, ax=_axes())
    assert ax2.get_title() == ax.get_title()
    assert len(_trajectory_lines(ax2)) == 3


def test_plot_transition_obstacle_matrix_in_dict():
    d = _plan_dict()
    obs = np.zeros((5, 6), dtype=bool)
    obs[1, 1] = True
    d["obstacles"] = obs.tolist()
    with pytest.raises(FileFormatError, match="field 'obstacles': item 0 must be a"):
        plot_transition(d, ax=_axes())  # a plan@1 dict lists cells: checked as load_plan does
    del d["format"]  # a dict without a format is drawn as far as it goes
    img = plot_transition(d, ax=_axes()).get_images()[0].get_array()
    assert img[1, 1, 3] == 1.0 and img[2, 3, 3] == 0.0


def test_plot_transition_options():
    ax = plot_transition(_plan_ns(), ax=_axes(), show_paths=False, show_grid=False, annotate=True)
    assert _trajectory_lines(ax) == []
    assert [t.get_text() for t in ax.texts] == ["0", "1", "2"]
    assert len(ax.get_xticks(minor=True)) == 0  # no cell borders


def test_plot_transition_falls_back_to_paths():
    plan = _plan_ns(trajectory=None, status="deadlock", metrics=None)
    ax = plot_transition(plan, ax=_axes())
    assert ax.get_title() == "3 agents, deadlock"
    assert len(_trajectory_lines(ax)) == 3


def test_plot_transition_new_figure():
    ax = plot_transition(_plan_ns())
    assert ax.figure in [plt.figure(n) for n in plt.get_fignums()]
    plt.close(ax.figure)


def test_plot_transition_bad_input():
    with pytest.raises(InvalidInputError, match=r"plan must be a TransitionPlan.*got int"):
        plot_transition(3, ax=_axes())
    with pytest.raises(
        FileFormatError,
        match=r"plan format must be one of \('gridform/plan@1', 'gridform/plan@2'\), got 'x'",
    ):
        plot_transition({"format": "x"}, ax=_axes())
    with pytest.raises(FileFormatError, match="no 'grid'"):
        plot_transition({"start": [[0, 0]]}, ax=_axes())
    with pytest.raises(InvalidInputError, match=r"plan start must be a list of \[row, col\]"):
        plot_transition({"grid": {"rows": 2, "cols": 2}, "start": [1, 2, 3]}, ax=_axes())


def test_plot_transition_bad_file(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(FileFormatError, match="is not JSON"):
        plot_transition(p, ax=_axes())
    with pytest.raises(InvalidInputError, match="cannot be read"):
        plot_transition(tmp_path / "missing.json", ax=_axes())


def test_save_transition_png(tmp_path):
    out = save_transition_png(_plan_ns(), tmp_path / "t.png", dpi=50)
    assert out == tmp_path / "t.png"
    with Image.open(out) as im:
        assert im.format == "PNG"
        small = im.size
    save_transition_png(_plan_dict(), tmp_path / "t2.png", dpi=100)
    with Image.open(tmp_path / "t2.png") as im:
        # twice the size, to the pixel (matplotlib 3.10 rounds the tight box 1 px wider)
        assert all(abs(big - 2 * half) <= 1 for big, half in zip(im.size, small))
    with pytest.raises(InvalidInputError, match="dpi must be a positive integer, got 0"):
        save_transition_png(_plan_ns(), tmp_path / "t3.png", dpi=0)


def test_plot_transition_real_plan():
    from gridform import transition
    from gridform.grid import named_formation

    start = named_formation("line", 3, (7, 7))
    target = named_formation("v", 3, (7, 7))
    plan = transition.plan_transition(start, target)
    ax = plot_transition(plan, ax=_axes())
    assert ax.get_title().startswith("3 agents, makespan ")


# --------------------------------------------------------------------------- one step


def _step_inputs():
    o_now = np.zeros((5, 5), dtype=bool)
    o_now[0, 2] = True
    o_next = np.zeros((5, 5), dtype=bool)
    o_next[0, 2] = o_next[1, 2] = True
    before = np.array([[2, 1], [2, 3]])
    traj = np.array([before, [[2, 0], [2, 3]], [[3, 0], [2, 4]]])
    return before, traj, o_now, o_next


def test_plot_step_layers():
    before, traj, o_now, o_next = _step_inputs()
    ax = plot_step(before, traj, o_now, o_next, ax=_axes(), desired=before, heading=(-1, 0))
    assert isinstance(ax, Axes)
    img = ax.get_images()[0].get_array()
    np.testing.assert_allclose(img[0, 2], (0, 0, 0, 1))  # O(l) black
    np.testing.assert_allclose(img[1, 2], (0.6, 0.6, 0.6, 1))  # O(l+1) grey
    assert img[3, 3, 3] == 0
    quivers = [c for c in ax.collections if isinstance(c, Quiver)]
    assert len(quivers) == 1
    assert quivers[0].N == 3  # three unit moves (one agent stayed once)
    np.testing.assert_array_equal(quivers[0].U, [-1, 0, 1])  # dcol of each move
    (heading,) = ax.lines
    assert heading.get_color() == "red"
    np.testing.assert_allclose(heading.get_xydata()[0], (2, 2))  # from the grid center
    assert heading.get_xydata()[1][1] < 2  # heading up = towards row 0


def test_plot_step_legend():
    before, traj, o_now, o_next = _step_inputs()
    ax = plot_step(before, traj, o_now, o_next, ax=_axes(), legend=True)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "obstacles O(l)" in labels and "predicted O(l+1)" in labels
    assert plot_step(before, traj, o_now, o_next, ax=_axes()).get_legend() is None


def test_plot_step_without_moves():
    before, _, o_now, o_next = _step_inputs()
    ax = plot_step(before, None, o_now, o_next, ax=_axes())
    assert not [c for c in ax.collections if isinstance(c, Quiver)]
    assert len(ax.lines) == 0


def test_plot_step_bad_input():
    before, traj, o_now, o_next = _step_inputs()
    with pytest.raises(InvalidInputError, match=r"trajectory must be a \(T\+1, 2, 2\) array"):
        plot_step(before, traj[:, :1], o_now, o_next, ax=_axes())
    with pytest.raises(InvalidInputError, match="O_now must be an"):
        plot_step(before, traj, o_now[0], o_next, ax=_axes())
    with pytest.raises(InvalidInputError, match="O_next"):
        plot_step(before, traj, o_now, o_next[:3], ax=_axes())
    with pytest.raises(InvalidInputError, match="heading must be a non-zero"):
        plot_step(before, traj, o_now, o_next, ax=_axes(), heading=(0, 0))
    with pytest.raises(InvalidInputError, match="positions_before must be an"):
        plot_step([1, 2], traj, o_now, o_next, ax=_axes())


# --------------------------------------------------------------------------- runs

DESIRED = [[0, 0], [1, -1], [1, 1]]


def _run(n_frames: int = 12, rows: int = 8, cols: int = 20, per_step: bool = True) -> dict:
    """A group of 3 going right along row 3, one column per frame, 2 frames a step."""
    frames = []
    for k in range(n_frames):
        cen = [3, 2 + k]
        agents = [[3 + dr, 2 + k + dc] for dr, dc in DESIRED]
        if k in (6, 7):  # squeezed into a column at step 3
            agents = [[2, 2 + k], [3, 2 + k], [4, 2 + k]]
        step = k // 2
        frames.append(
            {
                "t": k,
                "step": step,
                "center": cen,
                "agents": agents,
                "moving_obstacles": [[7 - step, 15]],
            }
        )
    run = {
        "format": "gridform/run@1",
        "world": {"rows": rows, "cols": cols, "blocked": [[0, c] for c in range(cols)]},
        "moves_per_step": 2,
        "desired": DESIRED,
        "goal": [3, cols - 2],
        "frames": frames,
        "status": "done",
        "metrics": {},
    }
    if per_step:
        run["metrics"]["per_step"] = [
            {
                "step": s,
                "off_desired": 2 if s == 3 else 0,
                "deviation": 4 if s == 3 else 0,
                "moves": 6,
                "forced": int(s == 4),
            }
            for s in range(n_frames // 2)
        ]
    return run


def test_run_view_next_obstacles_and_heading():
    v = run_view(_run())
    # frames 0, 1 are step 0: the next step's moving obstacles are those of frame 2
    np.testing.assert_array_equal(v.next_moving[0], [[6, 15]])
    np.testing.assert_array_equal(v.next_moving[1], [[6, 15]])
    assert len(v.next_moving[-1]) == 0
    np.testing.assert_array_equal(v.next_center[0] - v.center[0], [0, 1])
    np.testing.assert_array_equal(v.next_center[-1], v.center[-1])
    assert v.span == 1


def test_run_view_bad_input():
    with pytest.raises(InvalidInputError, match=r"run must be a gridform/run@1 dict.*got list"):
        run_view([])
    with pytest.raises(FileFormatError, match="run format must be 'gridform/run@1', got 'y'"):
        run_view({"format": "y"})
    with pytest.raises(FileFormatError, match="no 'world'"):
        run_view({"frames": []})
    with pytest.raises(FileFormatError, match="no frames"):
        run_view({"world": {"rows": 2, "cols": 2}, "frames": []})
    run = _run()
    run["frames"][3]["agents"] = run["frames"][3]["agents"][:2]
    with pytest.raises(FileFormatError, match="run frame 3 has 2 agents, frame 0 has 3"):
        run_view(run)


def test_run_object_with_to_dict_and_file(tmp_path):
    run = _run()
    obj = SimpleNamespace(to_dict=lambda: run)
    assert plot_run_summary(obj, ax=_axes()).get_title() == "3 agents, 5 obstacle steps, done"
    p = tmp_path / "run.json"
    p.write_text(json.dumps(run))
    assert render_frame(p, 0).shape == (8 * 8, 20 * 8, 3)


def test_snapshots_include_the_error_peak():
    v = run_view(_run(n_frames=40, cols=50))
    picks = _snapshot_frames(v, 3)
    steps = v.step[picks].tolist()
    assert 3 in steps  # the peak of the formation error
    assert steps[0] == 0 and steps[-1] == 19
    assert all(v.step[k + 1] != v.step[k] for k in picks if k + 1 < len(v.step))  # step ends
    assert _snapshot_frames(v, 0) == []


def test_plot_run_summary():
    ax = plot_run_summary(_run(), ax=_axes(), snapshots=2)
    assert isinstance(ax, Axes)
    assert ax.get_title() == "3 agents, 5 obstacle steps, done"
    heads = [t for t in ax.texts if isinstance(t, Annotation) and t.arrow_patch is not None]
    assert heads  # heading arrows: short, at the group center
    for t in heads:
        (x0, y0), (x1, y1) = t.xyann, t.xy
        assert np.hypot(x1 - x0, y1 - y0) == pytest.approx(1.6)
    route = ax.lines[0]
    np.testing.assert_array_equal(route.get_xdata(), np.arange(2, 14))
    discs = [c for c in ax.collections if isinstance(c, EllipseCollection)]
    labels = [t for t in ax.texts if t.get_text().startswith("l=")]
    assert len(discs) == len({int(t.get_text()[2:]) for t in labels})
    (x_lo, x_hi), (y_hi, y_lo) = ax.get_xlim(), ax.get_ylim()
    for t in labels:  # inside the axes
        x, y = t.get_position()
        assert x_lo < x < x_hi and y_lo < y < y_hi
    img = ax.get_images()[0].get_array()
    assert img[0, 5, 3] == 1.0  # blocked row 0
    assert ax.get_legend() is not None
    bare = plot_run_summary(_run(), ax=_axes(), snapshots=0)
    assert not [c for c in bare.collections if isinstance(c, EllipseCollection)]


def test_plot_run_summary_bad_snapshots():
    with pytest.raises(InvalidInputError, match="snapshots must be >= 0, got -1"):
        plot_run_summary(_run(), ax=_axes(), snapshots=-1)
    with pytest.raises(InvalidInputError, match=r"snapshots must be an integer, got 2\.5"):
        plot_run_summary(_run(), ax=_axes(), snapshots=2.5)


def test_plot_formation_error_from_metrics():
    ax = plot_formation_error(_run(), ax=_axes())
    assert isinstance(ax, Axes)
    off_line = ax.lines[0]
    np.testing.assert_array_equal(off_line.get_ydata(), [0, 0, 0, 2, 0, 0])
    dev_line = ax.right_ax.lines[0]
    np.testing.assert_array_equal(dev_line.get_ydata(), [0, 0, 0, 4, 0, 0])
    assert len(ax.patches) == 1  # the budget violation at step 4


def test_plot_formation_error_computed_from_frames():
    ax = plot_formation_error(_run(per_step=False), ax=_axes())
    # step 3 ends at frame 7: agents (2,9), (3,9), (4,9); desired (3,9), (4,8), (4,10)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), [0, 0, 0, 2, 0, 0])
    # least total L1 distance: (2,9)->(4,8) 3, (3,9)->(3,9) 0, (4,9)->(4,10) 1
    np.testing.assert_array_equal(ax.right_ax.lines[0].get_ydata(), [0, 0, 0, 4, 0, 0])


def test_plot_formation_error_needs_data():
    run = _run(per_step=False)
    del run["desired"]
    with pytest.raises(InvalidInputError, match="no per-step formation errors"):
        plot_formation_error(run, ax=_axes())


def test_plot_formation_error_new_figure():
    before = set(plt.get_fignums())
    ax = plot_formation_error(_run())
    # drawn on a new pyplot figure of its own, with the same lines as on a given axes
    assert ax.figure.number not in before
    assert ax.figure in [plt.figure(n) for n in plt.get_fignums()]
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), [0, 0, 0, 2, 0, 0])
    plt.close(ax.figure)
    assert ax.figure.number not in plt.get_fignums()


def test_save_run_summary(tmp_path):
    out = save_run_summary(_run(), tmp_path / "s.png")
    with Image.open(out) as im:
        assert im.format == "PNG"
        w, h = im.size
    run = _run(per_step=False)
    del run["desired"]
    save_run_summary(run, tmp_path / "s2.png")  # no error panel
    with Image.open(tmp_path / "s2.png") as im:
        assert im.size[0] == w and im.size[1] < h


# --------------------------------------------------------------------------- rasters


def _rgb(color) -> list[int]:
    return list(color)


def test_render_frame_colours():
    run = _run()
    s = 8
    img = render_frame(run, 0, scale=s)
    assert img.shape == (8 * s, 20 * s, 3) and img.dtype == np.uint8

    def at(r, c):  # the center pixel of cell (r, c)
        return img[r * s + s // 2, c * s + s // 2].tolist()

    assert at(0, 4) == _rgb(_BASE_COLORS[2])  # blocked
    assert at(7, 15) == [0, 0, 0]  # moving obstacle now
    assert at(6, 15) == _rgb(_BASE_COLORS[4])  # its next-step position: grey
    assert at(3, 18) == _rgb(_BASE_COLORS[6])  # goal
    for i, (r, c) in enumerate([[3, 2], [4, 1], [4, 3]]):
        assert at(r, c) == _rgb(AGENT_PALETTE[i])
    # the corner of an agent's cell is not the agent's colour (a disc)
    assert img[4 * s + 1, 1 * s + 1].tolist() != _rgb(AGENT_PALETTE[1])
    # heading to the right: red pixels on row 3, right of the center
    assert at(3, 3)[0] > 200 or img[3 * s + s // 2, 3 * s + 1].tolist() == [220, 0, 0]
    # grid line on the top border of a free cell
    assert img[5 * s, 10 * s + 3].tolist() == _rgb(_BASE_COLORS[1])
    # desired cells while squeezed (frame 6, center (3, 8)): (4, 7) is free, light
    img6 = render_frame(run, 6, scale=s)
    assert img6[4 * s + s // 2, 7 * s + s // 2].tolist() == _rgb(_BASE_COLORS[5])


def test_render_frame_windows():
    run = _run()
    assert render_frame(run, 0, window=5, scale=2).shape == (10, 10, 3)
    assert render_frame(run, -1, window=(3, 100), scale=1).shape == (3, 20, 3)
    # the window stays inside the world: at frame 0 (center col 2) it starts at col 0
    win = render_frame(run, 0, window=6, scale=1)
    full = render_frame(run, 0, scale=1)
    np.testing.assert_array_equal(win, full[0:6, 0:6])
    # a big world is cropped to 2*span + 9 cells around the group by default
    big = _run(rows=100, cols=120)
    assert render_frame(big, 0, scale=2).shape == (2 * 11, 2 * 11, 3)


def test_render_frame_bad_input():
    run = _run()
    with pytest.raises(InvalidInputError, match="k = 12 is out of range for a run of 12 frames"):
        render_frame(run, 12)
    with pytest.raises(InvalidInputError, match=r"k must be a frame index, got 1\.0"):
        render_frame(run, 1.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="scale must be a positive integer, got 0"):
        render_frame(run, 0, scale=0)
    with pytest.raises(InvalidInputError, match="window must be None, a side length"):
        render_frame(run, 0, window="big")
    with pytest.raises(InvalidInputError, match=r"window must be positive, got \(0, 3\)"):
        render_frame(run, 0, window=(0, 3))


def test_animate_run_gif(tmp_path):
    run = _run()
    out = animate_run(run, tmp_path / "run.gif", fps=10)
    assert out == tmp_path / "run.gif"
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 12
        top, left, bottom, right = _MARGIN  # axes and the caption around the grid
        assert im.size == (left + 20 * 8 + right, top + 8 * 8 + bottom)  # 8 px a cell
        assert im.info["duration"] == 100
        assert im.info["loop"] == 0
        im.seek(5)
        frame5 = np.asarray(im.convert("RGB"))
    grid = frame5[top : top + 8 * 8, left : left + 20 * 8]
    np.testing.assert_array_equal(grid, render_frame(run, 5))
    caption = frame5[top + 8 * 8 + 14 :, left:]
    assert (caption == 0).all(axis=2).sum() > 20  # black text below the grid
    assert (frame5[:, : left - 6] == 0).all(axis=2).sum() > 20  # row numbers on the left


def test_animate_run_window_and_dpi(tmp_path):
    out = animate_run(_run(), tmp_path / "w.gif", window=6, dpi=40)
    with Image.open(out) as im:
        assert im.size == (6 * 4, 6 * 4)  # too narrow for a banner
        # the window follows the group, so some consecutive pictures are identical:
        # pillow merges them and adds up their durations
        durations = []
        for i in range(im.n_frames):
            im.seek(i)
            durations.append(im.info["duration"])
    assert len(durations) < 12
    assert sum(durations) == 12 * 120  # 8 fps: 120 ms a picture


def test_animate_run_writes_every_frame_of_a_long_run(tmp_path):
    # its speed is measured by benchmarks/bench_animate.py, not asserted here
    run = _run(n_frames=100, rows=40, cols=110)
    out = animate_run(run, tmp_path / "long.gif")
    with Image.open(out) as im:
        assert im.n_frames == 100  # the group moves every frame: no two pictures merge
        assert im.size[0] <= 1024 and im.size[1] <= 1024


def test_animate_run_bad_input(tmp_path):
    with pytest.raises(InvalidInputError, match=r"path must end in \.gif or \.mp4, got .*run\.avi"):
        animate_run(_run(), tmp_path / "run.avi")
    with pytest.raises(InvalidInputError, match="fps must be a positive number, got 0"):
        animate_run(_run(), tmp_path / "run.gif", fps=0)
    with pytest.raises(InvalidInputError, match="dpi must be a positive integer, got -1"):
        animate_run(_run(), tmp_path / "run.gif", dpi=-1)


@pytest.mark.skipif(
    importlib.util.find_spec("imageio_ffmpeg") is not None, reason="imageio-ffmpeg is installed"
)
def test_animate_run_mp4_needs_video_extra(tmp_path):
    with pytest.raises(InvalidInputError, match=r"needs the 'video' extra"):
        animate_run(_run(), tmp_path / "run.mp4")
    assert not (tmp_path / "run.mp4").exists()


# --------------------------------------------------------------------------- layering


def test_import_does_not_load_matplotlib():
    code = "import sys, gridform.viz; print('matplotlib' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "False"
