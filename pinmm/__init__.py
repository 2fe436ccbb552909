"""pinmm: dynamics of a two-link mobile manipulator on a heave-and-pitch suspension.

Built on Pinocchio. Frames and coordinates follow MODEL.md: q = [x, y, psi, theta1, theta2]
with x, y the vehicle CoM in the world frame {S} (X forward, Y up) [m], psi the pitch [rad],
theta1 link 1 from the vehicle x-axis and theta2 link 2 relative to link 1 [rad].
"""

from .studies import amplitude, sweep
from .linear import LinearModel, Modes, frequency_response, linearize, modes
from .errors import (InputError, ModelError, ModelFileNotFoundError, OutputError, ParameterError,
                     PinmmError, ReachError, SimulationError, SingularityError, ViewerError)
from .system.model import COORDINATES, FRAME_POINTS, MobileManipulator
from .params import Params
from .results import SimulationResult, SweepResult
from .road import FlatRoad, HarmonicRoad, HarmonicSumRoad
from .simulate import simulate
from .kinematics import arm_inverse_kinematics
from .tasks import StraightLine, example_task
from .system.urdf import generate_urdf, write_urdf

__version__ = "0.1.0"

_LAZY = {"Viewer": "viz", "export_html": "viz", "load_result": "viz"}


def __getattr__(name):  # the meshcat viewer is imported on first use (meshcat costs ~0.3 s)
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'pinmm' has no attribute {name!r}")

__all__ = [
    # errors
    "PinmmError", "ParameterError", "ModelError", "ModelFileNotFoundError", "InputError",
    "ReachError", "SingularityError", "SimulationError", "ViewerError", "OutputError",
    # model
    "Params", "HarmonicRoad", "HarmonicSumRoad", "FlatRoad", "generate_urdf", "write_urdf",
    "MobileManipulator", "COORDINATES", "FRAME_POINTS",
    # tasks and simulation
    "StraightLine", "example_task", "arm_inverse_kinematics", "simulate", "SimulationResult",
    # analysis
    "amplitude", "sweep", "SweepResult",
    # linearised analysis
    "linearize", "LinearModel", "modes", "Modes", "frequency_response",
    # browser view (meshcat)
    "Viewer", "export_html", "load_result",
]
