"""Fail the build if a built page needs the network (a remote script, stylesheet or font).

After the HTML is written, every ``.html`` and ``.css`` file under the output folder
is searched for ``<script src=``, ``<link href=`` and CSS ``url(...)`` / ``@import``
that point to ``http(s)://`` or ``//``; each is reported as a warning, so a
``sphinx-build -W`` build fails. Ordinary hyperlinks (``<a href=``) are allowed.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from sphinx.util import logging

__all__ = ["remote_assets", "setup"]

_HTML = re.compile(
    r"<(?:script|link|img|iframe)\b[^>]*?\b(?:src|href)=[\"']((?:https?:)?//[^\"']+)"
)
_CSS = re.compile(r"(?:url\(\s*[\"']?|@import\s+[\"'])((?:https?:)?//[^\"')]+)")
_LOG = logging.getLogger(__name__)


def remote_assets(root: Path) -> list[tuple[Path, str]]:
    """``(file, url)`` for every remote asset a page or stylesheet under *root* loads."""
    found = []
    for path in sorted(root.rglob("*")):
        if path.suffix == ".html":
            found += [(path, url) for url in _HTML.findall(path.read_text(errors="replace"))]
        elif path.suffix == ".css":
            found += [(path, url) for url in _CSS.findall(path.read_text(errors="replace"))]
    return found


def _on_build_finished(app: Any, exc: BaseException | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    for path, url in remote_assets(Path(app.outdir)):
        _LOG.warning("page needs the network: %s loads %s", path.relative_to(app.outdir), url)


def setup(app: Any) -> dict[str, Any]:
    app.connect("build-finished", _on_build_finished)
    return {"parallel_read_safe": True}
