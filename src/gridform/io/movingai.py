"""Moving AI benchmark files: grid maps (``.map``) and scenarios (``.scen``).

Design. The Moving AI formats address a cell as ``(x, y)``: ``x`` is the **column**
(0..width-1, left to right) and ``y`` the **row** (0..height-1, top to bottom),
origin top-left; cell ``(x, y)`` is character ``rows[y][x]`` of the map. gridform
uses ``(row, col)`` everywhere, so the readers here swap the pair once, at the file
boundary: a scen line ``... start_x start_y ...`` becomes the cell
``(start_y, start_x)``. Map characters (Moving AI spec)::

    .  G  S      passable (ground, ground, swamp)
    @  O  T      blocked (out of bounds, out of bounds, trees)
    W            water: blocked by default (``w_blocked=False`` makes it passable)

Examples
--------
>>> import tempfile, os
>>> from pathlib import Path
>>> p = os.path.join(tempfile.mkdtemp(), "tiny.map")
>>> _ = Path(p).write_text("type octile\\nheight 2\\nwidth 3\\nmap\\n..@\\nT..\\n")
>>> read_map(p).astype(int).tolist()
[[0, 0, 1], [1, 0, 0]]
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import as_bool, as_optional_int, as_real_array, as_string
from .._decode import INT_LIMIT, check_input_file, read_input_text
from .._typing import BoolGrid, Cells
from ..exceptions import FileFormatError, InvalidInputError
from .jsonfmt import Instance
from .outputs import write_text_atomic

__all__ = ["load_movingai", "read_map", "read_scen", "write_map"]


def _lines(path: Path) -> list[str]:
    return read_input_text(path).splitlines()


def read_map(
    path: str | Path,
    *,
    passable: str = ".GS",
    blocked: str = "@OT",
    w_blocked: bool = True,
) -> BoolGrid:
    """Read a Moving AI ``.map`` file as a blocked-cell matrix.

    Parameters
    ----------
    path : str or Path
        The map: ``type octile``, ``height H``, ``width W``, ``map``, then ``H`` lines
        of ``W`` characters.
    passable, blocked : str
        The characters read as free and as blocked cells.
    w_blocked : bool
        Whether water ``W`` is blocked (the default) or passable, unless ``W`` is
        listed in ``passable`` or ``blocked``.

    Returns
    -------
    ndarray of bool, shape (height, width)
        ``True`` on blocked cells; ``grid[row, col]``, i.e. ``grid[y, x]``.

    Raises
    ------
    FileFormatError
        A missing or malformed header, a wrong number of rows, a row of the wrong
        width, an unknown character (the message names the file, line and column).
    InvalidInputError
        A character listed both in ``passable`` and in ``blocked``.

    Examples
    --------
    A map 3 cells wide and 2 high (rows are the lines after ``map``):

    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "tiny.map"
    >>> _ = path.write_text("type octile\\nheight 2\\nwidth 3\\nmap\\n..@\\nT..\\n")
    >>> read_map(path).astype(int).tolist()
    [[0, 0, 1], [1, 0, 0]]
    """
    passable, blocked = _characters(passable, blocked, w_blocked)
    path = Path(path)
    lines = _lines(path)
    body, height, width = _header(path, lines)
    rows = _rows(path, lines, body, height, width)
    return _cells(path, rows, body, passable, blocked)


def _characters(passable: Any, blocked: Any, w_blocked: Any) -> tuple[str, str]:
    """The checked ``passable`` and ``blocked`` characters, water ``W`` added to one."""
    passable, blocked = as_string(passable, "passable"), as_string(blocked, "blocked")
    w_blocked = as_bool(w_blocked, "w_blocked")
    both = set(passable) & set(blocked)
    if both:
        raise InvalidInputError(
            f"characters {''.join(sorted(both))!r} are both in passable={passable!r} "
            f"and blocked={blocked!r}"
        )
    if "W" not in passable and "W" not in blocked:
        if w_blocked:
            blocked += "W"
        else:
            passable += "W"
    return passable, blocked


def _header(path: Path, lines: list[str]) -> tuple[int, int, int]:
    """``(number of the 'map' line, height, width)`` of a map file's header."""
    header: dict[str, str] = {}
    body = None
    for lineno, line in enumerate(lines, 1):
        text = line.strip()
        if not text:
            continue
        if text == "map":
            body = lineno
            break
        parts = text.split()
        if len(parts) != 2 or parts[0] not in ("type", "height", "width"):
            # the line is not echoed: this may be any file, not a map (issue 12)
            raise FileFormatError(
                f"{path}: line {lineno}: expected a header line 'type', 'height', 'width' "
                "or 'map' (not a Moving AI .map file?)"
            )
        header[parts[0]] = parts[1]
    if body is None:
        raise FileFormatError(f"{path}: no 'map' line (not a Moving AI .map file)")
    size = []
    for key in ("height", "width"):
        if key not in header:
            raise FileFormatError(f"{path}: header has no '{key}' line")
        try:
            size.append(int(header[key]))
        except ValueError:
            raise FileFormatError(
                f"{path}: header '{key}' must be a positive integer, got {header[key][:20]!r}"
            ) from None
        if size[-1] < 1:
            raise FileFormatError(f"{path}: header '{key}' must be positive, got {size[-1]}")
    return body, size[0], size[1]


