"""
Unlabeled MAPF on Berlin_1_256
==============================

500 agents of the MovingAI scenario ``Berlin_1_256-random-1`` on the 256 x 256
city map, planned by :func:`gridform.mapf.solve_unlabeled` under both semantics
and checked by the independent validator; the picture shows the map, the starts,
the goals the agents were assigned and twenty of the paths.

The MovingAI benchmark maps are not part of the repository: they are looked for
in ``shared/benchmarks/movingai`` beside it (``../shared`` from the checkout).
Without them this example is skipped with a note on its page, unless the
environment variable ``GRIDFORM_DOCS_REQUIRE_MAPS=1`` is set (CI sets it), in
which case it fails the build.
"""

import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from gridform.io import load_movingai
from gridform.mapf import solve_unlabeled
from gridform.validator import validate

N = 500


def movingai_folder() -> Path | None:
    """``shared/benchmarks/movingai`` beside the gridform checkout, or None."""
    for folder in (Path.cwd(), *Path.cwd().parents):
        if (folder / "pyproject.toml").exists() and (folder / "src" / "gridform").is_dir():
            found = folder.parent / "shared" / "benchmarks" / "movingai"
            return found if (found / "maps" / "Berlin_1_256.map").exists() else None
    return None


folder = movingai_folder()
if folder is None:
    message = "the MovingAI map Berlin_1_256.map was not found beside the repository"
    if os.environ.get("GRIDFORM_DOCS_REQUIRE_MAPS") == "1":
        raise FileNotFoundError(message + " (GRIDFORM_DOCS_REQUIRE_MAPS=1)")
    print(f"SKIPPED: {message}, so this example did not run.")
    fig, ax = plt.subplots(figsize=(6, 1))
    ax.text(0.5, 0.5, "skipped: " + message, ha="center", va="center")
    ax.axis("off")
else:
    inst = load_movingai(
        folder / "maps" / "Berlin_1_256.map", folder / "scen" / "Berlin_1_256-random-1.scen", N
    )
    blocked, starts, goals = inst.obstacles, inst.start, inst.target
    print(f"Berlin_1_256: {blocked.shape}, {blocked.mean():.0%} blocked, {N} agents")
    for following in (False, True):
        plan = solve_unlabeled(starts, goals, blocked, following=following)
        m = plan.metrics
        print(f"following={following}: {plan.status}, makespan {m.makespan} "
              f"(lower bound {m.lb_makespan}), sum of costs {m.sum_of_costs} "
              f"(bound {m.lb_sum_of_costs}), violations {len(validate(plan))}")  # fmt: skip

    fig, ax = plt.subplots(figsize=(7, 7))
    ax.imshow(blocked, cmap="Greys", interpolation="nearest")
    for n in np.linspace(0, N - 1, 20).astype(int):
        cells = plan.trajectory[:, n]
        ax.plot(cells[:, 1], cells[:, 0], lw=1)
    ax.scatter(starts[:, 1], starts[:, 0], s=4, c="tab:blue", label="starts")
    ax.scatter(plan.assigned[:, 1], plan.assigned[:, 0], s=4, c="tab:red", label="goals")
    ax.set_title(f"Berlin_1_256, {N} agents, following=True: makespan {plan.metrics.makespan}")
    ax.legend(loc="lower right")
    ax.set_axis_off()
