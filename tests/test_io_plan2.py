"""The compact plan file ``gridform/plan@2``: round trips, both versions read, bad input.

Every plan written is read back to the same ``gridform/plan@1``-layout dict that
:func:`plan_to_dict` gives, and the validator (its own reader) accepts the raw
``gridform/plan@2`` object as well as the loaded dict.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gridform.exceptions import FileFormatError, InvalidInputError
from gridform.io import (
    load_json,
    load_plan,
    plan_to_compact,
    plan_to_dict,
    save_plan,
)
from gridform.mapf import solve_unlabeled
from gridform.validator import validate

DATA = Path(__file__).parent / "data"


def _plan(seed: int, n: int, following: bool):
    rng = np.random.default_rng(seed)
    blocked = rng.random((7, 9)) < 0.2
    free = np.argwhere(~blocked)
    n = min(n, len(free) // 2)
    pick = rng.permutation(len(free))
    from scipy import ndimage

    labels, _ = ndimage.label(~blocked)
    # starts and targets on one component, so the plan is feasible
    big = np.bincount(labels[~blocked]).argmax()
    cells = free[labels[free[:, 0], free[:, 1]] == big]
    pick = rng.permutation(len(cells))
    n = min(n, len(cells))
    return solve_unlabeled(cells[pick[:n]], cells[pick[-n:]], blocked, following=following)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 12), st.booleans())
def test_round_trip_equals_plan_to_dict(tmp_path_factory, seed, n, following):
    plan = _plan(seed, n, following)
    p = tmp_path_factory.mktemp("plans") / "plan.json"
    save_plan(plan, p)
    raw = load_json(p)
    assert raw["format"] == "gridform/plan@2"
    assert len(raw["map"]) == plan.shape[0]
    assert load_plan(p).to_dict() == plan_to_dict(plan)
    assert validate(raw) == [] and validate(load_plan(p)) == []


def test_plan1_files_still_read(tmp_path):
    d = load_plan(DATA / "plan-ok.json")  # a gridform/plan@1 file
    assert d.to_dict()["format"] == "gridform/plan@1"
    # written again, it is a plan@2 file that reads back to the same plan
    save_plan(d, tmp_path / "again.json")
    assert load_json(tmp_path / "again.json")["format"] == "gridform/plan@2"
    assert load_plan(tmp_path / "again.json").to_dict() == d.to_dict()


def test_map_is_stored_once_as_text():
    blocked = np.zeros((3, 4), dtype=bool)
    blocked[1, 1:3] = True
    plan = solve_unlabeled([[0, 0]], [[2, 3]], blocked)
    d = plan_to_compact(plan)
    assert d["map"] == ["....", ".@@.", "...."]
    assert "obstacles" not in d
    assert d["trajectory"]["steps"] == len(plan.trajectory)
    assert d["trajectory"]["cells"] == plan.trajectory.ravel().tolist()


def _good() -> dict:
    return plan_to_compact(plan_from_compact_dict())


def plan_from_compact_dict() -> dict:
    return load_plan(DATA / "plan-ok.json").to_dict()


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d.pop("map"), r"missing field 'map'"),
        (lambda d: d["map"].pop(), r"field 'map': expected a list of \d+ strings"),
        (lambda d: d["map"].__setitem__(0, "x" * len(d["map"][0])), r"row 0 has 'x'"),
        (lambda d: d["map"].__setitem__(0, "."), r"row 0 must be a string of \d+ characters"),
        (lambda d: d["trajectory"]["cells"].pop(), r"field 'trajectory.cells': has \d+ integers"),
        (lambda d: d["trajectory"].update(agents=7), r"field 'trajectory': steps must be >= 1"),
        (lambda d: d.update(trajectory=[]), r"field 'trajectory': expected an object"),
        (lambda d: d["paths"]["lengths"].pop(), r"field 'paths.lengths': has 1 integers"),
        (lambda d: d["paths"]["cells"].append(1.5), r"'paths.cells': item \d+ must be an .*1\.5"),
        (lambda d: d["paths"].update(cells={}), r"field 'paths.cells': expected a flat list"),
        (lambda d: d["paths"].update(lengths=[0, 0]), r"every path has at least one cell"),
    ],
)
def test_malformed_plan2(tmp_path, change, match):
    d = _good()
    change(d)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    with pytest.raises(FileFormatError, match=r"bad\.json: .*" + match):
        load_plan(p)
    # the validator reads it on its own and reports a shape violation, no exception
    kinds = {v.kind for v in validate(d)}
    assert kinds == {"malformed"}


def test_a_bool_among_the_flat_integers_is_refused(tmp_path):
    d = _good()
    d["trajectory"]["cells"][0] = True  # json writes true; an int64 array would hold 1
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    with pytest.raises(FileFormatError, match=r"'trajectory.cells': item 0 must be an integer"):
        load_plan(p)


def test_write_is_atomic_and_never_overwrites(tmp_path):
    plan = plan_from_compact_dict()
    p = tmp_path / "p.json"
    p.write_text("mine")
    with pytest.raises(InvalidInputError, match=r"p\.json already exists; pass overwrite=True"):
        save_plan(plan, p)
    assert p.read_text() == "mine"
    save_plan(plan, p, overwrite=True)
    assert load_plan(p).to_dict() == plan
    assert sorted(x.name for x in tmp_path.iterdir()) == ["p.json"]  # no temporary left
    # the mode a new file gets (not mkstemp's private 0600)
    import os

    umask = os.umask(0)
    os.umask(umask)
    assert (p.stat().st_mode & 0o777) == 0o666 & ~umask


def test_validator_finds_kinematic_errors_in_plan2():
    d = _good()
    d["trajectory"]["cells"][4:8] = [1, 1, 1, 1]  # step 1: a jump and a vertex conflict
    assert {"jump", "vertex"} <= {v.kind for v in validate(d)}
