"""pinmm: dynamics of a two-link mobile manipulator on a heave-and-pitch suspension.

Built on Pinocchio. Frames and coordinates follow MODEL.md: q = [x, y, psi, theta1, theta2]
with x, y the vehicle CoM in the world frame {S} (X forward, Y up) [m], psi the pitch [rad],
theta1 link 1 from the vehicle x-axis and theta2 link 2 relative to link 1 [rad]. A real arm
from its URDF (:class:`Arm`, ``MobileManipulator(params, arm=arm)``) has n = 2 or 3 joints and
q = [x, y, psi, theta_1 .. theta_n].

The top level holds the everyday names (``__all__``); the rest lives in its module:
:mod:`pinmm.errors` (the exception tree, whose classes are also reachable here),
:mod:`pinmm.road` (road profiles), :mod:`pinmm.system` (URDF, Pinocchio model, force elements),
:mod:`pinmm.signals` (output quantities), :mod:`pinmm.linear`, :mod:`pinmm.viz`, ...
"""

from .errors import (InputError, MissingDependencyError, ModelError,  # noqa: F401
                     ModelFileNotFoundError, NotSupportedError, OutputError, ParameterError,
                     PinmmError, ReachError,
                     SimulationError, SingularityError, ViewerError)
from .linear import frequency_response, linearize, modes
from .params import Params
from .results import SimulationResult, SweepResult
from .road import FlatRoad, HarmonicRoad  # noqa: F401
from .simulate import simulate
from .studies import Study, amplitude, sweep
from .system.arm import Arm
from .system.model import MobileManipulator
from .system.urdf import generate_urdf, write_urdf  # noqa: F401
from .tasks import StraightLine, example_task

__version__ = "0.2.0"

_LAZY = {"Viewer": "viz", "export_html": "viz"}


def __getattr__(name):  # the meshcat viewer is imported on first use (meshcat costs ~0.3 s)
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'pinmm' has no attribute {name!r}")


__all__ = [
    "PinmmError", "Params", "MobileManipulator", "Arm", "StraightLine", "example_task",
    "HarmonicRoad", "simulate", "SimulationResult", "sweep", "SweepResult", "amplitude", "Study",
    "linearize", "modes", "frequency_response", "Viewer", "export_html",
]
