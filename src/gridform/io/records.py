"""Plans and runs as their files hold them: one typed reader per format.

Design. :func:`load_plan` and :func:`load_run` return frozen records of numpy
arrays, as :func:`~gridform.io.load_instance` returns an
:class:`~gridform.io.Instance`:

* :class:`PlanFile` -- a ``gridform/plan@2`` (or ``@1``) file: the problem, the
  assigned targets, the paths, the trajectory, the status and the metrics. It has
  the attributes of a :class:`~gridform.transition.TransitionPlan` that a file
  holds (not the DES model: rebuild it with
  :func:`gridform.optimal.model_of_trajectory` if you need it), so the validator,
  the pictures, the viewer and the executor take it as they take a plan.
* :class:`RunFile` -- a ``gridform/run@1`` file: the world, the frames as arrays
  and what the run says about itself.

Both check the structure only (a field of the wrong type or length is a
:class:`~gridform.exceptions.FileFormatError` naming it); judging the moves is
the job of :mod:`gridform.validator`. ``to_dict()`` gives the ``plan@1`` /
``run@1`` dict back. The pictures (:mod:`gridform.viz`) read runs through
:meth:`RunFile.from_dict` too, so a run is parsed in one place (the validator
keeps its own reader, on purpose: it checks the others).

Examples
--------
>>> import tempfile, os
>>> from gridform import plan_transition
>>> from gridform.io import save_plan
>>> p = os.path.join(tempfile.mkdtemp(), "p.json")
>>> save_plan(plan_transition([[0, 0]], [[0, 2]], shape=(1, 3)), p)
>>> plan = load_plan(p)
>>> plan.shape, plan.status, plan.makespan, plan.trajectory[:, 0, 1].tolist()
((1, 3), 'done', 2, [0, 1, 2])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import INT_LIMIT, as_int, as_string
from .._typing import BoolGrid, Cells, Trajectory
from ..exceptions import FileFormatError, GridformError
from .jsonfmt import (
    PLAN_FILE_FORMAT,
    RUN_FORMAT,
    _check_format,
    _check_plan,
    load_json,
    plan_from_compact,
    plan_to_dict,
)

__all__ = ["PlanFile", "RunFile", "load_plan", "load_run"]


def _cell_rows(value: Any, what: str, error: type[GridformError] = FileFormatError) -> np.ndarray:
    """``value`` as a ``(K, 2)`` int array of cells (None or empty: no cells).

    Raises ``error`` naming ``what`` unless every entry is a finite integer.
    """
    try:
        arr = np.asarray(value if value is not None else [], dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be a list of [row, col] cells, got {value!r}") from None
    if arr.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if (
        arr.ndim != 2
        or arr.shape[1] != 2
        or not np.all(np.isfinite(arr))
        or np.abs(arr).max() > 2.0**62
        or not np.array_equal(arr, np.rint(arr))
    ):
        raise error(f"{what} must be a list of [row, col] cells, got {value!r}")
    return arr.astype(np.int64)


@dataclass(frozen=True, eq=False)
class PlanFile:
    """A plan as a file holds it (:func:`load_plan`).

    Attributes
    ----------
    shape : (int, int)
        The grid ``(R, C)``.
    obstacles : (R, C) bool ndarray
        The obstacle matrix O.
    start : (N, 2) int ndarray
        The agents' start cells.
    target : (N, 2) int ndarray
        The target formation as given (a set).
    assigned : (N, 2) int ndarray
        Where each agent ends (its assigned target), in start order (the file's
        ``targets``).
    paths : tuple of (L_i, 2) int ndarray
        The cells each agent walks.
    trajectory : (T+1, N, 2) int ndarray
        Every agent's cell at every step.
    status : {'done', 'deadlock'}
    following : bool
        The semantics the plan was made for.
    metrics : dict
        The plan's metrics as written (``TransitionMetrics`` fields).
    policy, engine, name : str or None
    deadlock : dict or None
        Where a ``policy="paper"`` plan stopped.
    """

    shape: tuple[int, int]
    obstacles: BoolGrid
    start: Cells
    target: Cells
    assigned: Cells
    paths: tuple[Cells, ...]
    trajectory: Trajectory
    status: str
    following: bool
    metrics: Mapping[str, Any]
    policy: str | None = None
    engine: str | None = None
    name: str | None = None
    deadlock: Mapping[str, Any] | None = None

    @property
    def n_agents(self) -> int:
        """Number of agents."""
        return int(len(self.start))

    @property
    def makespan(self) -> int:
        """Steps of the trajectory."""
        return int(len(self.trajectory) - 1)

    @property
    def done(self) -> bool:
        """Whether the plan says every agent reached its target."""
        return self.status == "done"

    @classmethod
    def from_dict(cls, d: Any, *, source: str = "plan") -> PlanFile:
        """Check a ``gridform/plan@2`` or ``@1`` dict and read it.

        Parameters
        ----------
        d : dict
            A parsed plan file.
        source : str
            What ``d`` is, for the error messages (e.g. the file name).
        """
        if isinstance(d, Mapping) and d.get("format") == PLAN_FILE_FORMAT:
            d = plan_from_compact(d, source=source)
        else:
            _check_plan(d, source)
        rows, cols = int(d["grid"]["rows"]), int(d["grid"]["cols"])
        obstacles = np.zeros((rows, cols), dtype=bool)
        cells = np.asarray(d.get("obstacles") or [], dtype=np.int64).reshape(-1, 2)
        obstacles[cells[:, 0], cells[:, 1]] = True
        n = len(d["start"])
        return cls(
            shape=(rows, cols),
            obstacles=obstacles,
            start=np.asarray(d["start"], dtype=np.int64).reshape(n, 2),
            target=np.asarray(d["target"], dtype=np.int64).reshape(n, 2),
            assigned=np.asarray(d["targets"], dtype=np.int64).reshape(n, 2),
            paths=tuple(np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in d["paths"]),
            trajectory=np.asarray(d["trajectory"], dtype=np.int64).reshape(-1, n, 2),
            status=str(d["status"]),
            following=bool(d["following"]),
            metrics=dict(d["metrics"]),
            policy=d.get("policy"),
            engine=d.get("engine"),
            name=d.get("name"),
            deadlock=None if d.get("deadlock") is None else dict(d["deadlock"]),
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``gridform/plan@1`` dict (:func:`~gridform.io.plan_to_dict`)."""
        d = plan_to_dict(self)
        if self.name is not None:
            d["name"] = self.name
        return d


