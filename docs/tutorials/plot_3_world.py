"""
3. A group through a world
==========================

A formation grid travels along a route through a world map; walls and moving
obstacles sweep through the grid, and the controller of tutorial 2 keeps the
group in formation. This tutorial reads a scenario file, simulates it, checks and
saves the run file, draws it, and then does the same on a map in the MovingAI
format.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from PIL import Image

from gridform.grid import named_formation
from gridform.io import load_run
from gridform.validator import validate_run
from gridform.viz import animate_run, plot_formation_error, plot_run_summary, render_frame
from gridform.world import (
    MovingObstacle,
    builtin_scenario,
    builtin_scenario_path,
    load_scenario,
    load_world,
    run_scenario,
    save_run,
    simulate,
)


def repo_root() -> Path:
    """The gridform checkout this script runs in (the build runs it in docs/tutorials)."""
    for folder in (Path.cwd(), *Path.cwd().parents):
        if (folder / "examples" / "two_gates.toml").exists():
            return folder
    raise FileNotFoundError("run this script from inside the gridform repository")


# %%
# A scenario file
# ---------------
# ``examples/two_gates.toml`` describes the world (ASCII art here; a MovingAI
# ``.map``, an image or a ``.npy`` file also work), the formation, start and
# goal, and a moving obstacle (the file format is in :doc:`../formats`):

path = repo_root() / "examples" / "two_gates.toml"
print(path.read_text().split("[world]")[0])
scenario = load_scenario(path)
print(scenario.name, "|", scenario.description, "|", scenario.n_agents, "agents")

# %%
# Simulate it
# -----------

run = run_scenario(scenario)
m = run.metrics
print(f"status {run.status}: {m.steps} obstacle steps, route {m.route_length} cells,")
print(f"{m.agent_moves} agent moves, {m.holds} holds, max off desired {m.max_off_desired}")

# %%
# The run file
# ------------
# ``run.to_dict()`` is the ``gridform/run@1`` file; the independent validator
# checks it as it would check a file from anywhere else:

out = Path(tempfile.mkdtemp())
run_file = save_run(run, out / "run.json")
print(run_file.name, f"{run_file.stat().st_size // 1024} KiB")
print("violations:", validate_run(load_run(run_file)))

# %%
# Pictures: the whole run, and the formation error over time.

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
plot_run_summary(run, ax=ax1, legend=False)
plot_formation_error(run, ax=ax2)
fig.tight_layout()

# %%
# The animation
# -------------
# :func:`gridform.viz.animate_run` writes a GIF (or an MP4 with the ``video``
# extra), one picture per frame; :func:`gridform.viz.render_frame` is one of those
# pictures, as an RGB array. Four of them:

gif = animate_run(run, out / "run.gif")
with Image.open(gif) as im:
    print(gif.name, im.n_frames, "frames")
picks = np.linspace(0, len(run.frames) - 1, 4).astype(int)
fig, axes = plt.subplots(1, 4, figsize=(12, 3.2))
for ax, k in zip(axes, picks):
    ax.imshow(render_frame(run, int(k), window=15))
    ax.set_title(f"frame {k}")
    ax.axis("off")

# %%
# A MovingAI map
# --------------
# :func:`gridform.world.load_world` reads MovingAI ``.map`` files (``@ O T``
# blocked, ``x`` = column, ``y`` = row). gridform ships ``random-32-32-10`` for the
# built-in ``pillars`` scenario; the benchmark maps are read the same way. Here a
# wedge of seven agents crosses it, from the ``pillars`` start to its goal, while a
# cart drives along row 16:

pillars = Path(builtin_scenario_path("pillars")).with_name("random-32-32-10.map")
world = load_world(pillars)
print(pillars.name, world.shape, f"{world.mean():.0%} blocked")
cart = MovingObstacle.from_velocity((16, 0), (0, 1), footprint=[[0, 0], [0, 1]])
start, goal = builtin_scenario("pillars").start, builtin_scenario("pillars").goal  # room there
print("start", start, "goal", goal)
run2 = simulate(world, named_formation("wedge", 7), start, goal, moving_obstacles=[cart],
                name="pillars-wedge")  # fmt: skip
print(run2.status, run2.metrics.steps, "steps; violations:", validate_run(run2.to_dict()))
ax = plot_run_summary(run2)
