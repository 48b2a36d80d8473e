"""The grid model: formations as matrices or cells, shapes, ASCII art and .npy files."""

from __future__ import annotations

import numpy as np
import pytest

from gridform import FileFormatError, InvalidFormationError, InvalidObstaclesError
from gridform.grid import (
    FORMATION_NAMES,
    as_cells,
    as_obstacles,
    default_grid_shape,
    format_ascii,
    load_formation,
    named_formation,
    parse_ascii,
    to_matrix,
)


@pytest.mark.parametrize("name", FORMATION_NAMES)
@pytest.mark.parametrize("n", [1, 2, 5, 12, 50])
def test_shapes_fit_the_default_grid_and_are_distinct(name, n):
    cells = named_formation(name, n)
    assert cells.shape == (n, 2)
    side = 2 * n + 1
    assert (cells >= 0).all() and (cells < side).all()
    assert len(np.unique(cells, axis=0)) == n
    # centered: the bounding box center is within one cell of the grid center
    mid = (cells.min(axis=0) + cells.max(axis=0)) / 2
    assert np.abs(mid - n).max() <= 1


def test_paper_v_by_hand():
    # apex in front (row 4), arms one row and one column further out each
    assert named_formation("v", 5).tolist() == [[4, 5], [5, 4], [5, 6], [6, 3], [6, 7]]


def test_shapes_on_a_given_grid_and_errors():
    assert named_formation("column", 3, shape=(5, 3)).tolist() == [[1, 1], [2, 1], [3, 1]]
    with pytest.raises(InvalidFormationError, match="unknown formation name 'star'"):
        named_formation("star", 3)
    with pytest.raises(InvalidFormationError, match="does not fit the 2x2 grid"):
        named_formation("line", 5, shape=(2, 2))
    with pytest.raises(InvalidFormationError, match="n_agents must be an integer >= 1, got 0"):
        default_grid_shape(0)


def test_matrix_and_cells_round_trip():
    cells = np.array([[0, 2], [1, 0], [2, 1]])
    F = to_matrix(cells, (3, 3))
    assert F.dtype == bool and F.sum() == 3
    assert as_cells(F).tolist() == sorted(cells.tolist())  # row-major order


def test_bool_matrix_with_two_columns_is_a_matrix():
    F = np.array([[True, False], [False, True], [False, False]])
    assert as_cells(F).tolist() == [[0, 0], [1, 1]]
    # an integer (N, 2) array is always cells
    assert as_cells(np.array([[1, 0], [0, 1]]), (3, 2)).tolist() == [[1, 0], [0, 1]]


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (np.zeros((0, 2), int), "has no agents"),
        (np.zeros((3, 3), int), "has no agents"),
        (np.array([[0, 0], [0, 0]]), r"agents \[0, 1\] on the same cell \(0, 0\)"),
        (np.array([[0.5, 1]]), "cells must be integers"),
        (np.array([1, 2, 3]), r"got an array of shape \(3,\)"),
        (np.array([[2, 0], [1, 2]]) * 2, r"cell \(4, 0\) of agent 0 is off the 3x3 grid"),
    ],
)
def test_bad_formations(value, match):
    with pytest.raises(InvalidFormationError, match=match):
        as_cells(value, (3, 3))


def test_bad_matrix():
    with pytest.raises(InvalidFormationError, match="matrix must be binary"):
        as_cells(np.array([[0, 2, 0], [0, 0, 0]]))
    with pytest.raises(InvalidFormationError, match=r"shape \(2, 3\), the grid is 3x3"):
        as_cells(np.zeros((2, 3), bool), (3, 3))


def test_obstacles():
    assert as_obstacles([[1, 1]], (2, 2)).tolist() == [[False, False], [False, True]]
    with pytest.raises(InvalidObstaclesError, match=r"cell \(2, 0\) is off the 2x2 grid"):
        as_obstacles([[2, 0]], (2, 2))
    with pytest.raises(InvalidObstaclesError, match="matrix must be binary"):
        as_obstacles(np.full((2, 2), 3), (2, 2))
    with pytest.raises(InvalidObstaclesError, match=r"got an array of shape \(3, 3\)"):
        as_obstacles(np.zeros((3, 3)), (2, 2))


def test_ascii_round_trip():
    text = "o.#\n.o.\n##."
    shape, O, agents = parse_ascii(text)
    assert shape == (3, 3)
    assert format_ascii(shape, O, agents) == text
    with pytest.raises(InvalidFormationError, match="row 1 has 2 characters, row 0 has 3"):
        parse_ascii("o.#\n..")
    with pytest.raises(InvalidFormationError, match="unknown character 'x'"):
        parse_ascii("ox.")
    with pytest.raises(InvalidFormationError, match="ascii grid is empty"):
        parse_ascii("\n\n")


def test_npy_files(tmp_path):
    np.save(tmp_path / "f.npy", to_matrix([[0, 1], [2, 2]], (3, 3)))
    assert load_formation(tmp_path / "f.npy").tolist() == [[0, 1], [2, 2]]
    np.save(tmp_path / "c.npy", np.array([[1, 1]]))
    assert load_formation(tmp_path / "c.npy", shape=(2, 2)).tolist() == [[1, 1]]
    (tmp_path / "bad.npy").write_text("not numpy")
    with pytest.raises(FileFormatError, match="cannot read formation file"):
        load_formation(tmp_path / "bad.npy")
