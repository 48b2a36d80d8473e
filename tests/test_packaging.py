"""What a user installs: the package data, the version, the licence.

The suite runs these tests from the source tree. ``make test-wheel`` runs them
again from a folder outside the repository against the wheel installed in a
clean venv (``GRIDFORM_TEST_INSTALLED=1``): then ``gridform`` must come from
that venv's site-packages, and every data file of ``src/gridform`` must be in
it, so a file that ``[tool.setuptools.package-data]`` misses fails here.
"""

from __future__ import annotations

import fnmatch
import importlib.metadata
import os
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

import gridform
from gridform.viz.viewer import viewer_html
from gridform.world import BUILTIN_SCENARIOS, builtin_scenario, builtin_scenario_path

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[1]
SOURCE = REPO / "src" / "gridform"
INSTALLED = os.environ.get("GRIDFORM_TEST_INSTALLED") == "1"
PACKAGE = Path(gridform.__file__).resolve().parent


def _data_files(root: Path) -> set[str]:
    """The files of a package folder that are not Python code, as relative paths."""
    return {
        p.relative_to(root).as_posix()
        for p in root.rglob("*")
        if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts
    }


def _pyproject() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def test_the_package_under_test_is_the_installed_one() -> None:
    if not INSTALLED:
        pytest.skip("only under make test-wheel (GRIDFORM_TEST_INSTALLED=1)")
    assert "site-packages" in PACKAGE.parts
    assert not PACKAGE.is_relative_to(REPO), PACKAGE


def test_every_data_file_of_the_source_is_declared() -> None:
    globs = _pyproject()["tool"]["setuptools"]["package-data"]["gridform"]
    files = _data_files(SOURCE)
    undeclared = sorted(f for f in files if not any(fnmatch.fnmatch(f, g) for g in globs))
    assert not undeclared, f"add to [tool.setuptools.package-data]: {undeclared}"
    unused = [g for g in globs if not any(fnmatch.fnmatch(f, g) for f in files)]
    assert not unused, f"package-data globs that match no file: {unused}"


def test_the_installed_package_has_every_data_file_of_the_source() -> None:
    if not INSTALLED:
        pytest.skip("from the source tree the package is the source")
    missing = sorted(_data_files(SOURCE) - _data_files(PACKAGE))
    assert not missing, f"not in the installed package: {missing}"


def test_py_typed_marks_the_package_as_typed() -> None:
    assert (resources.files("gridform") / "py.typed").is_file()


@pytest.mark.parametrize("name", BUILTIN_SCENARIOS)
def test_each_builtin_scenario_loads_from_the_package(name: str) -> None:
    path = Path(builtin_scenario_path(name))
    assert path.is_file() and path.is_relative_to(PACKAGE / "world" / "data")
    sc = builtin_scenario(name)  # with the bundled map it names, if any
    assert sc.name == name and sc.world.shape[0] > 0 and not sc.world[sc.start]


def test_the_viewer_template_is_in_the_package() -> None:
    page = viewer_html(
        {
            "format": "gridform/instance@1",
            "grid": {"rows": 2, "cols": 2},
            "start": [[0, 0]],
            "target": [[1, 1]],
        }
    )
    assert page.startswith("<!DOCTYPE html>") and "__GRIDFORM_DATA__" not in page
    assert '"kind":"instance"' in page


def test_the_version_has_one_source() -> None:
    """pyproject reads the version from ``gridform.__version__``; the metadata agrees."""
    project = _pyproject()["project"]
    assert "version" not in project and "version" in project["dynamic"]
    attr = _pyproject()["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    assert attr == "gridform.__version__"
    assert importlib.metadata.version("gridform") == gridform.__version__


def test_version_flag_prints_the_version() -> None:
    script = Path(sys.executable).parent / "gridform"
    command = [str(script)] if script.exists() else [shutil.which("gridform") or "gridform"]
    out = subprocess.run([*command, "--version"], capture_output=True, text=True, timeout=60)
    assert (out.returncode, out.stdout, out.stderr) == (0, f"gridform {gridform.__version__}\n", "")


def test_the_licence_is_in_the_metadata() -> None:
    licence = (REPO / "LICENSE").read_text(encoding="utf-8")
    assert licence.startswith("MIT License") and "gridform developers" in licence
    assert importlib.metadata.metadata("gridform")["License-Expression"] == "MIT"
    if INSTALLED:  # the wheel carries the file itself
        files = importlib.metadata.distribution("gridform").files or []
        (shipped,) = [f for f in files if f.name == "LICENSE"]
        assert shipped.read_text() == licence
