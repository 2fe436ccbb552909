"""The linear models as python-control state-space systems (``control.StateSpace``).

python-control (``pip install "pinmm[control]"``) is imported on first use: without it
:func:`to_statespace` raises :class:`pinmm.MissingDependencyError` naming the extra. The
systems carry pinmm's signal names (:mod:`pinmm.linear`: states ``y, psi, dy, dpsi``, inputs
``U1, U2, dU1, dU2``, outputs ``y, psi, theta1, theta2, tau1, tau2, N1, N2, ee_error_X,
ee_error_Y``) in SI units (``state_units``, ``input_units``, ``output_units`` of the model:
m, rad, m/s, rad/s; N m for torques, N for wheel loads), so that python-control's
interconnections, responses and margins speak them. The matrices are the model's own, so the
poles are the eigenvalues of A (the modes of :func:`pinmm.modes`) and the frequency response
``C (j omega I - A)^-1 B + D`` is :meth:`LinearModel.transfer` (tests/test_control_export.py).
"""

from __future__ import annotations

import numpy as np

from .._checks import optional_import

__all__ = ["to_statespace"]


def to_statespace(A, B, C, D, states, inputs, outputs, name: str):
    """``control.StateSpace(A, B, C, D)`` with named signals (continuous time).

    Args:
        A, B, C, D: the matrices (n x n, n x m, p x n, p x m) in the signals' SI units.
        states, inputs, outputs: the n, m and p signal names.
        name: the system's name.

    Raises:
        MissingDependencyError: python-control is not installed (``pinmm[control]``).
    """
    control = optional_import("control", "control", "exporting a linear model to python-control")
    mats = [np.array(M, dtype=float, copy=True) for M in (A, B, C, D)]
    return control.StateSpace(*mats, states=list(states), inputs=list(inputs),
                              outputs=list(outputs), name=name)
