"""Collection settings for the doctests of src/gridform (pytest --doctest-modules)."""

from importlib.util import find_spec

# the ROS 2 node classes derive from rclpy's Node: their module imports only with
# the extra gridform[ros] (make test-ros); without it there is nothing to collect
ROS = all(find_spec(name) is not None for name in ("rclpy", "geometry_msgs", "nav_msgs"))
collect_ignore = [] if ROS else ["src/gridform/execution/_ros_nodes.py"]
