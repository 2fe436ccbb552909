"""The vehicle alone: m_B ydd = Q_y, I_G psidd = Q_psi (MODEL.md, "Task", without dynamic
interaction), with Q the generalized force of the force elements without the weight
compensation (y is measured from the vehicle's static equilibrium)."""

from __future__ import annotations

import numpy as np

from ..params import Params
from ..system.forces import ForceSet

__all__ = ["vehicle_alone_accelerations", "vehicle_alone_state_matrices"]


def vehicle_alone_accelerations(params: Params, Q) -> tuple[float, float]:
    """(ydd [m/s^2], psidd [rad/s^2]) of the vehicle alone under the generalized force Q (5,)
    [N, N, N m, ...] (its y and psi entries: floats, or numpy arrays for many samples).

    params: the parameters (m_B [kg], I_G [kg m^2]).
    """
    return Q[1] / params.m_B, Q[2] / params.I_G


def vehicle_alone_state_matrices(forces: ForceSet, t: float, q, qd):
    """(A (4x4), dQ/dq, dQ/dqd) of the vehicle alone linearised at (t, q, qd): state
    (y, psi, dy, dpsi) [m, rad, m/s, rad/s]; A[2:] = diag(1/m_B, 1/I_G) d(Q_y, Q_psi)/d(state).
    The force elements' Jacobians are analytical where they give them, else numerical.

    forces: the ForceSet; t: time [s]; q, qd: the configuration (5,) and its rates.
    """
    p = forces.params
    Jq, Jv = forces.jacobians(t, q, qd, include_weight=False)
    inv = np.array([[1.0 / p.m_B], [1.0 / p.I_G]])
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:, :2] = inv * Jq[1:3, 1:3]
    A[2:, 2:] = inv * Jv[1:3, 1:3]
    return A, Jq, Jv