def _rows(path: Path, lines: list[str], body: int, height: int, width: int) -> list[str]:
    """The ``height`` rows of ``width`` characters after the 'map' line (nothing after)."""
    rows = lines[body : body + height]
    if len(rows) < height:
        raise FileFormatError(f"{path}: header says height {height}, the map has {len(rows)} rows")
    extra = [ln for ln in lines[body + height :] if ln.strip()]
    if extra:
        raise FileFormatError(
            f"{path}: line {body + height + 1}: more map rows than height {height}"
        )
    for r, row in enumerate(rows):
        if len(row) != width:
            raise FileFormatError(
                f"{path}: line {body + r + 1}: row {r} has {len(row)} characters, width is {width}"
            )
    return rows


def _cells(path: Path, rows: list[str], body: int, passable: str, blocked: str) -> BoolGrid:
    """The blocked cells of the map's rows (every character one of the two sets)."""
    height, width = len(rows), len(rows[0])
    table = np.full(256, 2, dtype=np.uint8)
    table[[ord(ch) for ch in passable if ord(ch) < 256]] = 0
    table[[ord(ch) for ch in blocked if ord(ch) < 256]] = 1
    chars = np.frombuffer("".join(rows).encode("utf-32-le"), dtype=np.uint32)
    codes = np.where(chars < 256, table[np.minimum(chars, 255)], 2).reshape(height, width)
    unknown = np.argwhere(codes == 2)
    if len(unknown):
        r, c = (int(v) for v in unknown[0])
        raise FileFormatError(
            f"{path}: line {body + r + 1} column {c + 1}: unknown map character "
            f"{rows[r][c]!r} (passable {passable!r}, blocked {blocked!r})"
        )
    return codes == 1


def write_map(blocked: Any, path: str | Path, *, overwrite: bool = False) -> None:
    """Write a blocked-cell matrix as a Moving AI ``.map`` (``@`` blocked, ``.`` free).

    Parameters
    ----------
    blocked : array_like of bool, shape (height, width)
        ``True`` on blocked cells.
    path : str or Path
        The file to write.
    overwrite : bool
        Replace an existing file.

    Raises
    ------
    InvalidInputError
        ``blocked`` is not a 2-D boolean (0/1) matrix, or ``path`` exists and
        ``overwrite`` is false.

    Examples
    --------
    >>> import tempfile, os
    >>> from pathlib import Path
    >>> p = os.path.join(tempfile.mkdtemp(), "m.map")
    >>> write_map([[0, 1, 0]], p)
    >>> print(Path(p).read_text(), end="")
    type octile
    height 1
    width 3
    map
    .@.
    """
    grid = as_real_array(blocked, "blocked")
    if grid.ndim != 2 or grid.size == 0:
        raise InvalidInputError(f"blocked must be a non-empty 2-D matrix, got shape {grid.shape}")
    if grid.dtype != np.bool_ and not np.isin(grid, (0, 1)).all():
        raise InvalidInputError("blocked must be a boolean (0/1) matrix")
    grid = grid.astype(bool)
    height, width = grid.shape
    rows = ["".join("@" if b else "." for b in row) for row in grid]
    text = f"type octile\nheight {height}\nwidth {width}\nmap\n" + "\n".join(rows) + "\n"
    write_text_atomic(path, text, overwrite=overwrite)


def read_scen(path: str | Path, n: int | None = None) -> tuple[Cells, Cells, str]:
    """Read the first ``n`` agents of a Moving AI ``.scen`` file (version 1).

    Each line after ``version 1`` has 9 tab-separated fields: ``bucket map_file
    map_width map_height start_x start_y goal_x goal_y optimal_length``.

    Parameters
    ----------
    path : str or Path
        The scenario file.
    n : int, optional
        Read only the first ``n`` agent lines (the usual way to make an ``n``-agent
        instance); all lines by default.

    Returns
    -------
    starts, goals : ndarray, shape (n, 2)
        ``(row, col)`` cells, i.e. ``(y, x)`` of the file.
    map_name : str
        The ``map_file`` field (as written, usually a bare file name).

    Raises
    ------
    FileFormatError
        No ``version`` line, a line without 9 fields, a non-integer coordinate, a
        cell outside the line's ``map_width x map_height``, lines naming
        different maps.
    InvalidInputError
        ``n`` is not a positive integer, or the file has fewer than ``n`` agents.

    Examples
    --------
    >>> import tempfile, os
    >>> from pathlib import Path
    >>> p = os.path.join(tempfile.mkdtemp(), "s.scen")
    >>> _ = Path(p).write_text("version 1\\n0\\tm.map\\t5\\t3\\t4\\t1\\t0\\t2\\t5.0\\n")
    >>> starts, goals, name = read_scen(p)
    >>> starts.tolist(), goals.tolist(), name
    ([[1, 4]], [[2, 0]], 'm.map')
    """
    scen = _read_scen(path, n)
    return scen.starts, scen.goals, scen.map_name


