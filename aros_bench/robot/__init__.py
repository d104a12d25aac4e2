"""The robot: its data, forward kinematics of arm and hand, and the body spheres."""

from .data import Robot, SphereSpec
from .robot_file import load_robot

__all__ = ["Robot", "SphereSpec", "load_robot"]
