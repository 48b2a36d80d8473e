"""Route planning of the group center: 8-connected A*, wide passages, no corner cutting."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from gridform.exceptions import InvalidInputError, NoRouteError
from gridform.world import parse_world_ascii, plan_route, wall_distance

# A wall across the world with a one-cell gap on the straight line (col 10) and a
# five-cell gap a little to the side (cols 15..19).
TWO_GAPS = parse_world_ascii(
    "\n".join(["." * 25] * 8 + ["#" * 10 + "." + "#" * 4 + "....." + "#" * 5] + ["." * 25] * 8)
)


def _check_route(world, route):
    assert (np.abs(np.diff(route, axis=0)).max(axis=1) <= 1).all()
    assert not world[route[:, 0], route[:, 1]].any()
    for a, b in itertools.pairwise(route):
        d = b - a
        if d[0] and d[1]:  # no corner cutting
            assert not world[a[0] + d[0], a[1]] and not world[a[0], a[1] + d[1]]


def test_straight_route_in_open_world():
    w = np.zeros((10, 5), dtype=bool)
    route = plan_route((8, 2), (1, 2), w)
    assert route.tolist() == [[r, 2] for r in range(8, 0, -1)]


def test_prefers_the_wide_passage():
    route = plan_route((16, 10), (0, 10), TWO_GAPS)
    _check_route(TWO_GAPS, route)
    row8 = route[route[:, 0] == 8]
    assert len(row8) == 1 and 15 <= row8[0, 1] <= 19
    # without the wall cost, the direct narrow gap is shorter
    plain = plan_route((16, 10), (0, 10), TWO_GAPS, weight=0)
    assert plain[plain[:, 0] == 8][0, 1] == 10
    assert len(plain) < len(route)


def test_narrow_passage_taken_when_the_wide_one_is_far():
    w = TWO_GAPS.copy()
    w[8, 15:20] = True
    w[8, 24] = False  # a wider gap far away would need a long detour: only the narrow one
    route = plan_route((16, 10), (0, 10), w)
    assert route[route[:, 0] == 8][0, 1] == 10


def test_no_corner_cutting():
    w = parse_world_ascii(
        """
        .#
        #.
        """
    )
    with pytest.raises(NoRouteError, match=r"goal \(1, 1\) cannot be reached from start \(0, 0\)"):
        plan_route((0, 0), (1, 1), w)


def test_no_route_when_walled_off():
    w = np.zeros((5, 5), dtype=bool)
    w[2, :] = True
    with pytest.raises(NoRouteError, match="no free 8-connected route"):
        plan_route((0, 0), (4, 4), w)


def test_bad_route_inputs():
    w = np.zeros((3, 3), dtype=bool)
    w[1, 1] = True
    with pytest.raises(InvalidInputError, match=r"goal \(1, 1\) is a blocked cell"):
        plan_route((0, 0), (1, 1), w)
    with pytest.raises(InvalidInputError, match=r"start \(5, 0\) is off the 3x3 world"):
        plan_route((5, 0), (0, 0), w)
    with pytest.raises(InvalidInputError, match="clearance must be a positive number"):
        plan_route((0, 0), (2, 2), w, clearance=0)
    with pytest.raises(InvalidInputError, match="weight must be a non-negative number"):
        plan_route((0, 0), (2, 2), w, weight=-1)


def test_wall_distance_counts_the_world_edge():
    d = wall_distance(np.zeros((3, 7), dtype=bool))
    assert d[1].tolist() == [1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 1.0]
