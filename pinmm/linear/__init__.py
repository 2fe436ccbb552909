"""Linearisation about the steady tracking configuration, modes and frequency response.

Operating point (MODEL.md). On a level line (alpha = 0) travelled at the vehicle's speed
(v_f = v) the end effector keeps a fixed horizontal offset from the vehicle, so on a flat road
the servo-constrained system has a static equilibrium: the vehicle deflected by the links'
weight to (y*, psi*), the arm at the inverse-kinematics pose theta*(y*, psi*) with zero joint
rates, and the actuators holding the arm (tau*). It is found by Newton's method on the exact
right-hand side :meth:`pinmm.simulate.TrackingProblem.evaluate` (flat road), to a residual
near machine precision.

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

How the Jacobians are obtained:

* rigid-body part: Pinocchio's analytical derivatives -- ``pin.computeRNEADerivatives`` for
  d(M qdd + h)/dq, d/dqd and M, and ``pin.computeForwardKinematicsDerivatives`` +
  ``pin.getPointClassicAccelerationDerivatives`` for the end-effector (classical) acceleration
  of the tracking rows; the frame Jacobian ``pin.computeFrameJacobian`` gives J. The vehicle's
  weight enters as the constant generalized force [0, m_B g, 0, 0, 0] of the upward force at
  the CoM, so it has no derivative;
* suspension (world-vertical F1, F2 at the axle points, generalized force
  [0, F1 + F2, cos psi (-b F1 + (a - b) F2), 0, 0]), traction (f [1, 0, b sin psi, 0, 0]) and
  the servo constraint (theta(y, psi) with dtheta/d(y, psi) = K = -J_arm^-1 J_vehicle, and
  dtheta/dt = K (dy, dpsi) since J_x v = v_des on a level line) in closed form;
* the seven unknowns z = [ydd, psidd, theta1dd, theta2dd, tau1, tau2, f] solve G(z, w) = 0
  (five equations of motion, two tracking rows); by the implicit-function theorem
  dz/dw = -(dG/dz)^-1 dG/dw with dG/dz the 7x7 matrix of MODEL.md and w = (x, u).

Independence of the speed: with v_f = v the rows y, psi, theta of the equations of motion are
Galilean invariant (the forward speed only adds a uniform translation), so A, B, C, D do not
depend on v; ``frequency_response`` therefore linearises once and reuses the model at every
speed (tests/test_linear.py checks the claim).
"""

from ._common import (FREQUENCY_RESPONSE_OUTPUTS, INPUT_NAMES, INPUT_UNITS, OUTPUT_NAMES,
                      OUTPUT_UNITS, STATE_NAMES, STATE_UNITS)
from .modal import Modes
from .model import LinearModel, linearize, vehicle_alone_matrices
from .modes import modes
from .random import RandomResponse, random_response
from .response import frequency_response

__all__ = ["LinearModel", "Modes", "linearize", "modes", "frequency_response",
           "random_response", "RandomResponse",
           "vehicle_alone_matrices", "STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES",
           "STATE_UNITS", "INPUT_UNITS", "OUTPUT_UNITS", "FREQUENCY_RESPONSE_OUTPUTS"]
