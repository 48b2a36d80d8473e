"""Sphinx configuration of the gridform documentation site (``make docs``).

Everything the pages need is built into ``docs/_build/html``: no intersphinx
inventories, no CDN fonts or scripts (``docs/_ext/offline_check.py`` fails the
build if a page links a remote script or stylesheet). Warnings are errors
(``make docs`` runs ``sphinx-build -W``).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
REPO = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))

from api_names import dataclass_names  # noqa: E402

import gridform  # noqa: E402

project = "gridform"
author = "gridform developers"
copyright = "2026, gridform developers"
release = version = gridform.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "api_pages",
    "api_aliases",
    "paper_symbols",
    "offline_check",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = [
    "_build",
    "README.md",
    "**/GALLERY_HEADER.rst",
    "auto_examples/*.ipynb",
    "auto_tutorials/*.ipynb",
    "**/*.py",
    "**/*.zip",
    "**/*.codeobj.json",
    "**/*.md5",
]
templates_path = ["_templates"]
# every cross-reference must resolve (api_aliases resolves gridform's other names);
# objects of other packages have no pages here (no intersphinx, no network)
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|scipy|matplotlib|os|argparse|dataclasses|concurrent|tomllib)(\..*)?"),
]

# --- API reference -----------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"  # numpydoc's sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
# an undocumented (PR01) or unknown (PR02) parameter fails the build; frozen result
# dataclasses document their fields under "Attributes" (tests/test_docstrings.py
# checks those), so their constructors are left out of PR01 here
numpydoc_validation_checks = {"PR01", "PR02"}
numpydoc_validation_exclude = {"^" + re.escape(name) + "$" for name in dataclass_names()}

# --- Markdown pages (docs/*.md are the site's pages as they are) --------------------
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence"]

# --- Tutorials and gallery, executed at build time --------------------------------
sphinx_gallery_conf = {
    "examples_dirs": [str(DOCS / "tutorials"), str(REPO / "examples")],
    "gallery_dirs": ["auto_tutorials", "auto_examples"],
    "filename_pattern": r"/(plot_|world_tour)",
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "only_warn_on_example_error": False,
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "reference_url": {},
    "backreferences_dir": None,
    "plot_gallery": "True",
    "write_computation_times": False,
}
os.environ.setdefault("MPLBACKEND", "Agg")

# --- HTML --------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"gridform {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 8,
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_static_path: list[str] = []
html_show_sourcelink = False
