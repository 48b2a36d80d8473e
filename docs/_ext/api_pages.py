"""Write the API reference pages (``docs/api/*.rst``) from :mod:`api_names`.

One page per public top-level module or sub-package; a sub-package's page has a
section per sub-module. Each object is listed once, at its home, and the names a
module re-exports link there. The pages are generated on every build, so the
reference cannot fall behind ``__all__``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from api_names import homes

__all__ = ["setup", "write_pages"]

_INTRO = """API reference
=============

Every public name of :mod:`gridform` and of its public modules and sub-packages,
generated from the numpydoc docstrings. The paper's symbols (Fv, Sv, Fr, Sr, Fd,
Sd, u_d, O(l), F_e) link to :ref:`the matrix model <matrix-model>`.

.. toctree::
   :maxdepth: 1

"""


def _section(modname: str, names: list[str], also: list[str], level: str) -> str:
    title = f"``{modname}``"
    lines = [title, level * len(title), "", f".. automodule:: {modname}", "   :no-members:", ""]
    if names:
        lines += [f".. currentmodule:: {modname}", "", ".. autosummary::"]
        lines += ["   :toctree: generated/", "   :nosignatures:", ""]
        lines += [f"   {name}" for name in names] + [""]
    if also:
        refs = ", ".join(f":py:obj:`{q}`" for q in also)
        lines += [f"Also exported by ``{modname}``: {refs}.", ""]
    return "\n".join(lines)


def write_pages(out: Path) -> list[str]:
    """Write one ``.rst`` page per top-level public module into *out*; return their names."""
    home, also = homes()
    out.mkdir(parents=True, exist_ok=True)
    tops = [m for m in home if m.count(".") <= 1]
    pages = []
    for top in tops:
        subs = [m for m in home if m.startswith(top + ".")] if top != "gridform" else []
        text = _section(top, home[top], also[top], "=")
        for sub in subs:
            text += "\n" + _section(sub, home[sub], also[sub], "-")
        page = "index_gridform" if top == "gridform" else top.split(".", 1)[1]
        target = out / f"{page}.rst"
        if not target.exists() or target.read_text() != text:
            target.write_text(text)
        pages.append(page)
    index = _INTRO + "".join(f"   {p}\n" for p in pages)
    if not (out / "index.rst").exists() or (out / "index.rst").read_text() != index:
        (out / "index.rst").write_text(index)
    return pages


def _generate(app: Any, config: Any) -> None:
    write_pages(Path(app.srcdir) / "api")


def setup(app: Any) -> dict[str, Any]:
    app.connect("config-inited", _generate)  # before Sphinx lists the sources
    return {"parallel_read_safe": True}
