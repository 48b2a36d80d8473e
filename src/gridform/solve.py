"""Unlabeled MAPF on a world map: gridform's transition planner as a MAPF solver.

Design. An unlabeled (anonymous) MAPF instance -- N agents on the free cells of a
4-connected grid, a set of N goal cells, any agent may take any goal -- is exactly
a formation transition with obstacles: the start set is F^(s), the goal set F^(t),
the map's blocked cells O. :func:`solve_unlabeled` therefore calls
:func:`gridform.transition.plan_transition` with ``distance="bfs"`` (path lengths
around the obstacles, for the assignment and the paths) and returns its
:class:`~gridform.transition.TransitionPlan` unchanged.

Two loaders turn benchmark files into ``(blocked, starts, goals)``:

* :func:`from_movingai` -- a Moving AI ``.map`` and the first ``n`` agents of a
  ``.scen`` (the scen's start/goal pairing is dropped: only the sets matter);
* :func:`from_tswap_instance` -- a TSWAP instance file. Its ``map_file=`` header
  names a map *file name*; the map is looked up, in this order,

  1. next to the instance file,
  2. in ``map_dir`` (if given),
  3. in ``../movingai/maps/`` relative to the instance's folder (the layout of
     ``shared/benchmarks/``: ``tswap-instances/`` beside ``movingai/maps/``),

  and a :class:`~gridform.exceptions.FileFormatError` lists the places tried when
  none has it.

Coordinates are ``(row, col)`` throughout; the ``(x, y)`` = ``(col, row)`` pairs of
the files are converted by :mod:`gridform.io`.

Examples
--------
>>> import numpy as np
>>> blocked = np.zeros((3, 4), dtype=bool)
>>> blocked[1, 1:3] = True
>>> plan = solve_unlabeled(blocked, [[0, 0], [2, 0]], [[0, 3], [2, 3]])
>>> plan.status, plan.metrics.makespan
('done', 3)
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ._checks import as_real_array
from ._typing import BoolGrid, Cells
from .exceptions import FileFormatError, InvalidObstaclesError
from .io import read_map, read_tswap_instance
from .io._decode import check_input_file
from .io.movingai import _read_scen
from .transition import TransitionPlan, plan_transition

__all__ = ["find_tswap_map", "from_movingai", "from_tswap_instance", "solve_unlabeled"]


def _as_blocked(blocked: Any) -> BoolGrid:
    arr = as_real_array(blocked, "blocked", error=InvalidObstaclesError)
    if arr.ndim != 2 or arr.size == 0:
        raise InvalidObstaclesError(
            f"blocked must be a non-empty 2-D boolean matrix (True = blocked), "
            f"got an array of shape {arr.shape}"
        )
    if arr.dtype != np.bool_ and not np.isin(arr, (0, 1)).all():
        raise InvalidObstaclesError("blocked must be a boolean (0/1) matrix (True = blocked)")
    return arr.astype(bool)


def solve_unlabeled(
    blocked: BoolGrid,
    starts: Any,
    goals: Any,
    *,
    following: bool = False,
    policy: Literal["paper", "safe"] = "safe",
    engine: Literal["auto", "matrix", "fast"] = "auto",
    improve: int = 3,
    workers: int = 1,
    spread: bool | None = None,
    method: Literal["auto", "pipeline", "optimal"] | None = None,
    time_limit: float | None = None,
    max_memory: float | None = None,
) -> TransitionPlan:
    """Solve an unlabeled MAPF instance on a map with gridform's transition planner.

    Parameters
    ----------
    blocked : ndarray of bool, shape (R, C)
        The map, ``True`` on blocked cells (as :func:`gridform.io.read_map` returns).
    starts : array_like of int, shape (N, 2)
        ``(row, col)`` start cells, one per agent, on free cells.
    goals : array_like of int, shape (N, 2)
        ``(row, col)`` goal cells, a set: any agent may end on any goal.
    following : bool
        ``False`` (the paper's rule): an agent enters only cells that were free at
        the previous step. ``True``: standard MAPF semantics (following allowed,
        swaps and vertex conflicts not).
    policy : {'safe', 'paper'}
        Passed to :func:`~gridform.transition.plan_transition`; ``paper`` may end in
        ``status == "deadlock"``.
    engine : {'auto', 'matrix', 'fast'}
        The scheduling engine (identical trajectories).
    improve : int
        Re-plans from intermediate states to try for a shorter makespan (see
        :func:`~gridform.transition.plan_transition`; 0 = off).
    workers : int
        Threads for the searches and assignments (``-1``: every CPU); the plan
        does not depend on it.
    spread : bool, optional
        Spread the traffic over the shortest paths (see
        :func:`~gridform.transition.plan_transition`). Default: on for ``safe``
        (on crowded maps with parallel corridors it shortens the makespan, see
        ``docs/benchmarks.md``), off for ``paper`` (the fixed tie-breaking the
        paper's method is measured with).
    method : {'auto', 'pipeline', 'optimal'}, optional
        Planning method (default ``auto`` for ``safe``, ``pipeline`` for
        ``paper``; see :func:`~gridform.transition.plan_transition`).
    time_limit : float, optional
        Seconds for the whole call: re-plans and the exact model stop there and
        the best complete plan so far is returned (see
        :func:`~gridform.transition.plan_transition`; ``TimeLimitError`` if there
        is none yet).
    max_memory : float, optional
        Bytes the job may use (default: the limit in force, see
        :mod:`gridform.limits`); a larger job raises ``ResourceLimitError``
        before anything is allocated.

    Returns
    -------
    TransitionPlan
        ``plan.trajectory`` is the solution, ``(T+1, N, 2)`` in start order.

    Raises
    ------
    InvalidObstaclesError
        ``blocked`` is not a 2-D boolean matrix, or a start/goal is on a blocked cell.
    InvalidFormationError
        ``starts``/``goals`` malformed, off the map, with duplicates, or of different
        lengths.
    InfeasibleTransitionError
        Some goal cannot be reached.

    Examples
    --------
    Two agents swap sides of a 1x4 corridor (they cannot pass each other, so each
    takes the goal on its own side):

    >>> import numpy as np
    >>> plan = solve_unlabeled(np.zeros((1, 4), bool), [[0, 0], [0, 3]], [[0, 1], [0, 2]])
    >>> plan.targets.tolist(), plan.metrics.makespan
    ([[0, 1], [0, 2]], 1)
    """
    grid = _as_blocked(blocked)
    return plan_transition(
        starts,
        goals,
        obstacles=grid,
        shape=(int(grid.shape[0]), int(grid.shape[1])),
        distance="bfs",
        following=following,
        policy=policy,
        engine=engine,
        improve=improve,
        workers=workers,
        spread=policy == "safe" if spread is None else spread,
        method=method,
        time_limit=time_limit,
        max_memory=max_memory,
    )


def _check_on_map(blocked: BoolGrid, cells: Cells, what: str, source: str) -> None:
    rows, cols = blocked.shape
    off = (cells[:, 0] >= rows) | (cells[:, 1] >= cols)
    if off.any():
        k = int(np.flatnonzero(off)[0])
        raise FileFormatError(
            f"{source}: {what} ({cells[k, 0]}, {cells[k, 1]}) of agent {k} is off the "
            f"{rows}x{cols} map"
        )
    on = blocked[cells[:, 0], cells[:, 1]]
    if on.any():
        k = int(np.flatnonzero(on)[0])
        raise FileFormatError(
            f"{source}: {what} ({cells[k, 0]}, {cells[k, 1]}) of agent {k} is on a blocked cell"
        )


def from_movingai(
    map_path: str | Path, scen_path: str | Path, n: int | None = None
) -> tuple[BoolGrid, Cells, Cells]:
    """Read a Moving AI map and the first ``n`` agents of a scenario.

    Parameters
    ----------
    map_path : str or Path
        The ``.map`` file.
    scen_path : str or Path
        The ``.scen`` file (its ``map_file`` field is not used to find the map).
    n : int, optional
        How many agents (the first ``n`` lines); all by default.

    Returns
    -------
    blocked : ndarray of bool, shape (R, C)
    starts, goals : ndarray of int, shape (n, 2)
        ``(row, col)`` cells.

    Raises
    ------
    FileFormatError
        A malformed file, a scenario line whose ``map_width x map_height`` is not the
        map's, or a start/goal off the map or on a blocked cell.
    InvalidInputError
        ``n`` is not a positive integer or the scenario has fewer agents.

    Examples
    --------
    >>> import os, tempfile
    >>> from pathlib import Path
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "m.map").write_text("type octile\\nheight 2\\nwidth 3\\nmap\\n...\\n.@.\\n")
    >>> _ = (d / "m.scen").write_text("version 1\\n0\\tm.map\\t3\\t2\\t0\\t1\\t2\\t1\\t3\\n")
    >>> blocked, starts, goals = from_movingai(d / "m.map", d / "m.scen", 1)
    >>> blocked.shape, starts.tolist(), goals.tolist()
    ((2, 3), [[1, 0]], [[1, 2]])
    """
    check_input_file(map_path, "map_path")
    check_input_file(scen_path, "scen_path")
    blocked = read_map(map_path)
    scen = _read_scen(scen_path, n)
    starts, goals = scen.starts, scen.goals
    rows, cols = blocked.shape
    for lineno, width, height in scen.sizes:
        if (width, height) != (cols, rows):
            raise FileFormatError(
                f"{scen_path}: line {lineno}: map_width x map_height {width}x{height} differs "
                f"from the map {map_path} (width {cols}, height {rows})"
            )
    _check_on_map(blocked, starts, "start", str(scen_path))
    _check_on_map(blocked, goals, "goal", str(scen_path))
    return blocked, starts, goals


def find_tswap_map(
    instance_path: str | Path, map_file: str, map_dir: str | Path | None = None
) -> Path:
    """Where the map ``map_file`` named by a TSWAP instance is.

    Looked up next to the instance, then in ``map_dir``, then in
    ``../movingai/maps/`` relative to the instance's folder; only inside those
    folders (a ``map_file`` with ``..`` parts that leave them is refused).

    Parameters
    ----------
    instance_path : str or Path
        The instance file.
    map_file : str
        The ``map_file`` value of the instance.
    map_dir : str or Path, optional
        A folder to look in as well.

    Raises
    ------
    FileFormatError
        ``map_file`` leaves the folders, or none of them has the file (the message
        lists the places tried).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "m.map").write_text("type octile\\nheight 1\\nwidth 1\\nmap\\n.\\n")
    >>> find_tswap_map(d / "inst.txt", "m.map") == d / "m.map"
    True
    """
    here = Path(instance_path).parent
    name = Path(map_file).name if Path(map_file).is_absolute() else map_file
    places = [here]
    if map_dir is not None:
        places.append(Path(map_dir))
    places.append(here / ".." / "movingai" / "maps")
    # only files inside the folders: map_file=../../etc/passwd must not leave them
    if os.path.isabs(name) or os.path.normpath(name).split(os.sep)[0] == os.pardir:
        raise FileFormatError(
            f"{instance_path}: map_file {map_file!r} points outside the map folders; "
            f"only files inside {', '.join(str(f) for f in places)} are read"
        )
    tried = []
    for folder in places:
        candidate = folder / name
        if candidate.is_file():
            return candidate
        tried.append(str(candidate))
    raise FileFormatError(
        f"{instance_path}: map_file {map_file!r} not found; tried " + ", ".join(tried)
    )


def from_tswap_instance(
    path: str | Path, map_dir: str | Path | None = None
) -> tuple[BoolGrid, Cells, Cells]:
    """Read a TSWAP instance and its map.

    Parameters
    ----------
    path : str or Path
        The instance ``.txt`` file.
    map_dir : str or Path, optional
        A folder holding the map named by ``map_file=``. The map is looked up next
        to the instance first, then here, then in ``../movingai/maps/`` relative to
        the instance's folder (see :func:`find_tswap_map`).

    Returns
    -------
    blocked : ndarray of bool, shape (R, C)
    starts, goals : ndarray of int, shape (N, 2)
        ``(row, col)`` cells.

    Raises
    ------
    FileFormatError
        A malformed instance or map, the map not found, or a start/goal off the map
        or on a blocked cell.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "m.map").write_text("type octile\\nheight 1\\nwidth 3\\nmap\\n...\\n")
    >>> _ = (d / "i.txt").write_text("map_file=m.map\\nagents=1\\n0,0,2,0\\n")
    >>> blocked, starts, goals = from_tswap_instance(d / "i.txt")
    >>> blocked.shape, starts.tolist(), goals.tolist()
    ((1, 3), [[0, 0]], [[0, 2]])
    """
    check_input_file(path, "path")
    inst = read_tswap_instance(path)
    map_path = find_tswap_map(path, inst.map_file, map_dir)
    blocked = read_map(map_path)
    _check_on_map(blocked, inst.starts, "start", str(path))
    _check_on_map(blocked, inst.goals, "goal", str(path))
    return blocked, inst.starts, inst.goals
