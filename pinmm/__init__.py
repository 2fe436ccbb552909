"""pinmm: dynamics of a two-link mobile manipulator on a heave-and-pitch suspension.

Built on Pinocchio. See MODEL.md for frames and coordinates: q = [x, y, psi, theta1, theta2].
"""

from .errors import (InputError, ModelError, ModelFileNotFoundError, ParameterError, PinmmError,
                     ReachError, SimulationError, SingularityError, ViewerError)
from .model import COORDINATES, FRAME_POINTS, MobileManipulator
from .params import Params
from .road import FlatRoad, HarmonicRoad, HarmonicSumRoad
from .urdf import generate_urdf, write_urdf

__version__ = "0.1.0"

__all__ = [
    "PinmmError", "ParameterError", "ModelError", "ModelFileNotFoundError", "InputError",
    "ReachError", "SingularityError", "SimulationError", "ViewerError",
    "Params", "HarmonicRoad", "HarmonicSumRoad", "FlatRoad",
    "generate_urdf", "write_urdf",
    "MobileManipulator", "COORDINATES", "FRAME_POINTS",
]
