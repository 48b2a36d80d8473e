"""World maps: MovingAI, ASCII, PNG, numpy; moving obstacles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gridform.exceptions import FileFormatError, InvalidInputError
from gridform.world import (
    MovingObstacle,
    load_world,
    moving_cells,
    moving_occupancy,
    parse_world_ascii,
    world_to_ascii,
)

#: shared/ beside the repository: <repo>/../shared/benchmarks
BENCH = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai" / "maps"


@pytest.mark.skipif(not BENCH.exists(), reason="shared/benchmarks is not beside the repository")
def test_movingai_benchmark_non_square_pins_row_col():
    w = load_world(BENCH / "den312d.map")
    assert w.shape == (81, 65)  # height 81 rows, width 65 columns
    # third line of the map: "TTTTT.TTTTT.TTTTTTT........."
    assert not w[2, 5] and w[2, 4] and not w[2, 11] and w[2, 12]
    assert w[0].all()


@pytest.mark.skipif(not BENCH.exists(), reason="shared/benchmarks is not beside the repository")
def test_movingai_benchmark_empty_and_random():
    assert not load_world(BENCH / "empty-8-8.map").any()
    w = load_world(BENCH / "random-32-32-10.map")
    assert w.shape == (32, 32)
    first = (BENCH / "random-32-32-10.map").read_text().splitlines()[4]
    assert [bool(ch == "@") for ch in first] == w[0].tolist()


def test_hand_made_map_file_rows_and_water(tmp_path):
    p = tmp_path / "tiny.map"
    p.write_text("type octile\nheight 2\nwidth 3\nmap\n.@W\nT.G\n")
    w = load_world(p)
    assert w.tolist() == [[False, True, True], [True, False, False]]
    assert load_world(p, water_blocked=False).tolist() == [
        [False, True, False],
        [True, False, False],
    ]


def test_ascii_file_and_text(tmp_path):
    p = tmp_path / "w.txt"
    p.write_text("\n..#.\n@...\n\n")
    assert load_world(p).astype(int).tolist() == [[0, 0, 1, 0], [1, 0, 0, 0]]
    text = "..#.\n@..."
    assert (load_world(text) == load_world(p)).all()
    assert world_to_ascii(load_world(text)) == "..#.\n#..."


def test_png_dark_is_blocked(tmp_path):
    from PIL import Image

    img = np.full((3, 5), 255, dtype=np.uint8)
    img[0, 4] = 0
    img[2, 1] = 40
    img[1, 2] = 200  # light grey: free
    Image.fromarray(img, mode="L").save(tmp_path / "w.png")
    w = load_world(tmp_path / "w.png")
    assert w.shape == (3, 5)
    assert np.argwhere(w).tolist() == [[0, 4], [2, 1]]


def test_png_rgba_transparent_is_free(tmp_path):
    from PIL import Image

    rgba = np.zeros((2, 2, 4), dtype=np.uint8)  # black but fully transparent
    rgba[0, 0] = (0, 0, 0, 255)  # opaque black
    Image.fromarray(rgba, mode="RGBA").save(tmp_path / "a.png")
    assert load_world(tmp_path / "a.png").tolist() == [[True, False], [False, False]]


def test_numpy_array_and_npy(tmp_path):
    arr = np.array([[0, 1], [1, 0], [0, 0]])
    np.save(tmp_path / "w.npy", arr)
    assert load_world(tmp_path / "w.npy").tolist() == arr.astype(bool).tolist()
    assert load_world(arr).shape == (3, 2)


def test_bad_worlds():
    with pytest.raises(FileFormatError, match=r"row 1 col 0 has unknown character 'x'"):
        parse_world_ascii("..\nx.")
    with pytest.raises(FileFormatError, match=r"row 1 has 1 characters, row 0 has 2"):
        parse_world_ascii("..\n.")
    with pytest.raises(InvalidInputError, match="world matrix must be boolean or 0/1"):
        load_world(np.array([[0, 2]]))
    with pytest.raises(InvalidInputError, match="non-empty 2-D"):
        load_world(np.zeros(3))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_world("no/such/map.map")
    with pytest.raises(InvalidInputError, match=r"threshold must be in 0\.\.256"):
        load_world(np.zeros((2, 2)), threshold=300)


def test_bad_map_file(tmp_path):
    p = tmp_path / "bad.map"
    p.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n..\n")
    with pytest.raises(FileFormatError):
        load_world(p)


# ----------------------------------------------------------------------------- moving


def test_moving_path_stay_vanish_loop():
    ob = MovingObstacle.from_path([(0, 0), (1, 1), (1, 2)])
    assert [ob.anchor_at(k) for k in range(5)] == [(0, 0), (1, 1), (1, 2), (1, 2), (1, 2)]
    ob = MovingObstacle.from_path([(0, 0), (1, 1)], after="vanish", start_step=2)
    assert [ob.anchor_at(k) for k in range(5)] == [None, None, (0, 0), (1, 1), None]
    ob = MovingObstacle.from_path([(0, 0), (0, 1), (1, 1)], after="loop")
    assert [ob.anchor_at(k) for k in range(5)] == [(0, 0), (0, 1), (1, 1), (0, 0), (0, 1)]


def test_moving_shape_velocity_and_clipping():
    ob = MovingObstacle.from_velocity((0, -1), (1, 1), footprint=[(0, 0), (0, 1), (1, 0)])
    assert sorted(ob.cells_at(0, (3, 3)).tolist()) == [[0, 0]]  # (0,-1), (1,-1) off the world
    assert sorted(ob.cells_at(1, (3, 3)).tolist()) == [[1, 0], [1, 1], [2, 0]]
    occ = moving_occupancy([ob], 1, (3, 3))
    assert occ.sum() == 3 and occ[2, 0]
    assert moving_cells([], 0, (2, 2)).shape == (0, 2)
    stop = MovingObstacle.from_velocity((0, 0), (0, 1), steps=2)
    assert stop.anchor_at(10) == (0, 2)


def test_moving_errors_name_obstacle_and_step():
    with pytest.raises(
        InvalidInputError, match=r"'cart' jumps from \(1, 1\) at step 1 to \(3, 1\) at step 2"
    ):
        MovingObstacle.from_path([(0, 0), (1, 1), (3, 1)], name="cart")
    with pytest.raises(InvalidInputError, match=r"'ring' jumps .* the loop back to step 0"):
        MovingObstacle.from_path([(0, 0), (0, 1), (0, 2)], name="ring", after="loop")
    with pytest.raises(InvalidInputError, match=r"velocity of moving obstacle 'fast' is \(2, 0\)"):
        MovingObstacle.from_velocity((0, 0), (2, 0), name="fast")
    with pytest.raises(InvalidInputError, match="after of moving obstacle"):
        MovingObstacle.from_path([(0, 0)], after="bounce")
    with pytest.raises(InvalidInputError, match="footprint of moving obstacle 'x' repeats a cell"):
        MovingObstacle.from_path([(0, 0)], footprint=[(0, 0), (0, 0)], name="x")
    with pytest.raises(InvalidInputError, match="steps of moving obstacle"):
        MovingObstacle.from_velocity((0, 0), (0, 1), steps=-1)
