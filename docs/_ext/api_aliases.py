"""Resolve a reference to a gridform object by any of its public names.

Each object is documented once, at its home (see :mod:`api_names`), but the
docstrings name it as they like: ``gridform.transition.plan_transition``,
``plan_transition`` inside its module, ``~.precedence.plan_precedence``. When
Sphinx cannot resolve such a ``py`` reference, this handler imports the name (in
the reference's module and class context, then under ``gridform``), finds the
object's home and resolves the reference there. A name that does not import stays
broken, so ``nitpicky`` reports it and ``-W`` fails the build.

Objects outside gridform (numpy, scipy, the standard library) have no pages here
(no intersphinx: the build needs no network); ``conf.py`` lists them in
``nitpick_ignore_regex``, and they are shown as code.
"""

from __future__ import annotations

import importlib
from functools import cache
from typing import Any

from api_names import homes

__all__ = ["home_of", "setup"]


@cache
def _home_ids() -> dict[int, str]:
    home, _ = homes()
    out = {}
    for modname, names in home.items():
        mod = importlib.import_module(modname)
        for name in names:
            out[id(getattr(mod, name))] = f"{modname}.{name}"
    return out


def _import(dotted: str) -> Any:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def home_of(dotted: str) -> str | None:
    """The documented name of the gridform object ``dotted`` names, or None."""
    if not dotted.startswith("gridform"):
        return None
    ids = _home_ids()
    obj = _import(dotted)
    if obj is None:
        return None
    if id(obj) in ids and not isinstance(obj, (int, float, str, tuple)):
        return ids[id(obj)]
    parent, _, last = dotted.rpartition(".")
    owner = _import(parent)
    if owner is not None and id(owner) in ids:
        return f"{ids[id(owner)]}.{last}"
    home, _ = homes()
    if parent in home and last in home[parent]:
        return dotted
    return None


def _source_module(docname: str) -> str | None:
    """The module that defines the object of a generated API page, if any."""
    if not docname.startswith("api/generated/"):
        return None
    obj = _import(docname.rsplit("/", 1)[1])
    return getattr(obj, "__module__", None) if obj is not None else None


def _candidates(target: str, module: str | None, klass: str | None, doc: str) -> list[str]:
    target = target.lstrip(".~")
    out = []
    source = _source_module(doc)
    if source:
        out += [f"{source}.{target}", f"{source.rsplit('.', 1)[0]}.{target}"]
    if module and klass:
        out.append(f"{module}.{klass}.{target}")
    if module:
        out.append(f"{module}.{target}")
        package = module.rsplit(".", 1)[0]
        out.append(f"{package}.{target}")
    out += [target, f"gridform.{target}"]
    return out


def _missing_reference(app: Any, env: Any, node: Any, contnode: Any) -> Any:
    if node.get("refdomain") != "py":
        return None
    for dotted in _candidates(
        node["reftarget"], node.get("py:module"), node.get("py:class"), node["refdoc"]
    ):
        found = home_of(dotted)
        if found is not None and found != node["reftarget"]:
            domain = env.get_domain("py")
            ref = domain.resolve_xref(
                env, node["refdoc"], app.builder, "obj", found, node, contnode
            )
            if ref is not None:
                return ref
    return None


def setup(app: Any) -> dict[str, Any]:
    app.connect("missing-reference", _missing_reference)
    return {"parallel_read_safe": True}
