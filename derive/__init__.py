"""Symbolic derivation of planar serial arms (SymPy). Pure: no file I/O here
except robot.load_robot, which reads and validates a robot file."""

from .model import Gains, Model, derive_model
from .robot import Robot, RobotFileError, load_robot, parse_robot
from .symbols import RobotSymbols, State

__all__ = [
    "Gains",
    "Model",
    "derive_model",
    "Robot",
    "RobotFileError",
    "load_robot",
    "parse_robot",
    "RobotSymbols",
    "State",
]
