"""Every function of the package reads in one pass: at most 80 code lines (docstring,
comments and blank lines not counted), unless a ``# long: why`` comment on its
``def`` line or the line before says why (benchmarks/longest_functions.py counts)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]


def _counter() -> ModuleType:
    path = ROOT / "benchmarks" / "longest_functions.py"
    spec = importlib.util.spec_from_file_location("longest_functions", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("longest_functions", module)
    spec.loader.exec_module(module)
    return module


def test_no_function_is_over_the_limit_without_a_reason():
    counter = _counter()
    assert counter.LIMIT == 80
    assert counter.too_long(ROOT / "src") == []


def _function(name: str, code_lines: int, before: str = "", on_def: str = "") -> str:
    body = "".join(f"    x{k} = {k}  # a comment does not count\n\n" for k in range(code_lines - 1))
    return f'{before}def {name}():{on_def}\n    """Doc.\n\n    More doc.\n    """\n{body}'


def test_the_count_and_the_reason(tmp_path):
    """81 code lines (the def and 80 assignments) is too long; 80 is not; a reason on
    the def line, or on the line before (before a decorator), lets it through."""
    counter = _counter()
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "a.py").write_text(
        _function("fits", 80)
        + _function("over", 81)
        + _function("said_on_def", 81, on_def="  # long: a table of cases")
        + _function("said_before", 81, before="# long: one state machine\n@staticmethod\n")
        + _function("not_a_reason", 81, before="# longer than it should be\n")
    )
    assert dict((name, n) for n, name in counter.function_lengths(pkg))["a.py:fits"] == 80
    found = counter.too_long(pkg)
    assert [line.split()[1:] for line in found] == [
        ["over", "(81", "code", "lines)"],
        ["not_a_reason", "(81", "code", "lines)"],
    ]
    assert found[0].startswith("a.py:") and found[0].split()[0].split(":")[1].isdigit()
