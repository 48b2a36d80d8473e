"""Constants defined once: the exit codes (cli/_exit.py) and the format strings
(gridform/formats.py), and the docs that quote them."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from gridform import formats
from gridform.cli import _exit, main

ROOT = Path(__file__).parents[1]
SRC = ROOT / "src" / "gridform"
CODES = {code for code, _ in _exit.MEANINGS}


def _modules():
    return sorted(SRC.rglob("*.py"))


def test_the_codes_are_the_constants_and_distinct():
    names = [n for n in _exit.__all__ if n.startswith("EXIT_")]
    values = [getattr(_exit, n) for n in names]
    assert len(set(values)) == len(values) == len(_exit.MEANINGS)
    assert set(values) == CODES


def test_the_readme_table_quotes_the_codes():
    text = (ROOT / "README.md").read_text()
    table = text.split("Exit codes (also in `gridform --help`):", 1)[1].split("\n\n", 2)[1]
    rows = re.findall(r"^\| (\d+) \| (.+) \|$", table, flags=re.M)
    assert [int(code) for code, _ in rows] == [code for code, _ in _exit.MEANINGS]


def test_the_help_epilog_lists_every_code(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == _exit.EXIT_OK
    out = capsys.readouterr().out
    listed = [int(c) for c in re.findall(r"^  (\d+) +\S", out.split("exit codes:", 1)[1], re.M)]
    assert listed == [code for code, _ in _exit.MEANINGS]


def test_the_validate_section_of_formats_md_quotes_the_codes():
    text = (ROOT / "docs" / "formats.md").read_text()
    m = re.search(r"Exit codes:\s+(\d+) valid, (\d+) violations found, (\d+) the file", text)
    assert m is not None
    assert tuple(int(g) for g in m.groups()) == (
        _exit.EXIT_OK,
        _exit.EXIT_INVALID,
        _exit.EXIT_BAD_INPUT,
    )


def test_every_exit_code_a_help_text_quotes_is_a_constant():
    """The subcommands' descriptions say 'Exit 0 ..., 2 bad input.': each number is one."""
    quoted = set()
    for path in sorted((SRC / "cli").glob("_*.py")):
        for sentence in re.findall(r"Exit (?:codes: )?(\d[^.]*)\.", path.read_text()):
            quoted |= {int(n) for n in re.findall(r"(?:^|, |or |; )(\d+) ", sentence)}
    assert quoted and quoted <= CODES, quoted - CODES


def test_no_module_defines_or_returns_a_bare_exit_code():
    """The codes are names of cli/_exit.py: no other module assigns EXIT_* or returns an
    integer literal from a subcommand."""
    for path in _modules():
        if path.name == "_exit.py":
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign):
                for t in node.targets:
                    assert not (isinstance(t, ast.Name) and t.id.startswith("EXIT_")), (path, t.id)
            if "cli" in path.parts and isinstance(node, ast.Return):
                v = node.value
                assert not (isinstance(v, ast.Constant) and type(v.value) is int), (
                    path,
                    node.lineno,
                )


def test_every_format_string_is_defined_once_in_formats_py():
    """No module spells a format string as a literal of its own (docstrings aside)."""
    pattern = re.compile(r"gridform/[a-z0-9_]+@\d+")
    strings = {getattr(formats, n) for n in formats.__all__ if n != "PLAN_FORMATS"}
    assert formats.PLAN_FORMATS == (formats.PLAN_V1, formats.PLAN_V2)
    assert len(strings) == len(formats.__all__) - 1
    for path in _modules():
        if path.name == "formats.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                assert not pattern.fullmatch(node.value), (path, node.lineno, node.value)


def test_formats_md_names_only_formats_the_package_has():
    text = (ROOT / "docs" / "formats.md").read_text()
    named = set(re.findall(r"gridform/[a-z0-9_]+@\d+", text))
    strings = {getattr(formats, n) for n in formats.__all__ if n != "PLAN_FORMATS"}
    assert named <= strings, named - strings
