"""Malformed input files: FileFormatError in the API, exit 2 and one line on the CLI.

One test per example of issue 12 ("Tracebacks instead of exit 2", "Security and
smaller items"), through the shared decoding helper ``gridform._decode``.
"""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from gridform._decode import json_depth, load_npy_bytes, loads_json
from gridform.cli import main
from gridform.exceptions import FileFormatError
from gridform.grid import load_formation
from gridform.io import (
    find_tswap_map,
    load_instance,
    load_plan,
    load_tswap,
    read_map,
    read_tswap_instance,
)
from gridform.world import load_scenario

DATA = Path(__file__).parent / "data"
EXAMPLES = Path(__file__).parent.parent / "examples"


def _doc(name: str) -> dict:
    return json.loads((DATA / name).read_text())


def _write(path: Path, doc: object) -> Path:
    path.write_text(json.dumps(doc))
    return path


def _one_line_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str], match: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err
    return err


# ------------------------------------------------------------ numbers out of range


def test_cell_of_10_to_the_30_in_an_instance(tmp_path: Path, capsys) -> None:
    doc = _doc("instance-ok.json")
    doc["start"][0] = [10**30, 0]
    path = _write(tmp_path / "big.json", doc)
    with pytest.raises(FileFormatError, match=r"field 'start': item 0 must be a \[row, col\]"):
        load_instance(path)
    _one_line_exit_2(["transition", str(path), "--quiet"], capsys, "field 'start'")
    _one_line_exit_2(["validate", str(path)], capsys, "field 'start'")


def test_cell_of_10_to_the_30_in_a_plan(tmp_path: Path) -> None:
    doc = _doc("plan-ok.json")
    doc["trajectory"][1][0] = [10**30, 0]
    with pytest.raises(FileFormatError, match=r"trajectory\[1\]"):
        load_plan(_write(tmp_path / "p.json", doc))


def test_cell_of_10_to_the_30_in_a_tswap_instance(tmp_path: Path) -> None:
    p = tmp_path / "t.txt"
    p.write_text(f"map_file=m.map\nagents=1\n{10**30},0,1,1\n")
    with pytest.raises(FileFormatError, match="line 3: expected 'key=value' or 'sx,sy,gx,gy'"):
        read_tswap_instance(p)


@pytest.mark.parametrize("name", ["instance-ok.json", "plan-ok.json"])
def test_rows_1e18_is_not_a_size(tmp_path: Path, name: str, capsys) -> None:
    doc = _doc(name)
    doc["grid"]["rows"] = 1e18
    path = _write(tmp_path / name, doc)
    _one_line_exit_2(["validate", str(path)], capsys, "rows and cols must be positive integers")


def test_run_world_rows_1e18_exits_2(tmp_path: Path, capsys) -> None:
    doc = _doc("run-ok.json")
    doc["world"]["rows"] = 1e18
    path = _write(tmp_path / "run.json", doc)
    _one_line_exit_2(["validate", str(path)], capsys, "shape must be a pair of integers")


# ------------------------------------------------------------ JSON, UTF-8, .npy


def test_json_nested_10_to_the_5_deep(tmp_path: Path, capsys) -> None:
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(FileFormatError, match="JSON nested 100000 deep"):
        load_instance(path)
    for cmd in (["transition", str(path)], ["validate", str(path)], ["view", str(path)]):
        _one_line_exit_2(cmd, capsys, "nested 100000 deep")


def test_json_depth_skips_brackets_in_strings() -> None:
    assert json_depth('{"a": "[[[[\\"[[["}') == 1
    assert json_depth(b"[[[]]]") == 3
    assert loads_json('{"a": [[1]]}', "x") == {"a": [[1]]}


def test_toml_with_a_non_utf8_byte(tmp_path: Path, capsys) -> None:
    path = tmp_path / "bad.toml"
    path.write_bytes(b'name = "\xff"\nagents = 3\n')
    with pytest.raises(FileFormatError, match=r"bad\.toml: not a UTF-8 text file \(byte 8"):
        load_scenario(path)
    _one_line_exit_2(["simulate", str(path)], capsys, "not a UTF-8 text file")


def test_toml_loaded_as_a_formation_is_not_called_pickled(tmp_path: Path) -> None:
    path = tmp_path / "f.toml"
    shutil.copy(EXAMPLES / "two_gates.toml", path)
    with pytest.raises(FileFormatError, match=r"neither a \.npy array nor an ASCII grid") as exc:
        load_formation(path)
    assert "pickle" not in str(exc.value)


def test_npy_header_claiming_a_huge_shape_is_refused_before_allocating() -> None:
    buf = io.BytesIO()
    np.save(buf, np.zeros((2, 2), dtype=bool))
    data = buf.getvalue().replace(b"'shape': (2, 2)", b"'shape': (99999999, 9)")
    with pytest.raises(FileFormatError, match=r"needs 899999991 data bytes, the file has \d+$"):
        load_npy_bytes(data, "f.npy")


def test_npy_of_objects_is_refused(tmp_path: Path) -> None:
    buf = io.BytesIO()
    np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(FileFormatError, match="holds object data"):
        load_npy_bytes(buf.getvalue(), "f.npy")


