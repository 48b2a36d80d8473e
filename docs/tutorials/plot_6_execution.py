"""
6. From plans to robots
=======================

A grid plan says which cell every agent is on at every step; real robots are
late, stall and drive at different speeds. :mod:`gridform.execution` runs a plan's
moves in continuous time under seeded random delays with a discrete-event
supervisor (a robot starts into a cell only after the cell's previous user has
*arrived* in its next cell), turns the result into metric trajectories within
speed and acceleration limits, and writes them as CSV, JSON or MCAP (ROS 2
messages); ``gridform ros-demo`` runs the supervisor as a ROS 2 node.
"""

import importlib.util
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import gridform
from gridform.execution import delay_model, execute, plot_progress
from gridform.execution.metric import WorldFrame, metric_trajectories
from gridform.execution.ros import ros_available
from gridform.grid import named_formation
from gridform.validator import validate_execution

# %%
# A plan and its execution
# ------------------------
# A box of nine agents turns into a line; each move stalls with probability 0.3
# (seed 1, so the page is the same on every build).

plan = gridform.plan_transition(named_formation("box", 9), named_formation("line", 9))
ex = execute(plan, delay_model(0.3), rng=1)
m = ex.metrics
print(f"plan makespan {m.plan_makespan}, executed {m.makespan:.2f} (x{m.inflation:.2f}),")
print(f"waiting {m.total_waiting:.2f}, stalls {m.total_stall:.2f}, "
      f"closest two robots came: {m.min_separation:.3f} cells")  # fmt: skip

# %%
# The execution file (``gridform/execution@1``) is checked exactly, in continuous
# time, by the independent validator:

print("violations:", validate_execution(ex.to_dict()))

# %%
# Time-space paths of the robots, and each robot's progress along its path (flat:
# standing, stalled or waiting; dotted: the plan's clock):

fig = plt.figure(figsize=(12, 4.5))
ex.plot(ax=fig.add_subplot(1, 2, 1, projection="3d"))
plot_progress(ex, ax=fig.add_subplot(1, 2, 2))
fig.tight_layout()

# %%
# Metric trajectories
# -------------------
# A :class:`~gridform.execution.metric.WorldFrame` puts the grid into the world
# (REP-103: x forward, y left; here 0.5 m cells, rotated by 30 degrees); the
# trajectories keep the robots within 0.5 m/s and 0.5 m/s²:

frame = WorldFrame(cell_size=0.5, origin=(1.0, 2.0), heading=0.5236)
traj = metric_trajectories([ex.samples(i) for i in range(ex.n_robots)], frame,
                           max_speed=0.5, max_accel=0.5, dt=0.1)  # fmt: skip
print(f"{len(traj.robots)} robots, time scale {traj.time_scale:.2f} s per move-time unit")
out = Path(tempfile.mkdtemp())
print(traj.write_csv(out / "traj.csv").read_text().splitlines()[:3])
traj.write_json(out / "traj.json")

fig, ax = plt.subplots(figsize=(5, 4))
for robot in traj.robots:
    ax.plot(robot[:, 1], robot[:, 2])
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.set_aspect("equal")
ax.set_title("the robots' world paths")

# %%
# MCAP, for ROS 2 tools
# ---------------------
# With the ``mcap`` extra the same trajectories become an MCAP file of ROS 2
# messages (``nav_msgs/Path`` and ``geometry_msgs/PoseStamped``) that Foxglove or
# ``ros2 bag`` read:

if importlib.util.find_spec("mcap_ros2") is None:
    print("the mcap extra is not installed in this documentation build: no MCAP file")
else:
    from gridform.execution.mcap import write_mcap

    print("MCAP messages:", write_mcap(traj, out / "run.mcap"))

# %%
# ROS 2
# -----
# ``gridform.execution.ros.ros_demo`` runs the supervisor as a ROS 2 node with
# one simulated robot node per agent, over loopback; it needs the ``ros`` extra
# (``pip install 'gridform[ros]'``, wheels from PyPI; ``make docs`` installs it).
# The build runs it only when ROS 2 is importable, and says which it did:

reason = ros_available()
if reason is None:
    from gridform.execution.ros import ros_demo

    ros_ex = ros_demo(plan, delay_model(0.3), rng=1)
    print(f"ROS 2 execution: makespan {ros_ex.metrics.makespan:.2f} (times observed from the "
          f"robots' poses), violations: {validate_execution(ros_ex.to_dict())}")  # fmt: skip
else:
    print("ROS 2 is not available in this documentation build, so it was not run:", reason)
    print("the call would be:  ros_demo(plan, delay_model(0.3), rng=1)")
