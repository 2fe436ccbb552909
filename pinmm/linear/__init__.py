"""Linear analysis of the tracking system: linearisation about the steady tracking
configuration, modes, frequency response and random response.

Modules: :mod:`~pinmm.linear.model` (:func:`linearize`, :class:`LinearModel`: the
operating point and how the Jacobians are obtained), :mod:`~pinmm.linear.closed_loop`
(:func:`linearize_closed_loop`, :class:`ClosedLoopModel`: the arm under a controller),
:mod:`~pinmm.linear.modal`
(:class:`Modes`), :mod:`~pinmm.linear.modes` (:func:`modes`),
:mod:`~pinmm.linear.response` (:func:`frequency_response`), :mod:`~pinmm.linear.random`
(:func:`random_response`, ISO 8608 roads).

Linear model. State x = (y, psi, dy, dpsi) - (y*, psi*, 0, 0) [m, rad, m/s, rad/s]; inputs
u = (U1, U2, dU1, dU2): road height under the rear and front wheel [m] and their rates [m/s];
outputs are deviations from the operating point:

====================  ======================================================  ==========
name                  meaning                                                 unit
====================  ======================================================  ==========
y, psi                heave of the CoM, pitch                                 m, rad
theta1, theta2        joint angles (inverse kinematics theta(y, psi))         rad
tau1, tau2            actuator torques                                        N m
N1, N2                wheel loads, rear and front (= preload + F1, F2)        N
ee_error_X/_Y         end-effector position error in {S} (ee - desired)       m
====================  ======================================================  ==========

The end-effector error is identically zero in the exact servo formulation (the arm pose is the
inverse kinematics of the vehicle pose), so its C and D rows vanish; they are computed, not
set, as J_vehicle + J_arm K (K = d theta / d(y, psi)), and are zero to machine precision
(``LinearModel.ee_residual`` holds their largest entry).

A URDF arm (``model=MobileManipulator(params, arm=pinmm.Arm.from_urdf(...))``, n = 2 or 3
joints): the outputs are :func:`output_names` (n): theta_1 .. theta_n, tau_1 .. tau_n, and for
n = 3 also ``tool_angle_error`` (phi - phi_d [rad], zero like the end-effector error); the
frequency response's are :func:`response_outputs` (n), the closed loop's states
:func:`closed_loop_states` (n).

Independence of the speed: with v_f = v the rows y, psi, theta of the equations of motion are
Galilean invariant (the forward speed only adds a uniform translation), so A, B, C, D do not
depend on v; ``frequency_response`` therefore linearises once and reuses the model at every
speed (tests/test_linear.py checks the claim).
"""

from ._common import (FREQUENCY_RESPONSE_OUTPUTS, INPUT_NAMES, INPUT_UNITS, OUTPUT_NAMES,
                      OUTPUT_UNITS, STATE_NAMES, STATE_UNITS, output_names, response_outputs)
from .modal import Modes
from .closed_loop import ClosedLoopModel, closed_loop_states, linearize_closed_loop
from .model import MIN_INERTIA_RATIO, LinearModel, linearize, vehicle_alone_matrices
from .modes import modes
from .random import RandomResponse, random_response
from .response import frequency_response

__all__ = ["LinearModel", "ClosedLoopModel", "linearize_closed_loop", "Modes", "linearize",
           "modes", "frequency_response", "random_response", "RandomResponse",
           "vehicle_alone_matrices", "STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES",
           "STATE_UNITS", "INPUT_UNITS", "OUTPUT_UNITS", "FREQUENCY_RESPONSE_OUTPUTS",
           "MIN_INERTIA_RATIO", "output_names", "response_outputs", "closed_loop_states"]
