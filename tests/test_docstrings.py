"""Every public function, class and method documents each of its parameters (numpydoc).

The public API is the one the documentation site shows (``docs/_ext/api_names.py``):
every name in ``__all__`` of gridform and of its public modules. A function or
method documents its parameters in a ``Parameters`` section, and documents no
parameter it does not have; a dataclass documents each public field under
``Parameters`` or ``Attributes``. ``make docs`` checks the same for functions with
numpydoc's validation (PR01, PR02) and fails on a missing one.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import inspect
from pathlib import Path
from typing import Any

import pytest

numpydoc_docscrape = pytest.importorskip(
    "numpydoc.docscrape", reason="numpydoc (the test extra) parses the docstrings"
)

_SPEC = importlib.util.spec_from_file_location(
    "api_names", Path(__file__).resolve().parents[1] / "docs" / "_ext" / "api_names.py"
)
assert _SPEC is not None and _SPEC.loader is not None
api_names = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(api_names)


def _documented(doc: str, *sections: str) -> set[str]:
    parsed = numpydoc_docscrape.NumpyDocString(doc)
    names: set[str] = set()
    for section in sections:
        for item in parsed[section]:
            names.update(n.strip() for n in item.name.split(","))
    return {n.lstrip("*") for n in names if n}


def _parameters(obj: Any) -> list[str]:
    sig = inspect.signature(obj)
    return [p for p in sig.parameters if p not in ("self", "cls")]


def undocumented(obj: Any) -> tuple[set[str], set[str]]:
    """``(missing, unknown)``: parameters without a description, descriptions without a
    parameter (``unknown`` is empty for dataclasses, whose Attributes may say more)."""
    doc = inspect.getdoc(obj) or ""
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        fields = {f.name for f in dataclasses.fields(obj) if not f.name.startswith("_")}
        return fields - _documented(doc, "Parameters", "Attributes"), set()
    if inspect.isclass(obj):
        if "__init__" not in {k for c in obj.__mro__[:-1] for k in vars(c)} or issubclass(
            obj, BaseException
        ):
            return set(), set()
        params = set(_parameters(obj))
    else:
        params = set(_parameters(obj))
    documented = _documented(doc, "Parameters", "Other Parameters")
    return params - documented, documented - params


CALLABLES = api_names.documented_callables()


def test_the_public_api_is_found() -> None:
    names = {q for q, _ in CALLABLES}
    assert {"gridform.plan_transition", "gridform.assignment.bfs_assignment"} <= names
    assert "gridform.TransitionPlan.plot" in names
    assert not any(part.startswith("_") for q in names for part in q.split("."))


@pytest.mark.parametrize(("qualname", "obj"), CALLABLES, ids=[q for q, _ in CALLABLES])
def test_every_parameter_is_documented(qualname: str, obj: Any) -> None:
    missing, unknown = undocumented(obj)
    assert not missing, f"{qualname}: parameters not documented: {sorted(missing)}"
    assert not unknown, f"{qualname}: documents parameters it does not have: {sorted(unknown)}"


def _half_documented(a: int, b: int = 0) -> int:
    """Add.

    Parameters
    ----------
    a : int
        First.
    c : int
        Not a parameter.
    """
    return a + b


@dataclasses.dataclass(frozen=True)
class _Record:
    """A record.

    Attributes
    ----------
    x : int
        Documented.
    """

    x: int
    y: int
    _private: int = 0


def test_the_check_catches_a_missing_and_an_unknown_parameter() -> None:
    assert undocumented(_half_documented) == ({"b"}, {"c"})
    assert undocumented(_Record) == ({"y"}, set())
