"""placeholder"""
from .maps import load_world, parse_world_ascii, world_to_ascii
from .moving import MovingObstacle, moving_cells, moving_occupancy
from .navigation import plan_route, route_cost_field, wall_distance
from .simulate import Frame, Run, save_run, simulate
