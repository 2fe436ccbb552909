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
from ._lazy import lazy_package

__version__ = "0.2.0"

# The everyday names, imported on first use (see pinmm._lazy): ``import pinmm`` alone loads
# the exception tree only.
lazy_package(__name__, {
    "frequency_response": ".linear", "linearize": ".linear", "modes": ".linear",
    "Params": ".params", "SimulationResult": ".results", "SweepResult": ".results",
    "FlatRoad": ".road", "HarmonicRoad": ".road", "simulate": ".simulate", "Study": ".studies",
    "amplitude": ".studies", "sweep": ".studies", "Arm": ".system.arm",
    "example_robot_urdf": ".system.arm",
    "MobileManipulator": ".system.model", "generate_urdf": ".system.urdf",
    "write_urdf": ".system.urdf", "StraightLine": ".tasks", "example_task": ".tasks",
    "Viewer": ".viz", "export_html": ".viz",
})

__all__ = [
    "PinmmError", "Params", "MobileManipulator", "Arm", "example_robot_urdf", "StraightLine",
    "example_task",
    "HarmonicRoad", "simulate", "SimulationResult", "sweep", "SweepResult", "amplitude", "Study",
    "linearize", "modes", "frequency_response", "Viewer", "export_html",
]
