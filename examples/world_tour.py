"""
A tour of the built-in worlds
=============================

Run the built-in world scenarios and print a table of their metrics::

    python examples/world_tour.py                 # all four
    python examples/world_tour.py corridor pillars

Every run is checked by the independent validator before its row is printed.
"""

from __future__ import annotations

import sys
import time

from gridform.validator import validate_run
from gridform.world import BUILTIN_SCENARIOS, builtin_scenario, run_scenario

COLUMNS = (
    ("scenario", 10), ("N", 3), ("status", 7), ("route", 6), ("steps", 6), ("moves", 6),
    ("holds", 6), ("forced", 7), ("max off", 8), ("min sep", 8), ("valid", 6), ("time s", 7),
)  # fmt: skip


def tour(names: list[str]) -> list[dict[str, object]]:
    """Run the named built-ins; one row of metrics each."""
    rows = []
    for name in names:
        t0 = time.perf_counter()
        sc = builtin_scenario(name)
        run = run_scenario(sc)
        m = run.metrics
        rows.append(
            {
                "scenario": name,
                "N": sc.n_agents,
                "status": run.status,
                "route": m.route_length,
                "steps": m.steps,
                "moves": m.agent_moves,
                "holds": m.holds,
                "forced": m.forced_moves,
                "max off": m.max_off_desired,
                "min sep": f"{m.min_separation:.2f}",
                "valid": "yes" if not validate_run(run.to_dict()) else "NO",
                "time s": f"{time.perf_counter() - t0:.2f}",
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    names = list(argv if argv is not None else sys.argv[1:]) or list(BUILTIN_SCENARIOS)
    rows = tour(names)
    print(" ".join(f"{title:>{w}}" for title, w in COLUMNS))
    for row in rows:
        print(" ".join(f"{row[title]!s:>{w}}" for title, w in COLUMNS))
    return 0 if all(r["valid"] == "yes" and r["status"] == "goal" for r in rows) else 1


if __name__ == "__main__":
    # exit only on failure: the documentation build runs this file as __main__ too,
    # and a SystemExit(0) would end the build
    status = main([] if "sphinx_gallery" in sys.modules else None)
    if status:
        sys.exit(status)
