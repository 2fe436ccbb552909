"""The pinmm exception tree.

Every error pinmm raises derives from :class:`PinmmError` and from the builtin that a user
would expect to catch (``ValueError`` for bad values, ``FileNotFoundError`` for a missing
file, ``RuntimeError`` for a numerical failure), so both ``except pinmm.PinmmError`` and
``except ValueError`` work.
"""

from __future__ import annotations

__all__ = [
    "PinmmError",
    "ParameterError",
    "ModelError",
    "ModelFileNotFoundError",
    "InputError",
    "ReachError",
    "SingularityError",
    "SimulationError",
    "NotSupportedError",
    "ViewerError",
    "OutputError",
    "MissingDependencyError",
]


class PinmmError(Exception):
    """Root of every exception raised by pinmm."""


class ParameterError(PinmmError, ValueError):
    """A physical parameter (a field of :class:`pinmm.Params`) has an invalid value."""


class ModelError(PinmmError, ValueError):
    """The URDF is malformed, incomplete, or does not describe the pinmm mobile manipulator."""


class ModelFileNotFoundError(ModelError, FileNotFoundError):
    """The URDF file given to pinmm does not exist (a :class:`ModelError` and a
    ``FileNotFoundError``)."""


class InputError(PinmmError, ValueError):
    """An argument of a pinmm function has a wrong shape, a non-finite value or an invalid
    option; the message names the argument."""


class ReachError(PinmmError, ValueError):
    """A target point of the end effector lies outside the arm's annular workspace."""


class SingularityError(ReachError):
    """A target lies within tolerance of the arm's full stretch or full fold (a kinematic
    singularity), where the inverse kinematics has no unique, finite-rate solution."""


class SimulationError(PinmmError, RuntimeError):
    """A simulation could not be carried out (e.g. the integrator failed)."""


class NotSupportedError(PinmmError, NotImplementedError):
    """A valid request that pinmm does not support yet (e.g. simulating a URDF arm); the
    message names what is missing and the issue that will add it."""


class ViewerError(PinmmError, RuntimeError):
    """The meshcat viewer could not start, connect or export."""


class OutputError(PinmmError, OSError):
    """An output file or folder cannot be written (the message names the path)."""


class MissingDependencyError(PinmmError, ImportError):
    """An optional package that a pinmm feature needs is not installed; the message names the
    package and the extra to install (``pip install "pinmm[EXTRA]"``)."""
