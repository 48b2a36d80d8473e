"""The ROS 2 supervisor and simulated robots (optional extra gridform[ros]; make test-ros)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gridform import plan_transition
from gridform.cli import main
from gridform.exceptions import DeadlockError
from gridform.execution import delay_model, plan_precedence
from gridform.execution.ros import ros_available
from gridform.grid import named_formation
from gridform.validator import validate_execution

_WHY = ros_available()
pytestmark = [
    pytest.mark.skipif(
        _WHY is not None, reason=f"ROS 2 (gridform[ros], make test-ros) not available: {_WHY}"
    ),
    # the ROS 2 wheels pull lark-parser 0.12, which imports the deprecated sre_parse
    pytest.mark.filterwarnings("ignore:module 'sre_:DeprecationWarning"),
]


def _plan(n=6, following=True, obstacles=None):
    grid = (2 * n + 1, 2 * n + 1)
    return plan_transition(
        named_formation("line", n, grid),
        named_formation("circle", n, grid),
        obstacles,
        shape=grid,
        following=following,
    )


@pytest.mark.parametrize(("following", "p", "seed"), [(True, 0.3, 1), (False, 0.5, 2)])
def test_ros_demo_is_safe_and_complete(following, p, seed):
    from gridform.execution.ros import ros_demo

    plan = _plan(6, following)
    ex = ros_demo(plan, delay_model(p, jitter=0.3), rng=seed, time_scale=0.01, timeout=60)
    d = ex.to_dict()
    assert validate_execution(d) == []
    final = np.array([r["samples"][-1][1:] for r in d["robots"]])
    assert np.array_equal(final, plan.trajectory[-1])
    assert ex.metrics.min_separation == pytest.approx(1.0)
    assert ex.metrics.events >= 2 * ex.precedence.n_moves  # a start and an arrival pose each


def test_ros_demo_waits_for_the_map():
    """A map that blocks a cell of the plan holds the robot that must enter it."""
    from gridform.execution.ros import ros_demo

    plan = _plan(4)
    blocked = np.zeros(plan.shape, dtype=bool)
    cell = plan_precedence(plan).dst[0]  # a cell some robot must enter
    blocked[cell[0], cell[1]] = True
    with pytest.raises(DeadlockError, match=rf"waits to enter \[{cell[0]}, {cell[1]}\]"):
        ros_demo(plan, time_scale=0.01, timeout=3, obstacles=blocked)


def test_cli_ros_demo(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(_plan(5).to_dict()))
    out = tmp_path / "exec.json"
    args = ["ros-demo", str(plan), "--delay", "0.3", "--seed", "4", "--time-scale", "0.01"]
    assert main([*args, "--out", str(out)]) == 0
    assert "min separation 1.000 cells" in capsys.readouterr().out
    assert main(["validate", str(out)]) == 0


def test_mcap_messages_are_ros2_messages(tmp_path):
    """The MCAP bytes deserialize with rclpy into the real ROS 2 message types."""
    pytest.importorskip("mcap_ros2", reason="the mcap extra (gridform[mcap]) is not installed")
    from geometry_msgs.msg import PoseStamped
    from mcap.reader import make_reader
    from nav_msgs.msg import Path
    from rclpy.serialization import deserialize_message

    from gridform.execution import execute
    from gridform.execution.mcap import write_mcap
    from gridform.execution.metric import WorldFrame, metric_trajectories

    ex = execute(_plan(4), delay_model(0.3), rng=1)
    frame = WorldFrame(cell_size=0.5, origin=(2.0, -1.0), heading=0.5)
    traj = metric_trajectories([ex.samples(i) for i in range(ex.n_robots)], frame)
    out = tmp_path / "run.mcap"
    write_mcap(traj, out)
    types = {"geometry_msgs/msg/PoseStamped": PoseStamped, "nav_msgs/msg/Path": Path}
    seen = {i: [] for i in range(ex.n_robots)}
    with out.open("rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages(log_time_order=True):
            msg = deserialize_message(message.data, types[schema.name])
            robot = int(channel.topic.split("/")[1].split("_")[1])
            if schema.name == "nav_msgs/msg/Path":
                assert channel.topic == f"/robot_{robot}/plan" and len(msg.poses) >= 1
                continue
            assert channel.topic == f"/robot_{robot}/pose" and msg.header.frame_id == "map"
            p = msg.pose.position
            seen[robot].append((p.x, p.y))
    for i, r in enumerate(traj.robots):
        assert np.allclose(seen[i], r[:, 1:3])
