"""TSWAP unlabeled-MAPF instance files (Okumura & Défago, ICAPS 2022).

Design. A TSWAP instance is ``key=value`` header lines (``map_file``, ``agents``,
``seed``, ``random_problem``, ``max_timestep``, ``max_comp_time``), ``#`` comments,
and one ``sx,sy,gx,gy`` line per agent. As in the Moving AI formats ``x`` is the
**column** and ``y`` the **row**, origin top-left; the reader returns ``(row, col)``
cells, i.e. ``(y, x)``. Which start is paired with which goal has no meaning in the
unlabeled problem: only the two sets matter.

Examples
--------
>>> import tempfile, os
>>> from pathlib import Path
>>> p = os.path.join(tempfile.mkdtemp(), "t.txt")
>>> _ = Path(p).write_text("map_file=m.map\\nagents=1\\n3,1,0,2\\n")
>>> inst = read_tswap_instance(p)
>>> inst.map_file, inst.starts.tolist(), inst.goals.tolist()
('m.map', [[1, 3]], [[2, 0]])
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._decode import check_input_file, is_int, read_input_text
from .._typing import Cells
from ..exceptions import FileFormatError
from .jsonfmt import Instance
from .movingai import check_on_map, read_map

__all__ = ["TswapInstance", "find_tswap_map", "load_tswap", "read_tswap_instance"]


@dataclass(frozen=True, eq=False)
class TswapInstance:
    """A TSWAP instance as read from its file.

    Attributes
    ----------
    map_file : str
        The ``map_file`` header (a Moving AI map name, relative to the tool's map
        folder, not to the instance file).
    starts, goals : ndarray, shape (N, 2)
        ``(row, col)`` cells (the file's ``(y, x)``), in file order.
    header : dict of str to str
        Every ``key=value`` header line, values as written.
    path : str
        The file read.
    """

    map_file: str
    starts: Cells
    goals: Cells
    header: dict[str, str]
    path: str


def _clip(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[:limit] + "..."


def read_tswap_instance(path: str | Path) -> TswapInstance:
    """Read a TSWAP instance file.

    Parameters
    ----------
    path : str or Path
        The instance file.

    Raises
    ------
    FileFormatError
        A line that is neither ``key=value``, a comment nor ``sx,sy,gx,gy`` of
        non-negative integers; no ``map_file``; an ``agents`` header that does not
        match the number of agent lines, or no agent line at all. The message
        names the file and the line.
    OSError
        The file cannot be read.

    Examples
    --------
    Two agents; the file's ``x, y`` pairs become ``(row, col)`` cells:

    >>> import tempfile
    >>> from pathlib import Path
    >>> p = Path(tempfile.mkdtemp()) / "two.txt"
    >>> _ = p.write_text("map_file=empty-8-8.map\\nagents=2\\n1,2,3,4\\n0,0,7,7\\n")
    >>> inst = read_tswap_instance(p)
    >>> inst.map_file, inst.starts.tolist(), inst.goals.tolist()
    ('empty-8-8.map', [[2, 1], [0, 0]], [[4, 3], [7, 7]])
    """
    path = Path(path)
    lines = read_input_text(path).splitlines()
    header: dict[str, str] = {}
    rows: list[list[int]] = []
    for lineno, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if "=" in line:
            key, value = line.split("=", 1)
            header[key.strip()] = value.strip()
            continue
        parts = [p.strip() for p in line.rstrip(",").split(",")]
        try:
            values = [int(p) for p in parts]
        except ValueError:
            values = []
        if len(values) != 4 or min(values) < 0 or not all(is_int(v) for v in values):
            raise FileFormatError(
                f"{path}: line {lineno}: expected 'key=value' or 'sx,sy,gx,gy' with "
                f"non-negative integers (at most 2^62), got {_clip(raw)!r}"
            )
        rows.append(values)
    if "map_file" not in header:
        raise FileFormatError(f"{path}: no 'map_file=' header line")
    if not rows:
        raise FileFormatError(f"{path}: no agent lines 'sx,sy,gx,gy'")
    if "agents" in header:
        try:
            declared = int(header["agents"])
        except ValueError:  # also an integer of more than 4300 digits
            raise FileFormatError(
                f"{path}: header 'agents' must be an integer, got {_clip(header['agents'])!r}"
            ) from None
        if declared != len(rows):
            raise FileFormatError(
                f"{path}: header says agents={declared}, the file has {len(rows)} agent lines"
            )
    arr = np.asarray(rows, dtype=np.int64)
    starts = np.ascontiguousarray(arr[:, [1, 0]])
    goals = np.ascontiguousarray(arr[:, [3, 2]])
    return TswapInstance(header["map_file"], starts, goals, header, str(path))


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


def load_tswap(path: str | Path, map_dir: str | Path | None = None) -> Instance:
    """Read a TSWAP instance and its map as an :class:`Instance`.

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
    Instance
        ``obstacles`` the map (True = blocked), ``start`` and ``target`` the
        instance's start and goal cells as ``(row, col)``, ``name`` the file's stem.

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
    >>> inst = load_tswap(d / "i.txt")
    >>> inst.shape, inst.start.tolist(), inst.target.tolist()
    ((1, 3), [[0, 0]], [[0, 2]])
    """
    check_input_file(path, "path")
    inst = read_tswap_instance(path)
    map_path = find_tswap_map(path, inst.map_file, map_dir)
    blocked = read_map(map_path)
    check_on_map(blocked, inst.starts, "start", str(path))
    check_on_map(blocked, inst.goals, "goal", str(path))
    return Instance(blocked.shape, inst.starts, inst.goals, blocked, name=Path(path).stem)
