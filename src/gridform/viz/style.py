"""The colours of every gridform picture: PNGs, GIF frames and the HTML viewer.

One source, so that a wall, a moving obstacle or the goal looks the same in each.
Walls (static obstacles) are slate; moving obstacles follow the paper's Figs. 1-2:
the current cells O(l) black, the predicted cells O(l+1) grey.

Examples
--------
>>> rgb(WALL)
(77, 88, 102)
"""

from __future__ import annotations

__all__ = [
    "DESIRED",
    "DESIRED_EDGE",
    "GOAL",
    "GRID",
    "HEADING",
    "MOVING",
    "MOVING_NEXT",
    "ROUTE",
    "WAIT",
    "WAIT_OTHER",
    "WALL",
    "rgb",
]

WALL = "#4d5866"  # static obstacle
MOVING = "#000000"  # moving obstacle now, O(l)
MOVING_NEXT = "#a0a0a0"  # moving obstacle predicted, O(l+1)
DESIRED = "#c8ebc8"  # desired cell (fill)
DESIRED_EDGE = "#2ca02c"  # desired cell (outline)
GOAL = "#ffc800"  # the goal: a gold star everywhere
GRID = "#dcdcdc"  # cell borders
HEADING = "#dc0000"  # the group heading
ROUTE = "#707070"  # the center's route
WAIT = "#d00000"  # waiting relation, agents on a deadlock cycle
WAIT_OTHER = "#e08000"  # waiting relation, agents not on a cycle


def rgb(color: str) -> tuple[int, int, int]:
    """``'#rrggbb'`` as a ``(r, g, b)`` tuple of 0..255.

    Parameters
    ----------
    color : str
        A colour of this module, ``'#rrggbb'``.

    Returns
    -------
    (int, int, int)

    Examples
    --------
    >>> rgb("#ff8000")
    (255, 128, 0)
    """
    return (int(color[1:3], 16), int(color[3:5], 16), int(color[5:7], 16))
