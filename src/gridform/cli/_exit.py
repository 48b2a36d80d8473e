"""The command line's exit codes, defined here once (and printed by ``gridform --help``).

Every subcommand module returns these names, never a bare number; ``README.md`` and
``docs/formats.md`` quote them and ``tests/test_cli_exit.py`` checks that they agree.
This module imports nothing, so any subcommand module can import it.

Examples
--------
>>> EXIT_OK, EXIT_BAD_INPUT, EXIT_INTERRUPTED
(0, 2, 130)
"""

from __future__ import annotations

__all__ = [
    "EPILOG",
    "EXIT_BAD_INPUT",
    "EXIT_DEADLOCK",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_OK",
    "EXIT_TIME_LIMIT",
    "MEANINGS",
]

#: success
EXIT_OK = 0
#: violations found (validate, solve), failures (verify), goal not reached (simulate)
EXIT_INVALID = 1
#: bad input, or a job over the memory limit: one line on stderr
EXIT_BAD_INPUT = 2
#: a schedule deadlocked (``--policy paper``)
EXIT_DEADLOCK = 3
#: the time limit ran out before any result
EXIT_TIME_LIMIT = 4
#: interrupted (Ctrl-C)
EXIT_INTERRUPTED = 130

#: each code and what it means, in the order ``gridform --help`` lists them
MEANINGS = (
    (EXIT_OK, "success"),
    (
        EXIT_INVALID,
        "violations found (validate, solve), failures (verify), goal not reached (simulate)",
    ),
    (
        EXIT_BAD_INPUT,
        "bad input, or a job over the memory limit (--max-memory): one line on stderr",
    ),
    (EXIT_DEADLOCK, "a schedule deadlocked (--policy paper)"),
    (EXIT_TIME_LIMIT, "the time limit (--time-limit) ran out before any result"),
    (EXIT_INTERRUPTED, "interrupted (Ctrl-C)"),
)

EPILOG = "exit codes:\n" + "".join(f"  {code:<4} {text}\n" for code, text in MEANINGS)
