"""Re-formations in the world simulation: ``method="pipeline"`` against ``"auto"``.

Runs the built-in scenarios (``gridform demo NAME``) with the controller's two
methods and reports obstacle steps, agent moves, the steps the re-formations take
(the sum and the largest of the per-step transition makespans) and the planning
time. Writes the section ``reform`` of ``--write``.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import add_run_arguments, emit, md_table, start_run


def main() -> None:
    from gridform.world import BUILTIN_SCENARIOS, builtin_scenario, run_scenario

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", nargs="+", default=list(BUILTIN_SCENARIOS))
    add_run_arguments(p)
    args = p.parse_args()
    header = start_run(args.warm_up)
    t_all = time.perf_counter()
    rows = []
    for name in args.scenarios:
        sc = builtin_scenario(name)
        for method in ("pipeline", "auto"):
            t0 = time.perf_counter()
            run = run_scenario(replace(sc, method=method))
            wall = time.perf_counter() - t0
            m = run.metrics
            spans = [s.makespan for s in m.per_step if s.makespan]
            rows.append([name, method, run.status, m.steps, m.agent_moves,
                         len(spans), sum(spans), max(spans, default=0),
                         f"{m['planning_time']:.2f}", f"{wall:.2f}"])  # fmt: skip
    md = "\n".join([
        "### Re-formations in the world runs (`bench_reform.py`)", "",
        *header.lines(time.perf_counter() - t_all), "",
        md_table(["scenario", "method", "status", "obstacle steps", "agent moves",
                  "re-formations", "their steps (sum)", "longest", "planning s", "wall s"],
                 rows),
    ])  # fmt: skip
    emit(md, args.write, "reform")


if __name__ == "__main__":
    main()