def load_plan(path: str | Path) -> PlanFile:
    """Read a ``gridform/plan@2`` or ``gridform/plan@1`` file and check its structure.

    The moves are *not* judged here: pass the plan to
    :func:`gridform.validator.validate`.

    Parameters
    ----------
    path : str or Path
        The plan file.

    Returns
    -------
    PlanFile

    Raises
    ------
    FileFormatError
        Bad JSON, a missing field, a wrong ``format``, a field of the wrong type
        or length; the message names the file and the field.
    """
    return PlanFile.from_dict(load_json(path), source=str(path))


@dataclass(frozen=True, eq=False)
class RunFile:
    """A run as a file holds it (:func:`load_run`): the world and the frames as arrays.

    Attributes
    ----------
    world : (R, C) bool ndarray
        Static obstacles of the world, ``True`` = blocked.
    t, step : (F,) int ndarray
        Time and obstacle step of each frame.
    center : (F, 2) int ndarray
        World cell of the formation grid's center in each frame.
    agents : (F, N, 2) int ndarray
        World cells of the agents in each frame.
    moving_obstacles : tuple of (K_f, 2) int ndarray
        Cells the moving obstacles hold in each frame.
    status : str
    following : bool
    desired_offsets : (M, 2) int ndarray or None
        The desired formation as offsets from the center.
    start, goal : (int, int) or None
        World cells of the center at the start and the goal.
    route : (L, 2) int ndarray
        The center's planned route (may be empty).
    grid_shape : (int, int) or None
        The formation grid.
    moves_per_step : int or None
    metrics : dict
        Totals and ``per_step`` as written.
    moving_obstacle_specs : tuple of dict
        The moving obstacles as given.
    name, policy, method : str or None
    """

    world: BoolGrid
    t: np.ndarray
    step: np.ndarray
    center: np.ndarray
    agents: np.ndarray
    moving_obstacles: tuple[Cells, ...]
    status: str = ""
    following: bool = False
    desired_offsets: Cells | None = None
    start: tuple[int, int] | None = None
    goal: tuple[int, int] | None = None
    route: Cells = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    grid_shape: tuple[int, int] | None = None
    moves_per_step: int | None = None
    metrics: Mapping[str, Any] | None = None
    moving_obstacle_specs: tuple[Mapping[str, Any], ...] = ()
    name: str | None = None
    policy: str | None = None
    method: str | None = None

    @property
    def trajectory(self) -> Trajectory:
        """World cells of the agents at every frame, ``(F, N, 2)``."""
        return self.agents

    @classmethod
    def from_dict(cls, run: Any, *, source: str = "run") -> RunFile:
        """Read a ``gridform/run@1`` dict (structure only; see :mod:`gridform.validator`).

        A frame without ``t`` or ``step`` takes its index; one without ``center``
        the rounded mean of its agents.

        Parameters
        ----------
        run : dict
            A parsed run file.
        source : str
            What ``run`` is, for the error messages.
        """
        if not isinstance(run, Mapping):
            raise FileFormatError(f"{source}: a run must be a JSON object")
        fmt = run.get("format")
        if fmt is not None and fmt != RUN_FORMAT:
            raise FileFormatError(f"run format must be {RUN_FORMAT!r}, got {fmt!r}")
        world = _world(run)
        frames = run.get("frames")
        if not isinstance(frames, Sequence) or isinstance(frames, str) or len(frames) == 0:
            raise FileFormatError("run has no frames (its 'frames' entry is missing or empty)")
        if not all(isinstance(f, Mapping) for f in frames):
            raise FileFormatError("run frames must be JSON objects")
        agents = _frame_agents(frames)
        rows, cols = world.shape
        center = np.zeros((len(frames), 2), dtype=np.int64)
        for k, f in enumerate(frames):
            c = f.get("center")
            if c is None:
                c = np.rint(agents[k].mean(axis=0)) if agents.shape[1] else (rows // 2, cols // 2)
            center[k] = _pair(c, f"run frame {k} center")
        desired, mps = run.get("desired"), run.get("moves_per_step")
        following = run.get("following", False)
        if not isinstance(following, bool):
            raise FileFormatError(f"run following must be true or false, got {following!r}")
        metrics = run.get("metrics") or {}
        specs = run.get("moving_obstacle_specs") or []
        if not isinstance(metrics, Mapping) or not isinstance(specs, list):
            raise FileFormatError("run metrics must be an object and moving_obstacle_specs a list")
        return cls(
            world=world,
            t=np.array([_int(f.get("t", k), f"run frame {k} t") for k, f in enumerate(frames)]),
            step=np.array(
                [_int(f.get("step", k), f"run frame {k} step") for k, f in enumerate(frames)]
            ),
            center=center,
            agents=agents,
            moving_obstacles=tuple(
                _cell_rows(f.get("moving_obstacles"), f"run frame {k} moving_obstacles")
                for k, f in enumerate(frames)
            ),
            status=str(run.get("status", "")),
            following=following,
            desired_offsets=None if desired is None else _cell_rows(desired, "run desired"),
            start=None if run.get("start") is None else _pair(run["start"], "run start"),
            goal=None if run.get("goal") is None else _pair(run["goal"], "run goal"),
            route=_cell_rows(run.get("route"), "run route"),
            grid_shape=_grid_shape(run.get("grid")),
            moves_per_step=None if mps is None else _int(mps, "run moves_per_step"),
            metrics=dict(metrics),
            moving_obstacle_specs=tuple(specs),
            name=_text(run.get("name"), "run name"),
            policy=_text(run.get("policy"), "run policy"),
            method=_text(run.get("method"), "run method"),
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``gridform/run@1`` dict."""
        d: dict[str, Any] = {"format": RUN_FORMAT}
        for key in ("name", "policy", "method", "moves_per_step", "status"):
            if getattr(self, key) is not None:
                d[key] = getattr(self, key)
        d["world"] = {
            "rows": int(self.world.shape[0]),
            "cols": int(self.world.shape[1]),
            "blocked": np.argwhere(self.world).tolist(),
        }
        if self.grid_shape is not None:
            d["grid"] = list(self.grid_shape)
        d["following"] = self.following
        if self.desired_offsets is not None:
            d["desired"] = self.desired_offsets.tolist()
        for key in ("start", "goal"):
            if getattr(self, key) is not None:
                d[key] = list(getattr(self, key))
        d["route"] = self.route.tolist()
        d["moving_obstacle_specs"] = [dict(s) for s in self.moving_obstacle_specs]
        d["frames"] = [
            {
                "t": int(self.t[k]),
                "step": int(self.step[k]),
                "center": self.center[k].tolist(),
                "agents": self.agents[k].tolist(),
                "moving_obstacles": self.moving_obstacles[k].tolist(),
            }
            for k in range(len(self.t))
        ]
        d["metrics"] = dict(self.metrics or {})
        return d


def _world(run: Mapping[str, Any]) -> BoolGrid:
    world = run.get("world")
    if not isinstance(world, Mapping) or "rows" not in world or "cols" not in world:
        raise FileFormatError("run has no 'world' {'rows', 'cols', 'blocked'} entry")
    rows, cols = _int(world["rows"], "run world rows"), _int(world["cols"], "run world cols")
    if rows < 1 or cols < 1:
        raise FileFormatError(f"run world rows and cols must be positive, got {rows}, {cols}")
    from ..grid import as_obstacles
    from ..limits import check_memory

    # a valid but huge world: refused before its matrix is allocated (two bytes a cell)
    check_memory(2 * rows * cols, what=f"a run world of {rows}x{cols} cells")

    return as_obstacles(
        _cell_rows(world.get("blocked"), "run world blocked"),
        (rows, cols),
        name="run world blocked",
    )


def _frame_agents(frames: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """The agents of every frame, ``(F, N, 2)``; every frame must hold the same N."""
    agents = [_cell_rows(f.get("agents"), f"run frame {k} agents") for k, f in enumerate(frames)]
    n = len(agents[0])
    for k, a in enumerate(agents):
        if len(a) != n:
            raise FileFormatError(f"run frame {k} has {len(a)} agents, frame 0 has {n}")
    return np.stack(agents) if n else np.zeros((len(frames), 0, 2), dtype=np.int64)


def _int(value: Any, what: str) -> int:
    """An integer field (not a bool, a float or a string), or a FileFormatError."""
    return as_int(value, what, limit=INT_LIMIT, error=FileFormatError)


def _text(value: Any, what: str) -> str | None:
    return None if value is None else as_string(value, what, error=FileFormatError)


def _pair(value: Any, what: str) -> tuple[int, int]:
    cells = _cell_rows([value] if value is not None else None, what)
    if len(cells) != 1:
        raise FileFormatError(f"{what} must be one [row, col] cell, got {value!r}")
    return int(cells[0, 0]), int(cells[0, 1])


def _grid_shape(value: Any) -> tuple[int, int] | None:
    """The formation grid ``[rows, cols]`` (or ``{rows, cols}``); None when absent or bad."""
    if isinstance(value, Mapping):
        value = (value.get("rows"), value.get("cols"))
    try:
        rows, cols = (int(x) for x in value)
    except (TypeError, ValueError):
        return None
    return (rows, cols) if rows > 0 and cols > 0 else None


def load_run(path: str | Path) -> RunFile:
    """Read a ``gridform/run@1`` file (structure only).

    Pass it to :func:`gridform.validator.validate_run` to check the run.

    Parameters
    ----------
    path : str or Path
        The run file.

    Returns
    -------
    RunFile

    Raises
    ------
    FileFormatError
        Bad JSON, the ``format`` key missing or not ``gridform/run@1``, or a field of
        the wrong type or length.
    """
    d = load_json(path)
    _check_format(d, RUN_FORMAT, str(path))
    return RunFile.from_dict(d, source=str(path))
