"""ROS 2: the discrete-event supervisor online, and simulated robots (optional extra ``ros``).

Design. ``Supervisor`` is the executor of :mod:`.executor` driven by
messages instead of an event heap. For each robot ``robot_<i>`` it

* publishes the robot's plan once, ``nav_msgs/Path`` on ``/robot_<i>/plan`` in the
  ``map`` frame (transient local, so late subscribers get it);
* sends the next waypoint, ``geometry_msgs/PoseStamped`` on ``/robot_<i>/goal_pose``,
  when the move is allowed: the robot's previous move has arrived and the previous
  user of the waypoint's cell has *arrived* in its next cell (the precedence);
* listens to ``/robot_<i>/pose`` (``geometry_msgs/PoseStamped``): the first pose
  after a goal marks the move's start, a pose on the goal its arrival, which
  releases the cell the robot left;
* takes obstacles from ``nav_msgs/OccupancyGrid`` on ``/map``: a waypoint on a
  cell the latest map marks occupied (>= 50) is held until a map frees it.

``SimRobot`` is one simulated robot: on a goal it waits out its stall (and,
before its first move, its late start), publishes its pose where it starts, moves
on the straight line at its speed publishing poses, and publishes its pose on the
goal when it arrives. Stalls and durations are one realisation of a
:class:`~.delays.DelayModel` (:func:`~.delays.sample_delays`, the same numbers the
offline executor draws for the same seed); here the stall comes after the goal
(a robot slow to react), and the waiting is the time a robot sat on its cell
before the supervisor released its next goal.

:func:`ros_demo` runs the supervisor and one node per robot in one process, over
the loopback interface only (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``,
``ROS_LOCALHOST_ONLY=1``, a ROS domain id from the process id), in wall-clock
time with ``time_scale`` seconds per move-time unit, and returns the
:class:`~.executor.Execution` built from the poses the robots published.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np

from .._checks import as_real
from .._typing import RngLike
from ..exceptions import DeadlockError, InvalidInputError
from .delays import NO_DELAY, DelayModel, Delays, sample_delays
from .executor import Execution, assemble_execution
from .metric import WorldFrame
from .precedence import Precedence, plan_precedence

__all__ = ["ros_available", "ros_demo"]

_TOL = 1e-6  # metres: a pose on the goal


def _loopback_env() -> None:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_LOCALHOST_ONLY", "1")
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    os.environ.setdefault("RCUTILS_LOGGING_MIN_SEVERITY", "WARN")


def ros_available() -> str | None:
    """``None`` when ``rclpy`` and the messages import, else why not (one line)."""
    _loopback_env()
    try:
        import rclpy  # noqa: F401
        from geometry_msgs.msg import PoseStamped  # noqa: F401
        from nav_msgs.msg import OccupancyGrid, Path  # noqa: F401
    except Exception as exc:  # ImportError, or a C library that does not load
        return f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    return None


def _pose_msg(xy: np.ndarray, yaw: float, stamp: Any, frame_id: str) -> Any:
    from geometry_msgs.msg import PoseStamped

    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.pose.position.x, msg.pose.position.y = float(xy[0]), float(xy[1])
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


def _ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _qos(latched: bool) -> Any:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=1 if latched else 1000,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _make_nodes(prec: Precedence, d: Delays, frame: WorldFrame, scale: float, ctx: Any):
    """The supervisor and robot node classes (defined here: rclpy is imported lazily)."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid, Path
    from rclpy.node import Node

    class SimRobot(Node):
        def __init__(self, i: int) -> None:
            super().__init__(f"robot_{i}", context=ctx)
            self.i = i
            lo, hi = int(prec.move_offset[i]), int(prec.move_offset[i + 1])
            self.moves = list(range(lo, hi))
            self.k = 0
            self.xy = frame.to_world(prec.start[i].astype(float))
            self.pub = self.create_publisher(PoseStamped, f"/robot_{i}/pose", _qos(False))
            self.create_subscription(
                PoseStamped, f"/robot_{i}/goal_pose", self.on_goal, _qos(False)
            )
            self.timer: Any = None

        def on_goal(self, msg: Any) -> None:
            m = self.moves[self.k]
            goal = np.array([msg.pose.position.x, msg.pose.position.y])
            wait = d.stall[m] + (d.late[self.i] if self.k == 0 else 0.0)
            begin = time.monotonic() + wait * scale
            self.plan = (m, self.xy.copy(), goal, begin, float(d.duration[m]) * scale)
            self.started = False
            if self.timer is not None:
                self.destroy_timer(self.timer)
            self.timer = self.create_timer(min(0.01, d.duration[m] * scale / 4), self.tick)

        def tick(self) -> None:
            _, a, b, begin, dur = self.plan
            now = time.monotonic()
            if now < begin:
                return
            yaw = math.atan2(b[1] - a[1], b[0] - a[0])
            stamp = self.get_clock().now().to_msg()
            if not self.started:
                self.started, self.t_start = True, now
                self.pub.publish(_pose_msg(a, yaw, stamp, frame.frame_id))
                return
            f = (now - self.t_start) / dur
            if f < 1:
                self.pub.publish(_pose_msg(a + (b - a) * f, yaw, stamp, frame.frame_id))
                return
            self.timer.cancel()  # destroyed when the next goal comes
            self.xy, self.k = b, self.k + 1
            self.pub.publish(_pose_msg(b, yaw, stamp, frame.frame_id))

    class Supervisor(Node):
        def __init__(self) -> None:
            super().__init__("gridform_supervisor", context=ctx)
            n, m = prec.n_agents, prec.n_moves
            self.next = prec.move_offset[:-1].copy()  # each robot's next move
            self.sent = np.full(m, -1, dtype=np.int64)  # goal time (ns)
            self.start_ns = np.full(m, -1, dtype=np.int64)
            self.arrive_ns = np.full(m, -1, dtype=np.int64)
            self.ready_ns = np.zeros(m, dtype=np.int64)
            self.in_flight = np.zeros(n, dtype=bool)
            self.waiter = np.full(m, -1, dtype=np.int64)
            has = prec.after >= 0
            self.waiter[prec.after[has]] = np.flatnonzero(has)
            self.occupied: set[tuple[int, int]] = set()
            self.events = 0
            self.goal_pub = [
                self.create_publisher(PoseStamped, f"/robot_{i}/goal_pose", _qos(False))
                for i in range(n)
            ]
            self.plan_pub = [
                self.create_publisher(Path, f"/robot_{i}/plan", _qos(True)) for i in range(n)
            ]
            self.pose_sub = [
                self.create_subscription(
                    PoseStamped,
                    f"/robot_{i}/pose",
                    lambda msg, i=i: self.on_pose(i, msg),
                    _qos(False),
                )
                for i in range(n)
            ]
            self.create_subscription(OccupancyGrid, "/map", self.on_map, _qos(True))

        def matched(self) -> bool:
            return all(p.get_subscription_count() > 0 for p in self.goal_pub) and all(
                s.get_publisher_count() > 0 for s in self.pose_sub
            )

        def begin(self, t0_ns: int) -> None:
            self.t0 = t0_ns
            self.ready_ns[:] = t0_ns
            stamp = self.get_clock().now().to_msg()
            for i in range(prec.n_agents):
                self.plan_pub[i].publish(self.path_msg(i, stamp))
                self.dispatch(i)

        def path_msg(self, i: int, stamp: Any) -> Any:
            lo, hi = prec.move_offset[i], prec.move_offset[i + 1]
            cells = np.vstack([prec.start[i : i + 1], prec.dst[lo:hi]])
            msg = Path()
            msg.header.frame_id, msg.header.stamp = frame.frame_id, stamp
            xy = frame.to_world(cells.astype(float))
            msg.poses = [_pose_msg(p, frame.heading, stamp, frame.frame_id) for p in xy]
            return msg

        def dispatch(self, i: int) -> None:
            m = int(self.next[i])
            if self.in_flight[i] or m >= prec.move_offset[i + 1]:
                return
            a = int(prec.after[m])
            if a >= 0 and self.arrive_ns[a] < 0:
                return  # the previous user of the cell has not arrived yet
            if tuple(prec.dst[m].tolist()) in self.occupied:
                return  # the map says the cell is occupied
            stamp = self.get_clock().now().to_msg()
            self.sent[m] = _ns(stamp)
            self.in_flight[i] = True
            goal = frame.to_world(prec.dst[m].astype(float))
            self.goal_pub[i].publish(_pose_msg(goal, frame.heading, stamp, frame.frame_id))

        def on_pose(self, i: int, msg: Any) -> None:
            self.events += 1
            m = int(self.next[i])
            if not self.in_flight[i]:
                return
            if self.start_ns[m] < 0:
                self.start_ns[m] = _ns(msg.header.stamp)
            goal = frame.to_world(prec.dst[m].astype(float))
            p = msg.pose.position
            if math.hypot(p.x - goal[0], p.y - goal[1]) > _TOL:
                return
            self.arrive_ns[m] = _ns(msg.header.stamp)
            self.in_flight[i] = False
            self.next[i] = m + 1
            if m + 1 < prec.move_offset[i + 1]:
                self.ready_ns[m + 1] = self.arrive_ns[m]
            self.dispatch(i)
            w = int(self.waiter[m])
            if w >= 0:
                self.dispatch(int(prec.agent[w]))

        def on_map(self, msg: Any) -> None:
            info = msg.info
            data = np.asarray(msg.data, dtype=np.int16).reshape(info.height, info.width)
            my, mx = np.nonzero(data >= 50)
            q = info.origin.orientation
            yaw = 2 * math.atan2(q.z, q.w)
            u, v = (mx + 0.5) * info.resolution, (my + 0.5) * info.resolution
            x = info.origin.position.x + math.cos(yaw) * u - math.sin(yaw) * v
            y = info.origin.position.y + math.sin(yaw) * u + math.cos(yaw) * v
            cells = frame.to_grid(np.column_stack([x, y]))
            self.occupied = {(int(r), int(c)) for r, c in np.rint(cells).astype(int).tolist()}
            for i in range(prec.n_agents):
                self.dispatch(i)

        def done(self) -> bool:
            return bool((self.arrive_ns >= 0).all())

    return Supervisor, SimRobot


