"""Drawing helpers shared by the pictures of :mod:`gridform.viz`.

The agent palette (RGB without matplotlib, for the rasters of :mod:`~gridform.viz.run`
and the same colours in the vector pictures), grid axes, cell images, discs,
crosses, polylines, the window that holds a picture's content, and the JSON
loader of the picture functions that take a file. Used by
:mod:`~gridform.viz.transition`, :mod:`~gridform.viz.run`,
:mod:`~gridform.viz.step` and :mod:`~gridform.viz.viewer`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._decode import load_json_file
from ..exceptions import FileFormatError, InvalidInputError

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["AGENT_PALETTE"]


# tab10 / tab20 colours as RGB in 0..255: agents are coloured without matplotlib
# in the rasters of run.py, and the same way in the vector pictures.
_TAB10 = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)
_TAB20_LIGHT = (
    (174, 199, 232),
    (255, 187, 120),
    (152, 223, 138),
    (255, 152, 150),
    (197, 176, 213),
    (196, 156, 148),
    (247, 182, 210),
    (199, 199, 199),
    (219, 219, 141),
    (158, 218, 229),
)
AGENT_PALETTE: tuple[tuple[int, int, int], ...] = _TAB10 + _TAB20_LIGHT


def agent_colors(n: int) -> np.ndarray:
    """``(n, 3)`` RGB colours in ``[0, 1]``, one per agent (20 colours, cycled)."""
    pal = np.asarray(AGENT_PALETTE, dtype=float) / 255.0
    return pal[np.arange(n) % len(pal)]


# --------------------------------------------------------------------------- plan view


def read_json_file(path: str | Path, what: str) -> dict[str, Any]:

    p = Path(path)
    try:
        data = load_json_file(p)
    except FileFormatError as exc:
        reason = str(exc).removeprefix(f"{p}: ")
        raise FileFormatError(f"{what} file {str(p)!r} is not JSON: {reason}") from None
    except OSError as exc:
        raise InvalidInputError(f"{what} file {str(p)!r} cannot be read: {exc}") from None
    if not isinstance(data, dict):
        raise FileFormatError(f"{what} file {str(p)!r} does not hold a JSON object")
    return data


def new_axes(ax: Axes | None, rows: int, cols: int) -> Axes:
    """``ax``, or the axes of a new pyplot figure sized to a ``rows x cols`` grid."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=figure_size(rows, cols))
    return fig.add_subplot()


def figure_size(rows: int, cols: int, base: float = 6.0) -> tuple[float, float]:
    aspect = rows / max(cols, 1)
    if aspect >= 1:
        return (max(3.0, base / aspect) + 0.8, base + 0.6)
    return (base + 0.8, max(2.5, base * aspect) + 0.6)


def setup_grid_axes(
    ax: Axes, rows: int, cols: int, *, show_grid: bool = True, window: tuple[int, ...] = ()
) -> None:
    """Limits, inverted y axis, equal aspect and grid lines on the cell borders."""
    from matplotlib.ticker import MaxNLocator

    r0, c0, r1, c1 = window if window else (0, 0, rows, cols)
    ax.set_xlim(c0 - 0.5, c1 - 0.5)
    ax.set_ylim(r1 - 0.5, r0 - 0.5)  # row 0 at the top
    ax.set_aspect("equal")
    ax.xaxis.set_major_locator(MaxNLocator(nbins=10, integer=True))
    ax.yaxis.set_major_locator(MaxNLocator(nbins=10, integer=True))
    ax.set_xlabel("col")
    ax.set_ylabel("row")
    if show_grid and max(r1 - r0, c1 - c0) <= 200:
        ax.set_xticks(np.arange(c0 - 0.5, c1, 1.0), minor=True)
        ax.set_yticks(np.arange(r0 - 0.5, r1, 1.0), minor=True)
        ax.grid(which="minor", color="0.8", linewidth=0.5)
        ax.tick_params(which="minor", length=0)
        ax.set_axisbelow(False)


