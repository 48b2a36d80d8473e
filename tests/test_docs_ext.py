"""The documentation site's own Sphinx extensions (``docs/_ext``).

They need Sphinx (the ``docs`` extra, installed by ``make docs``); without it these
tests are skipped. ``make docs`` itself is their end-to-end test.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

pytest.importorskip("sphinx", reason="the docs extra (make docs) installs Sphinx")
from docutils import nodes
from docutils.core import publish_doctree
from sphinx import addnodes

EXT = Path(__file__).resolve().parents[1] / "docs" / "_ext"


def _load(name: str) -> ModuleType:
    sys.path.insert(0, str(EXT))
    try:
        spec = importlib.util.spec_from_file_location(name, EXT / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(EXT))


def test_offline_check_finds_remote_scripts_styles_and_css_urls(tmp_path: Path) -> None:
    remote_assets = _load("offline_check").remote_assets
    (tmp_path / "a.html").write_text(
        '<a href="https://example.org/">a link is fine</a>\n'
        '<script src="_static/local.js"></script>\n'
        '<script src="https://cdn.example.org/x.js"></script>\n'
        '<link rel="stylesheet" href="//fonts.example.org/f.css">\n'
    )
    (tmp_path / "s.css").write_text("@font-face { src: url('https://fonts.example.org/f.woff2'); }")
    found = sorted(url for _, url in remote_assets(tmp_path))
    assert found == [
        "//fonts.example.org/f.css",
        "https://cdn.example.org/x.js",
        "https://fonts.example.org/f.woff2",
    ]


def test_paper_symbols_become_glossary_references() -> None:
    link_symbols = _load("paper_symbols").link_symbols
    doctree = publish_doctree("The matrix Fv and ``Sd``; O(l+1) and F_e, but not Fvx or ``x``.\n")
    assert link_symbols(doctree) == 4
    refs = list(doctree.findall(addnodes.pending_xref))
    assert [(r["reftype"], r["reftarget"]) for r in refs] == [
        ("term", "Fv"),
        ("term", "Sd"),
        ("term", "O(l)"),
        ("term", "F_e"),
    ]
    assert "Fvx" in doctree.astext()
    assert not any(isinstance(r.parent, nodes.literal) for r in refs)


def test_every_public_module_gets_a_page(tmp_path: Path) -> None:
    pages = _load("api_pages").write_pages(tmp_path)
    assert {"index_gridform", "io", "viz", "world", "des", "optimal", "execution"} <= set(pages)
    io_page = (tmp_path / "io.rst").read_text()
    assert "   load_instance" in io_page and "gridform.io.movingai" in io_page
    index = (tmp_path / "index.rst").read_text()
    assert all(f"   {page}\n" in index for page in pages)