# ------------------------------------------------------------ directories


@pytest.mark.parametrize(
    "argv",
    [
        ["transition", "{d}"],
        ["validate", "{d}"],
        ["simulate", "{d}"],
        ["execute", "{d}"],
        ["view", "{d}"],
        ["export", "{d}", "--csv", "{d}/x.csv"],
        ["solve", "--map", "{d}", "--scen", "{d}"],
        ["solve", "--tswap-instance", "{d}"],
        ["validate", "{f}", "--instance", "{d}"],
    ],
)
def test_a_directory_given_as_an_input_file(tmp_path: Path, argv: list[str], capsys) -> None:
    shutil.copy(DATA / "plan-ok.json", tmp_path / "plan.json")
    argv = [a.format(d=tmp_path, f=tmp_path / "plan.json") for a in argv]
    err = _one_line_exit_2(argv, capsys, "is a directory")
    assert "no such file" not in err


def test_a_directory_in_the_api(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="is a directory, not a file"):
        load_instance(tmp_path)
    with pytest.raises(FileFormatError, match="is a directory, not a file"):
        read_map(tmp_path)


# ------------------------------------------------------------ maps and scenarios


def test_scen_whose_size_disagrees_with_its_map(tmp_path: Path, capsys) -> None:
    shutil.copy(DATA / "tiny-3x5.map", tmp_path / "m.map")
    text = (DATA / "tiny-3x5.scen").read_text().replace("\t5\t3\t", "\t6\t3\t")
    (tmp_path / "m.scen").write_text(text)
    argv = ["solve", "--map", str(tmp_path / "m.map"), "--scen", str(tmp_path / "m.scen")]
    _one_line_exit_2(argv, capsys, "map_width x map_height 6x3 differs from the map")


def test_pillars_yaml_works_outside_the_source_checkout(tmp_path: Path) -> None:
    pytest.importorskip("yaml", reason="the YAML scenario needs pyyaml")
    # copied away from the repository: its map is found among the bundled maps
    shutil.copy(EXAMPLES / "pillars_yaml.yaml", tmp_path / "p.yaml")
    scenario = load_scenario(tmp_path / "p.yaml")
    assert scenario.world.shape == (32, 32) and scenario.n_agents == 8


def test_a_map_file_beside_the_scenario_wins_over_a_bundled_one(tmp_path: Path) -> None:
    (tmp_path / "random-32-32-10.map").write_text(
        "type octile\nheight 1\nwidth 40\nmap\n" + "." * 40
    )
    doc = {"name": "m", "agents": 1, "start": [0, 5], "goal": [0, 30]}
    lines = [f"{k} = {json.dumps(v)}" for k, v in doc.items()]
    lines += ["[world]", 'map = "random-32-32-10.map"', "[formation]", 'name = "line"']
    (tmp_path / "s.toml").write_text("\n".join(lines) + "\n")
    assert load_scenario(tmp_path / "s.toml").world.shape == (1, 40)


# ------------------------------------------------------------ security


def test_tswap_map_file_cannot_leave_the_map_folders(tmp_path: Path, capsys) -> None:
    inst = tmp_path / "inst.txt"
    inst.write_text("map_file=../../../../etc/passwd\nagents=1\n0,0,1,0\n")
    with pytest.raises(FileFormatError, match="points outside the map folders") as exc:
        load_tswap(inst)
    assert "root:" not in str(exc.value)
    err = _one_line_exit_2(["solve", "--tswap-instance", str(inst)], capsys, "outside")
    assert "root:" not in err
    with pytest.raises(FileFormatError, match="points outside"):
        find_tswap_map(inst, "sub/../../x.map")


def test_a_file_that_is_not_a_map_is_never_echoed(tmp_path: Path) -> None:
    secret = tmp_path / "secret.map"
    secret.write_text("root:x:0:0:root:/root:/bin/bash\n")
    inst = tmp_path / "inst.txt"
    inst.write_text("map_file=secret.map\nagents=1\n0,0,1,0\n")
    with pytest.raises(FileFormatError, match=r"not a Moving AI \.map file") as exc:
        load_tswap(inst)
    assert "root:" not in str(exc.value) and "/bin/bash" not in str(exc.value)


def test_a_json_file_too_large_to_parse_is_refused_before_it_is_read(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from gridform.exceptions import ResourceLimitError
    from gridform.limits import memory_limit

    d = _doc("instance-ok.json")
    d["name"] = "x" * 100_000  # a 100 kB file: about 2.4 MB to parse
    path = _write(tmp_path / "big.json", d)
    with (
        memory_limit(1 << 20),
        pytest.raises(
            ResourceLimitError, match=r"big\.json: parsing 9.\.. KiB of JSON needs about 2\.. MiB"
        ),
    ):
        load_instance(path)
    assert load_instance(path).name == d["name"]  # within the default limit
    err = _one_line_exit_2(
        ["transition", str(path), "--max-memory", "1M"], capsys, "over the memory limit of 1.0 MiB"
    )
    assert "parsing" in err
