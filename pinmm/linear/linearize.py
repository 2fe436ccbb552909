"""``linearize``: the one entry point of the linearisation, for the servo-constrained arm
(:mod:`pinmm.linear.model`) or for the arm under a controller
(:mod:`pinmm.linear.closed_loop`)."""

from __future__ import annotations

from ..errors import InputError
from ..params import Params
from .closed_loop import ClosedLoopModel, linearize_closed_loop
from .model import LinearModel
from .model import linearize as linearize_servo

__all__ = ["linearize"]


def linearize(task=None, params: Params | None = None, interaction: bool = True,
              elbow: int = 1, deflection: str = "small_angle", forces=None,
              impasse_tol: float = 1e-2, controller=None,
              torque_limits=None) -> LinearModel | ClosedLoopModel:
    """Linearise the tracking system about its steady configuration on a flat road.

    Args:
        task: a level :class:`pinmm.StraightLine` (alpha = 0) in {S} with v_f = v [m/s];
            default Example 1 (Y = 1.2 m).
        params: parameters (Table I by default, SI units).
        interaction: couple the arm's reaction into the vehicle (True) or not.
        elbow: +1 (theta2 > 0) or -1.
        deflection: "small_angle" or "exact" spring deflections.
        forces: the user's force elements.
        impasse_tol: the servo system's impasse threshold (servo constraint only).
        controller: None linearises the servo-constrained arm (a :class:`LinearModel`: state
            y, psi, dy, dpsi, road inputs and outputs); a controller (:mod:`pinmm.control`)
            linearises the closed loop (a :class:`ClosedLoopModel`: state y, psi, theta1,
            theta2 and their rates; its eigenvalues are the closed-loop modes).
        torque_limits: (tau1_max, tau2_max) [N m] with a controller.

    Returns:
        A :class:`LinearModel` or, with a controller, a :class:`ClosedLoopModel`.
    """
    if controller is None:
        if torque_limits is not None:
            raise InputError("torque_limits need a controller")
        return linearize_servo(task, params, interaction=interaction, elbow=elbow,
                               deflection=deflection, forces=forces, impasse_tol=impasse_tol)
    return linearize_closed_loop(controller, task, params, interaction=interaction,
                                 elbow=elbow, deflection=deflection, forces=forces,
                                 torque_limits=torque_limits)