def occupancy_grid(obstacles: np.ndarray, frame: WorldFrame, stamp: Any = None) -> Any:
    """The grid's blocked cells as a ``nav_msgs/OccupancyGrid`` (100 blocked, 0 free)."""
    from nav_msgs.msg import OccupancyGrid

    rows, cols = obstacles.shape
    msg = OccupancyGrid()
    msg.header.frame_id = frame.frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.info.resolution = float(frame.cell_size)
    msg.info.width, msg.info.height = cols, rows
    # map cell (mx, my) = grid cell (rows - 1 - my, mx); its lower-left corner is the origin
    corner = frame.to_world(np.array([rows - 1 + 0.5, -0.5]))
    msg.info.origin.position.x, msg.info.origin.position.y = float(corner[0]), float(corner[1])
    msg.info.origin.orientation.z = math.sin(frame.heading / 2)
    msg.info.origin.orientation.w = math.cos(frame.heading / 2)
    msg.data = (np.flipud(obstacles).astype(np.int8) * 100).ravel().tolist()
    return msg


def ros_demo(
    plan: Any,
    delay: DelayModel = NO_DELAY,
    *,
    rng: RngLike = None,
    time_scale: float = 0.02,
    timeout: float = 120.0,
    frame: WorldFrame | None = None,
    obstacles: np.ndarray | None = None,
) -> Execution:
    """Execute a plan with the ROS 2 supervisor and one simulated robot node per agent.

    Parameters
    ----------
    plan : TransitionPlan or dict
        A plan or run (see :func:`~.precedence.plan_precedence`).
    delay : DelayModel
        The robots' delays; ``rng`` seeds them.
    time_scale : float
        Wall-clock seconds per move-time unit (> 0).
    timeout : float
        Wall-clock seconds before giving up.
    frame : WorldFrame, optional
        Where the grid lies in the ``map`` frame (default 1 m cells at the origin).
    obstacles : (R, C) bool array, optional
        Published on ``/map``; default the plan's obstacles (if known).
    rng : int, Generator or None
        Seed of the delays.

    Returns
    -------
    Execution
        Built from the poses the robots published (times in move-time units).

    Raises
    ------
    InvalidInputError
        ROS 2 is not available (``pip install 'gridform[ros]'``), or bad arguments.
    DeadlockError
        Not every robot arrived within ``timeout`` (e.g. the map blocks a cell).
    """
    time_scale = as_real(time_scale, "time_scale", low=0, low_open=True)
    timeout = as_real(timeout, "timeout", low=0, low_open=True)
    why = ros_available()
    if why is not None:
        raise InvalidInputError(
            f"ros-demo needs the ROS 2 extra (pip install 'gridform[ros]'): {why}"
        )
    prec = plan_precedence(plan)
    frame = WorldFrame() if frame is None else frame
    d = sample_delays(
        delay, n_agents=prec.n_agents, n_moves=prec.n_moves, move_agent=prec.agent, rng=rng
    )
    blocked = obstacles if obstacles is not None else prec.obstacles
    sup = _spin(prec, d, frame, time_scale, timeout, blocked)
    t0 = sup.t0
    start = (sup.start_ns - t0) / 1e9 / time_scale
    arrive = (sup.arrive_ns - t0) / 1e9 / time_scale
    held = (sup.sent - sup.ready_ns) / 1e9 / time_scale
    return assemble_execution(prec, delay, rng, "asap", d, start, arrive, held, sup.events, 0.0)