@dataclass(frozen=True)
class _Scen:
    """A scenario as read: the cells, the map name and every line's map size."""

    starts: Cells
    goals: Cells
    map_name: str
    sizes: tuple[tuple[int, int, int], ...]  # (line number, map_width, map_height)


def _read_scen(path: str | Path, n: int | None) -> _Scen:
    n = as_optional_int(n, "n", minimum=1)
    path = Path(path)
    lines = _lines(path)
    first = next((i for i, ln in enumerate(lines) if ln.strip()), None)
    if first is None or not lines[first].strip().lower().startswith("version"):
        raise FileFormatError(f"{path}: first line must be 'version 1' (not a .scen file)")
    starts: list[tuple[int, int]] = []
    goals: list[tuple[int, int]] = []
    map_name = ""
    sizes: list[tuple[int, int, int]] = []
    for lineno, line in enumerate(lines[first + 1 :], first + 2):
        if n is not None and len(starts) == n:
            break
        if not line.strip():
            continue
        fields = line.rstrip("\n").split("\t")
        if len(fields) != 9:
            fields = line.split()
        if len(fields) != 9:
            raise FileFormatError(
                f"{path}: line {lineno}: expected 9 tab-separated fields, got {len(fields)}"
            )
        try:
            width, height, sx, sy, gx, gy = (int(v) for v in fields[2:8])
        except ValueError:
            raise FileFormatError(
                f"{path}: line {lineno}: map_width, map_height and the coordinates must be "
                f"integers, got {fields[2:8]}"
            ) from None
        if not (0 < width <= INT_LIMIT and 0 < height <= INT_LIMIT):
            raise FileFormatError(
                f"{path}: line {lineno}: map_width and map_height must be positive integers "
                f"of at most 2^62, got {width} and {height}"
            )
        sizes.append((lineno, width, height))
        name = fields[1]
        if not map_name:
            map_name = name
        elif name != map_name:
            raise FileFormatError(
                f"{path}: line {lineno}: map_file {name!r} differs from {map_name!r}"
            )
        for what, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < width and 0 <= y < height):
                raise FileFormatError(
                    f"{path}: line {lineno}: {what} (x={x}, y={y}) is outside the "
                    f"{width}x{height} (width x height) map"
                )
        starts.append((sy, sx))
        goals.append((gy, gx))
    if n is not None and len(starts) < n:
        raise InvalidInputError(f"n={n} but {path} has only {len(starts)} agents")
    return _Scen(
        np.asarray(starts, dtype=np.int64).reshape(-1, 2),
        np.asarray(goals, dtype=np.int64).reshape(-1, 2),
        map_name,
        tuple(sizes),
    )


def check_on_map(blocked: BoolGrid, cells: Cells, what: str, source: str) -> None:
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


def load_movingai(map_path: str | Path, scen_path: str | Path, n: int | None = None) -> Instance:
    """Read a Moving AI map and the first ``n`` agents of a scenario as an :class:`Instance`.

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
    Instance
        ``obstacles`` the map (True = blocked), ``start`` and ``target`` the
        scenario's start and goal cells as ``(row, col)`` (the scenario's pairing
        of starts with goals is dropped: only the sets matter), ``name`` the
        scenario file's stem.

    Raises
    ------
    FileFormatError
        A malformed file, a scenario line whose ``map_width x map_height`` is not the
        map's, or a start/goal off the map or on a blocked cell.
    InvalidInputError
        ``n`` is not a positive integer or the scenario has fewer agents.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "m.map").write_text("type octile\\nheight 2\\nwidth 3\\nmap\\n...\\n.@.\\n")
    >>> _ = (d / "m.scen").write_text("version 1\\n0\\tm.map\\t3\\t2\\t0\\t1\\t2\\t1\\t3\\n")
    >>> inst = load_movingai(d / "m.map", d / "m.scen", 1)
    >>> inst.shape, inst.start.tolist(), inst.target.tolist()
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
    check_on_map(blocked, starts, "start", str(scen_path))
    check_on_map(blocked, goals, "goal", str(scen_path))
    return Instance(blocked.shape, starts, goals, blocked, name=Path(scen_path).stem)
