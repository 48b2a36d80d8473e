"""docs/architecture.md's module table is the package's layout (issue 13)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from gridform.execution.ros import ros_available

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "gridform"
#: modules that import only with the extra gridform[ros] (their classes derive from rclpy's)
NEEDS_ROS = {"execution._ros_nodes"}


def _modules(items: list[str]) -> list[str]:
    """Dotted module names of a row's first column (``pkg/`` then its ``x.py``)."""
    out: list[str] = []
    package = None
    for item in items:
        if item.endswith("/"):
            package = item[:-1]
            out.append(package)
        elif item.endswith(".py") and "/" in item:
            out.append(item.removesuffix(".py").replace("/", "."))
        elif item.endswith(".py"):
            out.append(f"{package}.{item[:-3]}" if package else item[:-3])
    return out


def _table() -> list[tuple[list[str], list[str]]]:
    """(modules, public names) of each row of the layout table."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    rows = []
    for line in text.split("## Conventions")[0].splitlines():
        if line.startswith("| `"):
            module, _, names = (cell.strip() for cell in line.strip("|").split("|"))
            items = re.findall(r"`([^`]+)`", module)
            rows.append((_modules(items), re.findall(r"`([^`(]+)`", names)))
    return rows


def test_every_module_is_in_the_table():
    listed = {m.split(".")[0] for modules, _ in _table() for m in modules}
    here = {p.stem for p in PACKAGE.glob("*.py") if p.stem not in ("__init__", "__main__")}
    here |= {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert sorted(here - listed) == [], "modules missing from docs/architecture.md"
    assert sorted(listed - here) == [], "docs/architecture.md names modules that do not exist"


@pytest.mark.parametrize("row", range(len(_table())))
def test_the_names_of_a_row_exist(row):
    modules, names = _table()[row]
    found = [importlib.import_module(f"gridform.{m}") for m in modules]
    for m in modules:  # and the modules of a sub-package
        folder = PACKAGE / m.replace(".", "/")
        if folder.is_dir():
            found += [
                importlib.import_module(f"gridform.{m}.{p.stem}")
                for p in folder.glob("*.py")
                if f"{m}.{p.stem}" not in NEEDS_ROS or ros_available() is None
            ]
    for name in names:
        if name != "...":
            attr = name.split(".")[-1]
            assert any(hasattr(mod, attr) for mod in found), f"{name} not in {modules}"
