"""The public API of gridform, as the documentation and tests/test_docstrings.py see it.

The public API is every name in ``__all__`` of :mod:`gridform` and of each module
whose dotted name has no part starting with ``_``. An object exported by several
modules is documented once, at its *home*: the first module that exports it, in the
order :mod:`gridform`, then the modules alphabetically with each package before its
sub-modules (so ``gridform.DESModel`` rather than ``gridform.des.model.DESModel``).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
from collections.abc import Iterator
from types import ModuleType
from typing import Any

__all__ = ["dataclass_names", "documented_callables", "homes", "public_modules"]


def public_modules() -> list[ModuleType]:
    """gridform and its public modules, packages before their sub-modules."""
    import gridform

    mods = [gridform]
    for info in pkgutil.walk_packages(gridform.__path__, "gridform."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            mods.append(importlib.import_module(info.name))
    return mods


def _key(name: str, obj: Any) -> tuple[Any, ...]:
    if inspect.isfunction(obj) or inspect.isclass(obj) or inspect.ismodule(obj):
        return ("obj", id(obj))
    return ("data", name, repr(obj))


def homes() -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    """``(home, also)``: per module, the names documented there and the full names of
    the objects it also exports that are documented elsewhere."""
    home: dict[str, list[str]] = {}
    also: dict[str, list[str]] = {}
    seen: dict[tuple[Any, ...], str] = {}
    for mod in public_modules():
        home[mod.__name__], also[mod.__name__] = [], []
        for name in mod.__all__:
            key = _key(name, getattr(mod, name))
            if key in seen:
                also[mod.__name__].append(f"{seen[key]}.{name}")
            else:
                seen[key] = mod.__name__
                home[mod.__name__].append(name)
    return home, also


def _objects() -> Iterator[tuple[str, Any]]:
    home, _ = homes()
    for modname, names in home.items():
        mod = importlib.import_module(modname)
        for name in names:
            yield f"{modname}.{name}", getattr(mod, name)


def dataclass_names() -> list[str]:
    """Full names of the public dataclasses (their fields are their Attributes)."""
    return [q for q, obj in _objects() if inspect.isclass(obj) and dataclasses.is_dataclass(obj)]


def documented_callables() -> list[tuple[str, Any]]:
    """Every public function and class at its home, and each class's public methods
    (class and static methods included)."""
    out = []
    for qual, obj in _objects():
        if not (inspect.isfunction(obj) or inspect.isclass(obj)):
            continue
        out.append((qual, obj))
        if inspect.isclass(obj):
            for attr, value in vars(obj).items():
                if isinstance(value, (classmethod, staticmethod)):
                    value = value.__func__
                if not attr.startswith("_") and inspect.isfunction(value):
                    out.append((f"{qual}.{attr}", value))
    return out
