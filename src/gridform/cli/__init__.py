"""The ``gridform`` command line.

``main(argv=None) -> int`` builds one :mod:`argparse` parser whose subcommands live
in the private modules of this package, one module per subcommand (``_transition``,
``_validate``, ...). Each module defines ``register(subparsers)`` that adds its
parser and sets ``func`` to a function ``(args) -> int``.

Exit codes (:data:`EPILOG`, printed by ``gridform --help``): 0 success; 1 a
validation found violations (or a campaign failures, or a group did not reach its
goal); 2 bad input, including a job over the memory limit (one readable line on
stderr, no traceback); 3 a schedule deadlocked; 4 the time limit ran out before
any result; 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from ..exceptions import GridformError, TimeLimitError
from ..limits import memory_limit, parse_size

__all__ = [
    "EPILOG",
    "EXIT_BAD_INPUT",
    "EXIT_DEADLOCK",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_OK",
    "EXIT_TIME_LIMIT",
    "main",
]

EXIT_OK = 0
EXIT_INVALID = 1
EXIT_BAD_INPUT = 2
EXIT_DEADLOCK = 3
EXIT_TIME_LIMIT = 4
EXIT_INTERRUPTED = 130

EPILOG = """\
exit codes:
  0    success
  1    violations found (validate, solve), failures (verify), goal not reached (simulate)
  2    bad input, or a job over the memory limit (--max-memory): one line on stderr
  3    a schedule deadlocked (--policy paper)
  4    the time limit (--time-limit) ran out before any result
  130  interrupted (Ctrl-C)
"""

#: subcommand modules, in the order their commands appear in ``--help``
_COMMANDS = (
    "_transition",
    "_validate",
    "_verify",
    "_simulate",
    "_solve",
    "_view",
    "_execute",
    "_export",
    "_ros_demo",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``gridform`` argument parser with every subcommand available."""
    parser = _Parser(
        prog="gridform",
        description="Formation control on a discrete grid (transitions, evasion, navigation).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"gridform {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in _COMMANDS:
        try:
            mod = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}":
                continue  # a subcommand module missing from this installation: skip it
            raise
        mod.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments without the program name; None reads ``sys.argv[1:]``.

    Examples
    --------
    >>> main(["transition", "--agents", "3", "--from", "line", "--to", "column", "--quiet"])
    0
    """
    try:
        parser = build_parser()  # imports the subcommands' modules
    except KeyboardInterrupt:
        sys.stderr.write("gridform: error: interrupted\n")
        return EXIT_INTERRUPTED
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        max_memory = getattr(args, "max_memory", None)
        limit = None if max_memory is None else parse_size(max_memory, "--max-memory")
        with memory_limit(limit):
            return int(args.func(args))
    except TimeLimitError as exc:
        return _fail(args, exc, EXIT_TIME_LIMIT)
    except GridformError as exc:
        return _fail(args, exc, EXIT_BAD_INPUT)
    except OSError as exc:
        return _fail(args, exc, EXIT_BAD_INPUT)
    except MemoryError:
        msg = "out of memory; the job is larger than this machine (see --max-memory)"
        return _fail(args, msg, EXIT_BAD_INPUT)
    except KeyboardInterrupt:
        return _fail(args, "interrupted", EXIT_INTERRUPTED)


def _fail(args: argparse.Namespace, exc: BaseException | str, code: int) -> int:
    """Print one line ``gridform COMMAND: error: ...`` on stderr; return ``code``."""
    text = str(exc)
    msg = text.splitlines()[0] if text else type(exc).__name__
    print(f"gridform {args.command}: error: {msg}", file=sys.stderr)
    return code
