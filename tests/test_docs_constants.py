"""The constants docs/architecture.md quotes are the code's: each `NAME` exists, and
each one quoted with a number, "`AUTO_ROUTED_ARCS` (350,000)" or "`AUTO_MAX_ARCS`
(SAT, 60,000)", has that value in the module that defines it."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "gridform"
DOC = ROOT / "docs" / "architecture.md"

#: upper-case names the document quotes that are not gridform's constants
NOT_OURS = {"TYPE_CHECKING"}

#: a quoted name, then a parenthesis holding a number: "(350,000)", "(1 M)", "(SAT, 60,000)"
QUOTED = re.compile(
    r"`(?P<name>[A-Z][A-Z0-9_]{2,})`\s*\((?:[^()0-9]*,\s*)?"
    r"(?P<number>\d[\d,]*(?:\.\d+)?)\s*(?P<unit>k|M|G|KiB|MiB|GiB)?\)"
)
UNITS = {
    None: 1,
    "k": 10**3,
    "M": 10**6,
    "G": 10**9,
    "KiB": 1 << 10,
    "MiB": 1 << 20,
    "GiB": 1 << 30,
}


def _text() -> str:
    return " ".join(DOC.read_text().split())  # a quote may wrap over two lines


def _definitions() -> dict[str, list[str]]:
    """Every module-level ``NAME = ...`` of the package: name -> the modules defining it."""
    found: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        module = module.removesuffix(".__init__")
        for node in ast.parse(path.read_text()).body:
            targets = (
                node.targets
                if isinstance(node, ast.Assign)
                else [node.target]
                if isinstance(node, ast.AnnAssign)
                else []
            )
            for t in targets:
                if isinstance(t, ast.Name) and t.id.isupper():
                    found.setdefault(t.id, []).append(module)
    return found


def _quoted_with_numbers() -> list[tuple[str, float]]:
    out = []
    for m in QUOTED.finditer(_text()):
        number = float(m["number"].replace(",", "")) * UNITS[m["unit"]]
        out.append((m["name"], number))
    return out


def test_the_pattern_finds_the_quotes():
    """The parser reads the document's forms (a test that the test can see them)."""
    text = "`A_B` (350,000) arcs, `C_D` (SAT, 60,000) / `E_F` (flow, 300,000), `G_H` (1 M)."
    found = [(m["name"], m["number"], m["unit"]) for m in QUOTED.finditer(text)]
    assert found == [
        ("A_B", "350,000", None),
        ("C_D", "60,000", None),
        ("E_F", "300,000", None),
        ("G_H", "1", "M"),
    ]
    assert len(_quoted_with_numbers()) >= 5  # the document does quote some


def test_every_quoted_constant_exists():
    defined = _definitions()
    names = set(re.findall(r"`([A-Z][A-Z0-9_]{2,})`", _text())) - NOT_OURS
    missing = sorted(n for n in names if n not in defined)
    assert missing == [], f"docs/architecture.md quotes constants the code does not have: {missing}"


@pytest.mark.parametrize(("name", "number"), _quoted_with_numbers())
def test_a_quoted_value_is_the_codes(name, number):
    modules = _definitions().get(name, [])
    assert modules, f"docs/architecture.md quotes {name}, which no module defines"
    values = {m: getattr(importlib.import_module(m), name) for m in modules}
    assert all(v == number for v in values.values()), (
        f"docs/architecture.md quotes {name} as {number:g}, the code has {values}"
    )
