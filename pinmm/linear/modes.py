"""Natural frequencies, damping ratios, shapes and critical speeds: of the vehicle alone or of
the coupled, servo-constrained system linearised by :func:`pinmm.linear.linearize`."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..params import Params
from ..system.model import MobileManipulator
from ._common import params_of
from .modal import Modes
from .closed_loop import linearize_closed_loop
from .model import linearize, vehicle_alone_matrices

__all__ = ["modes", "servo_mass_matrix"]


def modes(task=None, params: Params | None = None, interaction: bool = True,
          elbow: int = 1, forces=None, controller=None, torque_limits=None, *,
          model: MobileManipulator | None = None) -> Modes:
    """Natural frequencies [Hz], damping ratios [-], mode shapes (y [m], psi [rad]) and
    critical speeds [m/s] (natural frequency times ``params.wavelength`` [m]).

    Args:
        task: a level line Y = beta in {S} with v_f = v [m/s] (see :func:`linearize`); None
            analyses the vehicle alone.
        params: parameters (Table I by default, SI units).
        interaction: False analyses the vehicle alone as well (the arm does not act on it).
        elbow: +1 or -1 (coupled system).
        forces: the user's force elements (see :func:`linearize`).
        controller: None for the servo-constrained arm; a controller (:mod:`pinmm.control`)
            gives the closed-loop modes of the arm under it (8 states: y, psi, theta1,
            theta2 and their rates; :func:`pinmm.linear.closed_loop.linearize_closed_loop`),
            labelled by the coordinate with the largest share of the kinetic energy (the mass
            matrix's diagonal at the operating point).
        torque_limits: (tau1_max, tau2_max) [N m] with a controller.
        model: a prebuilt :class:`MobileManipulator`, e.g. a URDF arm's of n = 2 or 3 joints
            (see :func:`linearize`; ``params`` default to its own). The vehicle-alone modes
            do not depend on the arm; the closed loop has 4 + 2 n states.

    With Table I the vehicle alone has uncoupled heave and pitch modes at 1.592 Hz and
    2.466 Hz (critical speeds 0.477 and 0.740 m/s for the 0.3 m road wavelength):

    >>> m = modes()
    >>> [round(float(f), 3) for f in m.natural_frequencies], m.dominant
    ([1.592, 2.466], ('heave', 'pitch'))
    >>> [round(float(v), 3) for v in m.critical_speeds]
    [0.477, 0.74]
    """
    params = params_of(params, model)
    if model is not None and forces is not None:
        raise InputError("forces with a model: give the force elements to the model "
                         "(MobileManipulator(..., forces=...))")
    forces = forces if model is None else (list(model.forces.user) or None)
    if controller is not None:
        cl = linearize_closed_loop(controller, task, params, interaction=interaction,
                                   elbow=elbow, forces=forces, torque_limits=torque_limits,
                                   model=model)
        M = (MobileManipulator(params, forces=forces) if model is None else model).mass_matrix(
            cl.operating_point["q"])
        joints = tuple(s for s in cl.state_names[2:len(cl.state_names) // 2])
        return Modes.from_matrix(cl.A, params.wavelength, f"closed loop, {cl.controller}",
                                 mass=M[1:, 1:], names=("heave", "pitch", *joints))
    if torque_limits is not None:
        raise InputError("torque_limits need a controller")
    if task is None or not interaction:
        A, _ = vehicle_alone_matrices(params, forces=forces)
        return Modes.from_matrix(A, params.wavelength, "vehicle alone",
                                 (params.m_B, params.I_G))
    lm = linearize(task, params, interaction=True, elbow=elbow, forces=forces, model=model)
    return Modes.from_matrix(lm.A, params.wavelength,
                             f"with interaction, elbow {lm.elbow:+d}, {lm.task.describe()}",
                             servo_mass_matrix(lm))


def servo_mass_matrix(lm) -> np.ndarray:
    """The (2, 2) mass matrix [kg, kg m, kg m^2] of the servo-constrained system's
    coordinates (y, psi) at the operating point of the :class:`LinearModel` ``lm``:
    P^T M P with M the (y, psi, theta_1 .. theta_n) block of the mass matrix and P = [I; K]
    (the arm's rates are K (dy, dpsi)); with interaction its kinetic energy is
    0.5 v^T (P^T M P) v.

    lm: the linear model (its ``operating_point["q"]``, ``K``, ``params``, ``forces``; the
    model it was linearised on when it has one, a URDF arm's).
    """
    mm = lm.problem("servo_mass_matrix").mm if lm.urdf_arm else \
        MobileManipulator(lm.params, forces=list(lm.forces) or None)
    M = mm.mass_matrix(lm.operating_point["q"])[1:, 1:]
    P = np.vstack([np.eye(2), lm.K])
    return P.T @ M @ P


