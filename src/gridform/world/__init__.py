"""placeholder"""
from .maps import load_world, parse_world_ascii, world_to_ascii
