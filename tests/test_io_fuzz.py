"""Fuzzing every file reader: arbitrary bytes and mutated valid files (issue 12).

Each reader, given any bytes, returns a parsed object or raises the package's
:class:`~gridform.exceptions.FileFormatError` -- never another exception -- within
a bounded time (hypothesis' ``deadline``). The validators, given any parsed
document, return a list of violations and never raise. ``make test`` runs a few
dozen examples per reader (derandomized, so every run is the same); ``make fuzz``
runs a longer, random campaign (``GRIDFORM_FUZZ_EXAMPLES``, 1000 there by default).

Sizes a file declares that are valid but too large for memory (a 10^5 x 10^5
grid) are not this module's business (the memory bound refuses them); to keep a
mutation from allocating gigabytes, every call runs under an address-space limit,
and a ``MemoryError`` is accepted only when the document declares such a size.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import tempfile
from collections.abc import Callable, Iterator
from datetime import timedelta
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gridform.exceptions import FileFormatError
from gridform.grid import load_formation
from gridform.io import (
    load_instance,
    load_movingai,
    load_plan,
    load_run,
    read_map,
    read_mapf_vis,
    read_scen,
    read_tswap_instance,
    save_plan,
)
from gridform.validator import validate, validate_execution, validate_run
from gridform.world import load_scenario, load_world

DATA = Path(__file__).parent / "data"
EXAMPLES = Path(__file__).parent.parent / "examples"
LONG = "GRIDFORM_FUZZ_EXAMPLES" in os.environ
FUZZ = settings(
    max_examples=int(os.environ.get("GRIDFORM_FUZZ_EXAMPLES", "30")),
    derandomize=not LONG,
    deadline=timedelta(seconds=5),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)
#: declared grids above this many cells are the memory bound's (part A of issue 12)
HUGE_CELLS = 10**7

#: byte strings that have broken readers before: overflowing, float, deep, non-UTF-8
TOKENS = [
    b"1e18", b"10" * 16, b"-1", b"0", b"[" * 40, b"{", b"null", b'"x"', b"\xff\xfe",
    b"NaN", b"true", b"\n", b"\t", b"=", b",", b"@", b"1" * 30, b"99999", b"3.5",
    b"\x00", b"\x93NUMPY", b"'", b"#", b"[[1, 2]]", b"map_file=../../etc/passwd",
]  # fmt: skip


@contextlib.contextmanager
def _memory_cap(extra: int = 3 * 2**30) -> Iterator[None]:
    """Limit the address space to its current size plus ``extra`` bytes."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    try:
        with open("/proc/self/statm") as fh:
            used = int(fh.read().split()[0]) * resource.getpagesize()
    except OSError:
        yield
        return
    cap = used + extra if hard == resource.RLIM_INFINITY else min(used + extra, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _declares_huge(data: bytes) -> bool:
    """Whether a JSON/TOML/YAML document names a grid of more than HUGE_CELLS cells."""
    try:
        doc = json.loads(data)
    except Exception:
        return b"grid" in data or b"agents" in data  # a TOML/YAML size we cannot tell
    sizes = []
    for key in ("grid", "world"):
        g = doc.get(key) if isinstance(doc, dict) else None
        if isinstance(g, dict):
            sizes.append((g.get("rows"), g.get("cols")))
    return any(
        all(isinstance(v, int) for v in s) and s[0] * s[1] > HUGE_CELLS  # type: ignore[operator]
        for s in sizes
    )


def _check(reader: Callable[[Path], Any], data: bytes, suffix: str) -> Any:
    """Write ``data`` to a fresh file, read it: a result or FileFormatError, nothing else."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / f"f{suffix}"
        path.write_bytes(data)
        try:
            with _memory_cap():
                return reader(path)
        except FileFormatError:
            return None
        except MemoryError:
            if not _declares_huge(data):
                raise
            return None


@st.composite
def mutated(draw: st.DrawFn, seed: bytes) -> bytes:
    """``seed`` after 1-4 byte-level mutations (flip, insert, delete, cut, repeat, token)."""
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["flip", "insert", "delete", "cut", "repeat", "token"]))
        pos = draw(st.integers(0, len(data)))
        if kind == "flip" and pos < len(data):
            data[pos] = draw(st.integers(0, 255))
        elif kind == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=4))
        elif kind == "delete":
            del data[pos : pos + draw(st.integers(1, 8))]
        elif kind == "cut":
            del data[pos:]
        elif kind == "repeat":
            data[pos:pos] = data[pos : pos + draw(st.integers(1, 16))]
        else:
            data[pos:pos] = draw(st.sampled_from(TOKENS))
    return bytes(data)


JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**30), 10**30)
    | st.floats(allow_nan=True)
    | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=3)
    ),
    max_leaves=8,
)


def _places(doc: Any, path: tuple = ()) -> list[tuple]:
    out = [path]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.extend(_places(v, (*path, k)))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:6]):
            out.extend(_places(v, (*path, i)))
    return out


@st.composite
def mutated_json(draw: st.DrawFn, seed: bytes) -> bytes:
    """A valid JSON document with one value replaced (a type, a size, a deep list)."""
    doc = json.loads(seed)
    places = _places(doc)[1:]
    where = draw(st.sampled_from(places))
    parent = doc
    for key in where[:-1]:
        parent = parent[key]
    parent[where[-1]] = draw(JSON_VALUES)
    return json.dumps(doc, allow_nan=True).encode()


def _seed(name: str) -> bytes:
    return (DATA / name).read_bytes()


def _plan2_seed() -> bytes:
    buf = tempfile.mkdtemp()
    p = Path(buf) / "p2.json"
    save_plan(json.loads(_seed("plan-ok.json")), p)
    return p.read_bytes()


def _npy_seed(arr: Any) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.asarray(arr))
    return buf.getvalue()


def _execution_seed() -> bytes:
    from gridform.execution import execute

    ex = execute(json.loads(_seed("plan-ok.json")), rng=0)
    return json.dumps(ex.to_dict(source="plan.json")).encode()


def _validate_execution_file(path: Path) -> Any:
    from gridform.execution import load_execution

    doc = load_execution(path)
    assert isinstance(validate_execution(doc), list)
    return doc


def _viewer_scene(path: Path) -> Any:
    from gridform.viz.viewer import scene

    return scene(path)


def _validate_plan_file(path: Path) -> Any:
    plan = load_plan(path)
    assert isinstance(validate(plan), list)
    return plan


def _validate_run_file(path: Path) -> Any:
    run = load_run(path)
    assert isinstance(validate_run(run), list)
    return run


# reader, suffix, valid seed file
READERS: dict[str, tuple[Callable[[Path], Any], str, bytes]] = {
    "instance": (load_instance, ".json", _seed("instance-ok.json")),
    "plan@1": (_validate_plan_file, ".json", _seed("plan-ok.json")),
    "plan@2": (_validate_plan_file, ".json", _plan2_seed()),
    "run": (_validate_run_file, ".json", _seed("run-ok.json")),
    "execution": (_validate_execution_file, ".json", _execution_seed()),
    "viewer-plan": (_viewer_scene, ".json", _seed("plan-ok.json")),
    "viewer-run": (_viewer_scene, ".json", _seed("run-ok.json")),
    "scenario-toml": (load_scenario, ".toml", (EXAMPLES / "two_gates.toml").read_bytes()),
    "scenario-yaml": (load_scenario, ".yaml", (EXAMPLES / "pillars_yaml.yaml").read_bytes()),
    "movingai-map": (read_map, ".map", _seed("tiny-3x5.map")),
    "movingai-scen": (read_scen, ".scen", _seed("tiny-3x5.scen")),
    "tswap": (read_tswap_instance, ".txt", _seed("tiny-3x5_tswap.txt")),
    "ascii-world": (load_world, ".txt", b"..#.\n.#..\n....\n"),
    "ascii-formation": (load_formation, ".txt", b"o.#\n.o.\n"),
    "npy-formation": (load_formation, ".npy", _npy_seed(np.array([[0, 1], [2, 2]]))),
    "npy-world": (load_world, ".npy", _npy_seed(np.eye(3, dtype=bool))),
    "mapf-vis": (read_mapf_vis, ".txt", b"0:(0,0),(1,1),\n1:(1,0),(1,2),\n"),
}
JSON_READERS = [k for k, (_, suffix, _) in READERS.items() if suffix == ".json"]


@pytest.mark.parametrize("name", sorted(READERS))
def test_every_reader_reads_its_seed(name: str) -> None:
    """The seeds are valid: the fuzz tests start from files that parse."""
    if name == "scenario-yaml":
        pytest.importorskip("yaml", reason="the YAML scenario needs pyyaml")
    reader, suffix, seed = READERS[name]
    assert _check(reader, seed, suffix) is not None


@pytest.mark.parametrize("name", sorted(READERS))
@FUZZ
@given(data=st.data())
def test_reader_on_arbitrary_bytes(name: str, data: st.DataObject) -> None:
    reader, suffix, _ = READERS[name]
    _check(reader, data.draw(st.binary(max_size=300)), suffix)


@pytest.mark.parametrize("name", sorted(READERS))
@FUZZ
@given(data=st.data())
def test_reader_on_mutated_valid_file(name: str, data: st.DataObject) -> None:
    if name == "scenario-yaml":
        pytest.importorskip("yaml", reason="the YAML scenario needs pyyaml")
    reader, suffix, seed = READERS[name]
    _check(reader, data.draw(mutated(seed)), suffix)


@pytest.mark.parametrize("name", JSON_READERS)
@FUZZ
@given(data=st.data())
def test_json_reader_on_a_changed_value(name: str, data: st.DataObject) -> None:
    reader, suffix, seed = READERS[name]
    _check(reader, data.draw(mutated_json(seed)), suffix)


@FUZZ
@given(data=st.data())
def test_movingai_pair_on_mutated_files(data: st.DataObject) -> None:
    """A map and a scenario together (the sizes of one are checked against the other)."""
    map_bytes = data.draw(mutated(_seed("tiny-3x5.map")) | st.just(_seed("tiny-3x5.map")))
    scen_bytes = data.draw(mutated(_seed("tiny-3x5.scen")))
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "m.map").write_bytes(map_bytes)
        (Path(d) / "m.scen").write_bytes(scen_bytes)
        with contextlib.suppress(FileFormatError):
            load_movingai(Path(d) / "m.map", Path(d) / "m.scen")


@FUZZ
@given(doc=JSON_VALUES)
def test_validators_never_raise_on_any_document(doc: Any) -> None:
    for check in (validate, validate_run, validate_execution):
        assert isinstance(check(doc), list)
        if isinstance(doc, dict):
            for fmt in ("gridform/plan@1", "gridform/plan@2", "gridform/run@1"):
                assert isinstance(check({**doc, "format": fmt}), list)
