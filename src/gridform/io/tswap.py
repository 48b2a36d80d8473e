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

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._typing import Cells
from ..exceptions import FileFormatError
from ._decode import is_int, read_input_text

__all__ = ["TswapInstance", "read_tswap_instance"]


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