def _spin(prec, d, frame, scale, timeout, blocked) -> Any:
    import rclpy
    from nav_msgs.msg import OccupancyGrid
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    ctx = Context()
    rclpy.init(context=ctx)
    nodes: list[Any] = []
    try:
        supervisor_cls, robot_cls = _make_nodes(prec, d, frame, scale, ctx)
        sup = supervisor_cls()
        nodes = [sup] + [robot_cls(i) for i in range(prec.n_agents)]
        ex = SingleThreadedExecutor(context=ctx)
        for n in nodes:
            ex.add_node(n)
        deadline = time.monotonic() + timeout
        while not sup.matched():
            if time.monotonic() > deadline:
                raise DeadlockError("ros-demo: the robots' topics were not discovered in time")
            ex.spin_once(timeout_sec=0.01)
        if blocked is not None:
            grid_msg = occupancy_grid(np.asarray(blocked, dtype=bool), frame)
            map_pub = sup.create_publisher(OccupancyGrid, "/map", _qos(True))
            map_pub.publish(grid_msg)
            sup.on_map(grid_msg)  # the supervisor's own copy, before the first dispatch
        sup.begin(_ns(sup.get_clock().now().to_msg()))
        while not sup.done():
            if time.monotonic() > deadline:
                left = np.flatnonzero(sup.arrive_ns < 0)
                robots = sorted({int(prec.agent[k]) for k in left})
                waits = [
                    f"robot {i} waits to enter {prec.dst[int(sup.next[i])].tolist()}"
                    for i in robots[:5]
                ]
                raise DeadlockError(
                    f"ros-demo: {len(left)} moves not done after {timeout} s; " + "; ".join(waits)
                )
            ex.spin_once(timeout_sec=0.005)
        ex.shutdown()
        return sup
    finally:
        for n in nodes:
            n.destroy_node()
        ctx.try_shutdown()
