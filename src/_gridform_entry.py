"""The ``gridform`` console script: Ctrl-C is one line and exit 130 from the start.

Design. :func:`gridform.cli.main` turns a :class:`KeyboardInterrupt` into one line
and exit 130, but only once ``import gridform`` (numpy and the package, about
0.3 s) has finished; a Ctrl-C during that import used to end in a traceback. This
module lives outside the ``gridform`` package, so importing it runs none of the
package's code (``gridform/__init__.py`` runs for any ``gridform.x``), and it
catches the interrupt around the import and the whole command.

An interrupt inside a C extension's import does not always arrive as a
``KeyboardInterrupt``: numpy turns it into an :class:`ImportError` (its
``PyCapsule_Import`` of ``datetime`` fails). So while the package is imported,
SIGINT goes to a handler that notes it before raising ``KeyboardInterrupt``, and
any error of an interrupted import counts as the interrupt. A SIGINT that the
process inherited as ignored stays ignored. Only the interpreter's own start-up
(its first few tens of milliseconds, before any module of ours is imported) is out
of reach. ``python -m gridform`` runs :mod:`gridform.__main__`, which imports the
package before it can catch anything.
"""

from __future__ import annotations

import signal
import sys
from types import FrameType

__all__ = ["EXIT_INTERRUPTED", "main"]

#: the exit code of an interrupted command; a copy of gridform.cli.EXIT_INTERRUPTED
#: on purpose (importing it would import the package), and a test keeps them equal
EXIT_INTERRUPTED = 130


class _Noted:
    """A SIGINT handler that records the interrupt, then raises ``KeyboardInterrupt``."""

    def __init__(self) -> None:
        self.seen = False

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        self.seen = True
        raise KeyboardInterrupt


def main() -> int:
    """Run ``gridform.cli.entry`` (``main`` on ``sys.argv[1:]``, then a frozen heap for a
    short exit); Ctrl-C at any point is exit 130.

    Returns
    -------
    int
        The command's exit code; :data:`EXIT_INTERRUPTED` after a Ctrl-C (the line
        ``gridform: error: interrupted`` on stderr when the command had not started).
    """
    noted = _Noted()
    ours = signal.getsignal(signal.SIGINT) is signal.default_int_handler
    try:
        try:
            if ours:
                signal.signal(signal.SIGINT, noted)
            # here, not above: an interrupt during the package's import must be caught
            from gridform.cli import entry as cli_main
        except Exception:
            if noted.seen:  # e.g. numpy's ImportError for an interrupted import
                raise KeyboardInterrupt from None
            raise
        finally:
            if ours:
                signal.signal(signal.SIGINT, signal.default_int_handler)
        return cli_main()
    except KeyboardInterrupt:
        sys.stderr.write("gridform: error: interrupted\n")
        return EXIT_INTERRUPTED