def cells_image(
    ax: Axes, layers: Sequence[tuple[np.ndarray, Any]], rows: int, cols: int, zorder: float = 0.5
) -> Any:
    """One RGBA raster of ``(mask, colour)`` layers (later layers on top)."""
    from matplotlib.colors import to_rgba

    img = np.zeros((rows, cols, 4), dtype=float)
    for mask, color in layers:
        img[np.asarray(mask, dtype=bool)] = to_rgba(color)
    return ax.imshow(
        img,
        extent=(-0.5, cols - 0.5, rows - 0.5, -0.5),
        origin="upper",
        interpolation="nearest",
        zorder=zorder,
        aspect="equal",
    )


def draw_discs(
    ax: Axes,
    cells: np.ndarray,
    colors: Any,
    *,
    size: float = 0.7,
    hollow: bool = False,
    zorder: float = 3,
    linewidth: float = 1.5,
) -> Any:
    """Discs of diameter ``size`` cells centered on ``cells`` ((row, col))."""
    from matplotlib.collections import EllipseCollection

    cells = np.asarray(cells, dtype=float).reshape(-1, 2)
    n = len(cells)
    coll = EllipseCollection(
        widths=np.full(n, size),
        heights=np.full(n, size),
        angles=np.zeros(n),
        units="xy",
        offsets=cells[:, ::-1],
        offset_transform=ax.transData,
        facecolors="none" if hollow else colors,
        edgecolors=colors,
        linewidths=linewidth,
        zorder=zorder,
    )
    ax.add_collection(coll)
    return coll


def draw_crosses(
    ax: Axes, cells: np.ndarray, colors: Any, *, size: float = 0.6, zorder: float = 3
) -> Any:
    """Crosses ``x`` of ``size`` cells on ``cells`` ((row, col))."""
    from matplotlib.collections import LineCollection

    cells = np.asarray(cells, dtype=float).reshape(-1, 2)
    h = size / 2
    x, y = cells[:, 1], cells[:, 0]
    seg1 = np.stack([np.stack([x - h, y - h], 1), np.stack([x + h, y + h], 1)], 1)
    seg2 = np.stack([np.stack([x - h, y + h], 1), np.stack([x + h, y - h], 1)], 1)
    if not isinstance(colors, str) and np.ndim(colors) == 2:
        colors = np.concatenate([colors, colors])
    coll = LineCollection(
        list(np.concatenate([seg1, seg2])), colors=colors, linewidths=1.5, zorder=zorder
    )
    ax.add_collection(coll)
    return coll


def draw_polylines(
    ax: Axes, lines: Sequence[np.ndarray], colors: Any, *, zorder: float = 2, **kw: Any
) -> Any:
    """One polyline per agent through its cells ((L, 2) arrays of (row, col))."""
    from matplotlib.collections import LineCollection

    segs = [np.asarray(p, dtype=float)[:, ::-1] for p in lines]
    coll = LineCollection(segs, colors=colors, zorder=zorder, **kw)
    ax.add_collection(coll)
    return coll


def content_window(
    cells: Sequence[np.ndarray], rows: int, cols: int, *, margin: float = 0.1, min_margin: int = 2
) -> tuple[int, int, int, int]:
    """``(r0, c0, r1, c1)`` (ends exclusive): the cells' bounding box plus a margin.

    The margin is ``max(min_margin, margin * extent)`` cells; the whole grid is
    returned when the box would cover more than 80 % of it both ways.
    """
    pts = [np.asarray(c).reshape(-1, 2) for c in cells if np.size(c)]
    if not pts:
        return (0, 0, rows, cols)
    allc = np.concatenate(pts)
    lo, hi = allc.min(axis=0), allc.max(axis=0)
    m = int(max(min_margin, round(margin * max(hi - lo))))
    r0, c0 = max(0, int(lo[0]) - m), max(0, int(lo[1]) - m)
    r1, c1 = min(rows, int(hi[0]) + m + 1), min(cols, int(hi[1]) + m + 1)
    if (r1 - r0) > 0.8 * rows and (c1 - c0) > 0.8 * cols:
        return (0, 0, rows, cols)
    return (r0, c0, r1, c1)
