"""Solutions for Kei18's mapf-visualizer (and the tools that share its format).

Design. The visualizer reads a Moving AI ``.map`` (write it with
:func:`gridform.io.write_map`) and a plan file with one line per step::

    0:(5,16),(21,29),
    1:(5,17),(21,28),

``t:`` then every agent's ``(x,y),`` in agent order, where ``x`` is the **column**
and ``y`` the **row** (origin top-left). gridform's trajectories are
``(T+1, N, 2)`` arrays of ``(row, col)``, so the writer swaps each pair and the
reader swaps it back.

Examples
--------
>>> print(format_mapf_vis([[[0, 1], [2, 0]], [[1, 1], [2, 0]]]), end="")
0:(1,0),(0,2),
1:(1,1),(0,2),
"""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._checks import as_trajectory
from .._decode import is_int, read_input_text
from .._typing import Trajectory
from ..exceptions import FileFormatError
from .outputs import write_text_atomic

__all__ = ["format_mapf_vis", "read_mapf_vis", "write_mapf_vis"]

_LINE = re.compile(r"^\s*(\d+)\s*:\s*((?:\(\s*-?\d+\s*,\s*-?\d+\s*\)\s*,?\s*)*)$")
_PAIR = re.compile(r"\(\s*(-?\d+)\s*,\s*(-?\d+)\s*\)")


def format_mapf_vis(trajectory: Any) -> str:
    """The mapf-visualizer text of a trajectory: ``t:(x,y),(x,y),...`` per step.

    Parameters
    ----------
    trajectory : array_like, shape (T+1, N, 2)
        ``(row, col)`` cells of every agent at every step.

    Raises
    ------
    InvalidInputError
        ``trajectory`` is not a ``(T+1, N, 2)`` integer array.

    Examples
    --------
    >>> format_mapf_vis([[[3, 7]]])
    '0:(7,3),\\n'
    """
    arr = as_trajectory(trajectory)
    lines = []
    for t, step in enumerate(arr):
        lines.append(f"{t}:" + "".join(f"({c},{r})," for r, c in step.tolist()))
    return "\n".join(lines) + "\n"


def write_mapf_vis(
    trajectory: Any, path_or_file: str | Path | IO[str], *, overwrite: bool = False
) -> None:
    """Write a trajectory for mapf-visualizer, to a path or an open text file.

    Parameters
    ----------
    trajectory : array_like
        ``(T+1, N, 2)`` cells ``(row, col)``.
    path_or_file : str, Path or text file
        Where to write.
    overwrite : bool
        Replace an existing file at a path.

    Raises
    ------
    InvalidInputError
        A malformed trajectory, or ``path_or_file`` is an existing path and
        ``overwrite`` is false.

    Examples
    --------
    >>> buf = io.StringIO()
    >>> write_mapf_vis([[[0, 0]], [[0, 1]]], buf)
    >>> buf.getvalue()
    '0:(0,0),\\n1:(1,0),\\n'
    """
    text = format_mapf_vis(trajectory)
    if isinstance(path_or_file, (str, Path)):
        write_text_atomic(path_or_file, text, overwrite=overwrite)
    else:
        path_or_file.write(text)


def read_mapf_vis(path_or_file: str | Path | IO[str]) -> Trajectory:
    """Read a mapf-visualizer solution back as a ``(T+1, N, 2)`` ``(row, col)`` array.

    ``key=value`` lines (the headers solvers such as LaCAM print) and blank lines
    are skipped.

    Parameters
    ----------
    path_or_file : str, Path or text file
        The solution file, or an open text file.

    Raises
    ------
    FileFormatError
        A malformed step line, steps not numbered ``0, 1, 2, ...``, steps with
        different numbers of agents, or no step at all.

    Examples
    --------
    >>> read_mapf_vis(io.StringIO("0:(7,3),(0,0),\\n")).tolist()
    [[[3, 7], [0, 0]]]
    """
    if isinstance(path_or_file, (str, Path)):
        name = str(path_or_file)
        text = read_input_text(path_or_file)
    else:
        name = getattr(path_or_file, "name", "<stream>")
        text = path_or_file.read()
    steps: list[list[tuple[int, int]]] = []
    for lineno, line in enumerate(io.StringIO(text), 1):
        if not line.strip() or ("=" in line and ":" not in line):
            continue
        m = _LINE.match(line.rstrip("\n"))
        if m is None:
            raise FileFormatError(f"{name}: line {lineno}: expected 't:(x,y),(x,y),...'")
        if int(m.group(1)) != len(steps):
            raise FileFormatError(
                f"{name}: line {lineno}: step {m.group(1)} where step {len(steps)} was expected"
            )
        cells = [(int(y), int(x)) for x, y in _PAIR.findall(m.group(2))]
        if not all(is_int(v) for cell in cells for v in cell):
            raise FileFormatError(f"{name}: line {lineno}: a coordinate beyond 2^62")
        if steps and len(cells) != len(steps[0]):
            raise FileFormatError(
                f"{name}: line {lineno}: {len(cells)} agents, step 0 has {len(steps[0])}"
            )
        steps.append(cells)
    if not steps:
        raise FileFormatError(f"{name}: no step lines 't:(x,y),...'")
    return np.asarray(steps, dtype=np.int64).reshape(len(steps), -1, 2)
