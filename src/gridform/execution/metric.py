"""Metric trajectories: an execution in a world frame, in metres and seconds.

Conventions (REP-103). The world frame is right-handed, ``x`` forward (east on a
map), ``y`` left (north), ``z`` up, yaw counter-clockwise from ``x``, in radians.
The formation grid is laid on it by a :class:`WorldFrame`: the center of cell
``(0, 0)`` at ``origin``, the column axis along the frame's heading and the row
axis 90 degrees clockwise from it (rows grow "down" the map, as on screen), cells
``cell_size`` metres apart::

    cell (row, col) -> R(heading) @ (col * s, -row * s) + origin

Timing. The execution's events (in move-time units) are scaled by one factor
``time_scale`` (seconds per time unit) chosen so that every move, driven
rest-to-rest with a trapezoidal speed profile, respects ``max_speed`` and
``max_accel``: a move of ``L = cell_size`` metres needs at least
``L / v + v / a`` seconds (``2 sqrt(L / a)`` when it never reaches ``v``).
Scaling all events by one factor keeps their order, so the supervisor's
guarantees (held cells disjoint, hence >= 1 cell apart) carry over unchanged.
Each move then uses the trapezoid of acceleration ``max_accel`` whose cruise
speed covers ``L`` in exactly the scaled duration. Yaw is the direction of the
current (or last) move; before its first move a robot faces the grid heading.

Examples
--------
>>> f = WorldFrame(cell_size=0.5, origin=(1.0, 2.0))
>>> f.to_world(np.array([[0, 0], [0, 1], [1, 0]])).tolist()
[[1.0, 2.0], [1.5, 2.0], [1.0, 1.5]]
>>> round(move_time(1.0, max_speed=1.0, max_accel=1.0), 6)   # triangular: 2 sqrt(L/a)
2.0
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._checks import as_finite_array, as_real, as_string
from ..formats import TRAJECTORIES_V1
from ..io.outputs import atomic_output

__all__ = [
    "MetricTrajectories",
    "WorldFrame",
    "metric_trajectories",
    "move_time",
]


@dataclass(frozen=True)
class WorldFrame:
    """Where the formation grid lies in the world (REP-103 ``map`` frame).

    Attributes
    ----------
    cell_size : float
        Metres between two cell centers (> 0).
    origin : (float, float)
        World ``(x, y)`` of the center of cell ``(0, 0)``.
    heading : float
        Yaw (radians, counter-clockwise) of the grid's column axis.
    frame_id : str
        The frame's name in ROS messages.
    """

    cell_size: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    frame_id: str = "map"

    def __post_init__(self) -> None:
        cell_size = as_real(self.cell_size, "cell_size", low=0, low_open=True)
        x, y = as_finite_array(self.origin, "origin", shape=(2,)).tolist()
        for name, value in (("cell_size", cell_size), ("origin", (x, y))):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "heading", as_real(self.heading, "heading"))
        as_string(self.frame_id, "frame_id", empty=False)

    def to_world(self, rc: NDArray[Any]) -> NDArray[np.float64]:
        """World ``(x, y)`` of ``(row, col)`` points (cells or fractions), shape ``(..., 2)``.

        Parameters
        ----------
        rc : ndarray, shape (..., 2)
            Grid points ``(row, col)``.
        """
        rc = np.asarray(rc, dtype=np.float64)
        u, v = rc[..., 1] * self.cell_size, -rc[..., 0] * self.cell_size
        c, s = math.cos(self.heading), math.sin(self.heading)
        return np.stack([self.origin[0] + c * u - s * v, self.origin[1] + s * u + c * v], -1)

    def to_grid(self, xy: NDArray[Any]) -> NDArray[np.float64]:
        """Grid ``(row, col)`` (fractional) of world points ``(..., 2)`` (inverse of ``to_world``).

        Parameters
        ----------
        xy : ndarray, shape (..., 2)
            World points ``(x, y)`` in metres.

        Examples
        --------
        >>> f = WorldFrame(cell_size=0.5, origin=(1.0, 2.0), heading=0.7)
        >>> f.to_grid(f.to_world(np.array([3, 4]))).round(9).tolist()
        [3.0, 4.0]
        """
        xy = np.asarray(xy, dtype=np.float64)
        dx, dy = xy[..., 0] - self.origin[0], xy[..., 1] - self.origin[1]
        c, s = math.cos(self.heading), math.sin(self.heading)
        u, v = c * dx + s * dy, -s * dx + c * dy
        return np.stack([-v / self.cell_size, u / self.cell_size], -1)

    def yaw_of(self, drc: NDArray[Any]) -> NDArray[np.float64]:
        """World yaw of grid directions ``(drow, dcol)``.

        Parameters
        ----------
        drc : ndarray, shape (..., 2)
            Grid directions ``(drow, dcol)``.
        """
        drc = np.asarray(drc, dtype=np.float64)
        return np.arctan2(-drc[..., 0], drc[..., 1]) + self.heading


def move_time(length: float, *, max_speed: float, max_accel: float) -> float:
    """Least time of a rest-to-rest move of ``length`` metres (trapezoidal profile).

    Parameters
    ----------
    length : float
        Length of the move in metres.
    max_speed : float
        Speed limit, m/s.
    max_accel : float
        Acceleration limit, m/s².
    """
    length = as_real(length, "length", low=0)
    max_speed = as_real(max_speed, "max_speed", low=0, low_open=True)
    max_accel = as_real(max_accel, "max_accel", low=0, low_open=True)
    if length * max_accel >= max_speed**2:
        return length / max_speed + max_speed / max_accel
    return 2.0 * math.sqrt(length / max_accel)


def _progress(tau: NDArray[np.float64], dur: NDArray[np.float64], a: float) -> NDArray[np.float64]:
    """Fraction of a unit-free move done after ``tau`` of ``dur`` (trapezoid, accel ``a``).

    The move covers length 1 (scaled by the caller): cruise speed ``v`` solves
    ``1 = v (dur - v / a)``; ``a`` here is the acceleration in lengths per s^2.
    """
    v = (a * dur - np.sqrt(np.maximum(a * a * dur * dur - 4 * a, 0.0))) / 2
    ta = v / a
    up = 0.5 * a * tau**2
    cruise = 0.5 * a * ta**2 + v * (tau - ta)
    down = 1.0 - 0.5 * a * (dur - tau) ** 2
    out = np.where(tau < ta, up, np.where(tau <= dur - ta, cruise, down))
    return np.clip(out, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class MetricTrajectories:
    """Per-robot world trajectories ``(K, 4)``: ``[t, x, y, yaw]`` (s, m, m, rad).

    Attributes
    ----------
    robots : tuple of (K, 4) arrays
    frame : WorldFrame
    time_scale : float
        Seconds per move-time unit of the execution.
    max_speed, max_accel : float
        The limits the trajectories respect (m/s, m/s^2).
    """

    robots: tuple[NDArray[np.float64], ...]
    frame: WorldFrame
    time_scale: float
    max_speed: float
    max_accel: float

    def to_dict(self) -> dict[str, Any]:
        """The ``gridform/trajectories@1`` dict (see ``docs/formats.md``)."""
        f = self.frame
        return {
            "format": TRAJECTORIES_V1,
            "frame": {
                "frame_id": f.frame_id,
                "cell_size": f.cell_size,
                "origin": list(f.origin),
                "heading": f.heading,
            },
            "time_scale": self.time_scale,
            "max_speed": self.max_speed,
            "max_accel": self.max_accel,
            "columns": ["t", "x", "y", "yaw"],
            "robots": [
                {"id": i, "samples": np.round(r, 6).tolist()} for i, r in enumerate(self.robots)
            ],
        }

    def write_csv(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write ``robot,t,x,y,yaw`` rows (one per sample) atomically.

        Parameters
        ----------
        path : str or Path
            The CSV file to write.
        overwrite : bool
            Replace an existing file at ``path``.
        """

        def rows(fh: Any) -> None:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["robot", "t", "x", "y", "yaw"])
            for i, r in enumerate(self.robots):
                w.writerows([i, *(f"{v:.6f}" for v in row)] for row in r.tolist())

        return _atomic(path, rows, overwrite)

    def write_json(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write :meth:`to_dict` as JSON atomically.

        Parameters
        ----------
        path : str or Path
            The JSON file to write.
        overwrite : bool
            Replace an existing file at ``path``.
        """
        import json

        return _atomic(path, lambda fh: json.dump(self.to_dict(), fh), overwrite)


def _atomic(path: str | Path, write: Any, overwrite: bool) -> Path:

    with atomic_output(path, overwrite=overwrite) as tmp:
        with tmp.open("x", encoding="utf-8", newline="") as fh:
            write(fh)
    return Path(path)


def _robot(
    s: NDArray[np.float64], frame: WorldFrame, scale: float, accel: float, dt: float
) -> NDArray[np.float64]:
    t = s[:, 0] * scale
    cells = s[:, 1:]
    grid = np.arange(0.0, t[-1], dt) if t[-1] > 0 else np.zeros(0)
    times = np.union1d(grid, t)
    seg = np.clip(np.searchsorted(t, times, side="right") - 1, 0, max(len(t) - 2, 0))
    if len(t) == 1:
        rc = np.repeat(cells[:1], len(times), axis=0)
        yaw = np.full(len(times), frame.heading)
    else:
        dur = t[seg + 1] - t[seg]
        frac = _progress(np.clip(times - t[seg], 0, dur), np.maximum(dur, 1e-12), accel)
        rc = cells[seg] + (cells[seg + 1] - cells[seg]) * frac[:, None]
        step = np.diff(cells, axis=0)
        moving = np.abs(step).sum(axis=1) > 0
        idx = np.where(moving, np.arange(len(step)), -1)
        last = np.maximum.accumulate(idx)  # last move at or before each segment
        first = int(np.argmax(moving)) if moving.any() else -1
        pick = np.where(last[seg] >= 0, last[seg], first)
        yaw = frame.yaw_of(step[pick]) if first >= 0 else np.full(len(times), frame.heading)
    xy = frame.to_world(rc)
    yaw = np.mod(yaw + np.pi, 2 * np.pi) - np.pi
    return np.column_stack([times, xy, yaw])


def metric_trajectories(
    samples: Sequence[NDArray[Any]],
    frame: WorldFrame | None = None,
    *,
    max_speed: float = 0.5,
    max_accel: float = 0.5,
    dt: float = 0.1,
) -> MetricTrajectories:
    """World trajectories of an execution's robots, within speed and acceleration limits.

    Parameters
    ----------
    samples : sequence of (K, 3) arrays
        Each robot's ``[t, row, col]`` samples (``Execution.samples(i)``, or the
        ``robots`` of a ``gridform/execution@1`` file).
    frame : WorldFrame, optional
        Default: 1 m cells, origin at (0, 0), heading 0.
    max_speed, max_accel : float
        Limits in m/s and m/s^2 (> 0).
    dt : float
        Sampling period in seconds (event times are always included).

    Returns
    -------
    MetricTrajectories

    Examples
    --------
    >>> s = [np.array([[0.0, 0, 0], [1.0, 0, 1]])]
    >>> m = metric_trajectories(s, max_speed=1.0, max_accel=1.0, dt=0.5)
    >>> m.time_scale
    2.0
    >>> m.robots[0][:, :3].round(3).tolist()
    [[0.0, 0.0, 0.0], [0.5, 0.125, 0.0], [1.0, 0.5, 0.0], [1.5, 0.875, 0.0], [2.0, 1.0, 0.0]]
    """
    frame = WorldFrame() if frame is None else frame
    for name, v in (("max_speed", max_speed), ("max_accel", max_accel), ("dt", dt)):
        as_real(v, name, low=0, low_open=True)
    arrays = [np.asarray(s, dtype=np.float64).reshape(-1, 3) for s in samples]
    need = move_time(frame.cell_size, max_speed=max_speed, max_accel=max_accel)
    shortest = min(
        (
            float(np.diff(a[:, 0])[np.abs(np.diff(a[:, 1:], axis=0)).sum(axis=1) > 0].min())
            for a in arrays
            if (np.abs(np.diff(a[:, 1:], axis=0)).sum(axis=1) > 0).any()
        ),
        default=1.0,
    )
    scale = need / shortest
    accel = max_accel / frame.cell_size  # in cells per s^2: a move has length 1
    robots = tuple(_robot(a, frame, scale, accel, dt) for a in arrays)
    return MetricTrajectories(robots, frame, scale, float(max_speed), float(max_accel))
