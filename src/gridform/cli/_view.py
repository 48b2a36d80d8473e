"""``gridform view FILE``: write the interactive viewer page of a gridform file.

Design. The page (:func:`gridform.viz.viewer.write_viewer`) is one self-contained
HTML file -- data embedded, nothing fetched from the network -- for a plan, run,
instance or execution file. It is written next to ``FILE`` (``FILE`` with the
suffix ``.html``) unless ``--out`` says where; an existing page is kept unless
``--force``. ``--open`` opens it in the default browser. Exit 0, or 2 on bad input
(an unreadable or unknown file, an existing page).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .._decode import check_input_file
from ..exceptions import FileFormatError
from ..io.outputs import check_outputs
from ..viz.viewer import write_viewer
from ._exit import EXIT_OK

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``view`` subcommand to ``subparsers``."""
    p = subparsers.add_parser(
        "view",
        help="write an interactive HTML viewer of a plan, run, instance or execution file",
        description=(
            "Write one self-contained HTML page (no server, nothing fetched from the "
            "network) that plays the file: timeline, play/pause, zoom and pan, hover an "
            "agent for its cell, target and remaining path. Open it with #frame=K to start "
            "at frame K. Exit 0, or 2 on bad input."
        ),
    )
    p.add_argument("file", metavar="FILE", help="a gridform plan, run, instance or execution")
    p.add_argument("--out", metavar="PAGE.html", default=None, help="the page (FILE.html)")
    p.add_argument("--open", action="store_true", help="open the page in a browser")
    p.add_argument("--force", action="store_true", help="overwrite an existing page")
    p.set_defaults(func=run_view)


def run_view(args: argparse.Namespace) -> int:

    path = check_input_file(args.file)
    out = Path(args.out) if args.out else path.with_suffix(".html")
    if out.resolve() == path.resolve():
        raise FileFormatError(f"--out {str(out)!r} is the input file itself")
    check_outputs([("--out", out, (".html", ".htm"))], inputs=[path], force=args.force)
    page = write_viewer(path, out, overwrite=args.force)
    print(f"wrote {page.path} ({len(page.html) / 1e3:.0f} kB)")
    if args.open:
        import webbrowser  # here: it imports subprocess and more (~15 ms for every command)

        webbrowser.open(page.path.resolve().as_uri())
    return EXIT_OK
