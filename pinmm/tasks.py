"""End-effector tasks: where the end effector should be.

A task gives the desired end-effector position, velocity and acceleration in {S} at time t.
:class:`StraightLine` is the paper's line Y = alpha X + beta travelled at constant speed v_f
(Eqs. 22-23): X(t) = v_f t cos(atan alpha).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import as_scalar
from .errors import InputError
from .params import Params

__all__ = ["StraightLine", "example_task", "target_function", "target_arrays"]


@dataclass(frozen=True)
class StraightLine:
    """The end effector travels the line Y = alpha X + beta in {S} at constant speed v_f.

    Args:
        alpha: slope of the line [m/m].
        beta: intercept [m] (Y at X = 0).
        v_f: speed along the line [m/s]; None means the parameters' ``v_f`` (resolved by
            :func:`pinmm.simulate`, or Table I's 0.3 m/s in :meth:`desired`).
        name: a label for plots and reports.
        tool_angle: phi_d [rad], the tool angle held constant by an arm of 3 joints (URDF
            arms, MODEL.md "Real arms from a URDF"): the angle in the X-Y plane of {S} of the
            end-effector frame's x-axis. None (the default) means the tool angle of the arm
            at its zero joint angles with the vehicle level (psi = 0), phi_0 of the model's
            chain (:func:`pinmm.formulations.base.task_tool_angle`). Refused for an arm of 2
            joints (the paper's, or a 2-joint URDF arm) when the run starts.

    >>> line = StraightLine(0.0, 1.2, v_f=0.3)
    >>> pos, vel, acc = line.desired(2.0)
    >>> pos.tolist(), vel.tolist(), acc.tolist()
    ([0.6, 1.2], [0.3, 0.0], [0.0, 0.0])
    """

    alpha: float
    beta: float
    v_f: float | None = None
    name: str = ""
    tool_angle: float | None = None

    def __post_init__(self) -> None:
        if self.tool_angle is not None:
            object.__setattr__(self, "tool_angle", as_scalar(self.tool_angle, "tool_angle"))
        object.__setattr__(self, "alpha", as_scalar(self.alpha, "alpha"))
        object.__setattr__(self, "beta", as_scalar(self.beta, "beta"))
        if self.v_f is not None:
            v_f = as_scalar(self.v_f, "v_f")
            if v_f < 0:
                raise InputError(f"v_f = {v_f} [m/s] is invalid: must be >= 0")
            object.__setattr__(self, "v_f", v_f)
        phi = math.atan(self.alpha)
        object.__setattr__(self, "_direction", (math.cos(phi), math.sin(phi)))

    def with_speed(self, v_f: float) -> "StraightLine":
        """The same line travelled at ``v_f`` [m/s]."""
        return StraightLine(self.alpha, self.beta, v_f, self.name, self.tool_angle)

    def resolved(self, params: Params) -> "StraightLine":
        """This line with ``v_f`` filled from ``params`` if it was None."""
        return self if self.v_f is not None else self.with_speed(params.v_f)

    @property
    def direction(self) -> np.ndarray:
        """Unit vector along the line in {S}: (cos phi, sin phi), phi = atan(alpha)."""
        phi = math.atan(self.alpha)
        return np.array([math.cos(phi), math.sin(phi)])

    def desired(self, t: float):
        """Desired (position [m], velocity [m/s], acceleration [m/s^2]) in {S} at time t [s],
        each an array (X, Y)."""
        t = as_scalar(t, "t")
        v_f = self.v_f if self.v_f is not None else Params().v_f
        phi = math.atan(self.alpha)
        c, s = math.cos(phi), math.sin(phi)
        X = v_f * t * c
        return (np.array([X, self.alpha * X + self.beta]), np.array([v_f * c, v_f * s]),
                np.zeros(2))

    def target(self, t: float) -> tuple[float, float, float, float, float, float]:
        """(X, Y, dX, dY, ddX, ddY) [m, m/s, m/s^2] in {S} at time t [s] as floats (the
        formulations' fast path; ``v_f`` must be resolved)."""
        c, s = self._direction
        X = self.v_f * t * c
        return X, self.alpha * X + self.beta, self.v_f * c, self.v_f * s, 0.0, 0.0

    def with_tool_angle(self, tool_angle: float | None) -> "StraightLine":
        """The same line with the tool angle phi_d = ``tool_angle`` [rad] in {S} (or None)."""
        return StraightLine(self.alpha, self.beta, self.v_f, self.name, tool_angle)

    def describe(self) -> str:
        """e.g. 'Y = 0.35 X + 0.4 m at v_f = 0.3 m/s' (', tool angle 0 rad' when held)."""
        v = "params.v_f" if self.v_f is None else f"{self.v_f:g} m/s"
        tool = "" if self.tool_angle is None else f", tool angle {self.tool_angle:g} rad"
        return f"Y = {self.alpha:g} X + {self.beta:g} m at v_f = {v}{tool}"


def example_task(number: int) -> StraightLine:
    """The paper's Example 1 (alpha = 0, beta = 1.2 m) or Example 2 (alpha = 0.35,
    beta = 0.40 m); v_f from the parameters.

    Args:
        number: 1 or 2, the example of the paper's Section VI.

    Raises:
        InputError: ``number`` is neither 1 nor 2.
    """
    if number == 1:
        return StraightLine(0.0, 1.2, name="Example 1")
    if number == 2:
        return StraightLine(0.35, 0.40, name="Example 2")
    raise InputError(f"example number must be 1 or 2, got {number!r}")


def target_arrays(task, t: np.ndarray) -> tuple:
    """(X, Y, dX, dY, ddX, ddY) [m, m/s, m/s^2] in {S}: the task's target at the times t (N,)
    [s], each an (N,) array (:func:`target_function` for many samples at once). Args: task:
    an object with ``desired(t)``; t: the times."""
    if type(task) is StraightLine and task.v_f is not None:  # X, Y on arrays, rates floats
        return tuple(v if type(v) is np.ndarray and v.shape == t.shape else
                     np.full(t.shape, v, dtype=float) for v in task.target(t))
    f = target_function(task)
    rows = np.array([f(ti) for ti in t.tolist()], dtype=float).reshape(-1, 6)
    return tuple(rows.T)


def target_function(task):
    """``f(t) -> (X, Y, dX, dY, ddX, ddY)`` [m, m/s, m/s^2] in {S}: the task's target at time
    t [s] as floats (the formulations' fast path: :meth:`StraightLine.target` for a line with
    v_f resolved, else from ``task.desired``). Args: task: an object with ``desired(t)``."""
    if type(task) is StraightLine and task.v_f is not None:
        return task.target

    def target(t: float):
        pos, vel, acc = task.desired(t)
        return (float(pos[0]), float(pos[1]), float(vel[0]), float(vel[1]), float(acc[0]),
                float(acc[1]))
    return target
